"""
System benchmark of the paper mission: real-time factor, replan latency, CPU and memory per node.

Run by hand (not a test): ``.venv/bin/python bench/bench_mission.py [--runs 5] [--realtime]
[--view PORT] [--kilohertz]``. ``--kilohertz`` adds a stranger publishing std_msgs/Header at
1 kHz on ``/bench/kilohertz`` during every run (issue 15: what a fast topic costs a mission
whose Foxglove bridge forwards every topic); its achieved rate is measured by counting what
a subscriber in this process received.
Each run is ``uav-mission --no-record`` (lockstep by default); the child processes are sampled
with psutil every 50 ms for their resident memory and CPU time. Prints Markdown tables.
"""

import argparse
import json
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

import psutil

BIN = Path(sys.executable).parent


KHZ_TOPIC = '/bench/kilohertz'


def _one_run(mode, workdir, view=None, env=None):
    result = Path(workdir) / 'result.json'
    cmd = [str(BIN / 'uav-mission'), '--no-record', '--no-progress', '--quiet',
           '--result', str(result), '--log-dir', str(Path(workdir) / 'run'), f'--{mode}']
    if view is not None:
        cmd += ['--view', str(view)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    parent = psutil.Process(proc.pid)
    peak, cpu, names = {}, {}, {}
    while proc.poll() is None:
        try:
            for child in parent.children(recursive=True):
                try:
                    cmdline = child.cmdline()
                    name = next((Path(a).name for a in cmdline if a.endswith('_node')
                                 or a.endswith('uav-bag') or a.endswith('uav-view')
                                 or a.endswith('uav-topic')), None)
                    if name is None:
                        continue
                    names[child.pid] = name
                    peak[name] = max(peak.get(name, 0), child.memory_info().rss)
                    t = child.cpu_times()
                    cpu[name] = t.user + t.system
                except (psutil.NoSuchProcess, psutil.AccessDenied):
                    continue
        except psutil.NoSuchProcess:
            break
        time.sleep(0.05)
    data = json.loads(result.read_text()) if result.exists() else {}
    return data, peak, cpu


class _Counter:
    """A subscriber in this process counting the stranger's messages, spun on a thread."""

    def __init__(self, env):
        import os
        import threading

        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Header

        os.environ.update({k: v for k, v in env.items() if k.startswith('ROS_')})
        self._rclpy, self.context = rclpy, Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bench_khz_counter', context=self.context)
        self.times = []
        self.node.create_subscription(Header, KHZ_TOPIC,
                                      lambda _m: self.times.append(time.monotonic()), 100)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def rate(self):
        """Messages per second between the first and the last one received."""
        t = self.times
        return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--realtime', action='store_true', help='real-time mode instead of lockstep')
    ap.add_argument('--view', type=int, default=None, metavar='PORT',
                    help='run the Foxglove bridge too (uav-mission --view PORT)')
    ap.add_argument('--kilohertz', action='store_true',
                    help=f'a stranger publishes std_msgs/Header at 1 kHz on {KHZ_TOPIC}')
    args = ap.parse_args()
    env = None
    if args.kilohertz:
        import os
        import random

        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                   ROS_DOMAIN_ID=str(random.randint(60, 99)))
    khz_rates = []
    mode = 'realtime' if args.realtime else 'lockstep'
    rtf, latency, outcomes = [], [], []
    peaks, cpus = {}, {}
    for k in range(args.runs):
        print(f'\rrun {k + 1}/{args.runs}', end='', file=sys.stderr)
        with tempfile.TemporaryDirectory() as d:
            pub = counter = None
            if args.kilohertz:
                pub = subprocess.Popen([str(BIN / 'uav-topic'), 'pub', '-q', '-r', '1000',
                                        KHZ_TOPIC, 'std_msgs/msg/Header',
                                        '{frame_id: stranger}'], env=env,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                counter = _Counter(env)
            try:
                data, peak, cpu = _one_run(mode, d, args.view, env)
            finally:
                if pub is not None:
                    khz_rates.append(counter.rate())
                    counter.close()
                    pub.terminate()
                    pub.wait(timeout=10)
        outcomes.append(data.get('outcome'))
        if data.get('real_time_factor'):
            rtf.append(data['real_time_factor'])
        if data.get('replan_latency_ms') is not None:
            latency.append(data['replan_latency_ms'])
        for n, v in peak.items():
            peaks.setdefault(n, []).append(v)
        for n, v in cpu.items():
            cpus.setdefault(n, []).append(v)
    print('', file=sys.stderr)
    view = f', with uav-view on port {args.view}' if args.view is not None else ''
    if khz_rates:
        view += (f', a stranger on {KHZ_TOPIC} at '
                 f'{statistics.median(khz_rates):.0f} Hz received (median of the runs)')
    print(f'Mode {mode}{view}, {args.runs} runs, outcomes {outcomes}\n')
    print('| measure | median | min | max |')
    print('|---|---|---|---|')
    if rtf:
        print(f'| real-time factor | {statistics.median(rtf):.1f}x | {min(rtf):.1f}x | '
              f'{max(rtf):.1f}x |')
    if latency:
        print(f'| replan latency (interrupt point -> new path), wall | '
              f'{statistics.median(latency):.0f} ms | {min(latency):.0f} ms | '
              f'{max(latency):.0f} ms |')
    print('\n| node | peak RSS (median) | CPU time per run (median) |')
    print('|---|---|---|')
    for n in sorted(peaks):
        print(f'| {n} | {statistics.median(peaks[n]) / 2**20:.0f} MiB | '
              f'{statistics.median(cpus[n]):.2f} s |')


if __name__ == '__main__':
    main()
