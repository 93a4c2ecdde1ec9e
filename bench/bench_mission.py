"""
System benchmark of the paper mission: real-time factor, replan latency, CPU and memory per node.

Run by hand (not a test): ``.venv/bin/python bench/bench_mission.py [--runs 5] [--realtime]
[--view PORT]``.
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


def _one_run(mode, workdir, view=None):
    result = Path(workdir) / 'result.json'
    cmd = [str(BIN / 'uav-mission'), '--no-record', '--no-progress', '--quiet',
           '--result', str(result), '--log-dir', str(Path(workdir) / 'run'), f'--{mode}']
    if view is not None:
        cmd += ['--view', str(view)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(proc.pid)
    peak, cpu, names = {}, {}, {}
    while proc.poll() is None:
        try:
            for child in parent.children(recursive=True):
                try:
                    cmdline = child.cmdline()
                    name = next((Path(a).name for a in cmdline if a.endswith('_node')
                                 or a.endswith('uav-bag') or a.endswith('uav-view')), None)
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--realtime', action='store_true', help='real-time mode instead of lockstep')
    ap.add_argument('--view', type=int, default=None, metavar='PORT',
                    help='run the Foxglove bridge too (uav-mission --view PORT)')
    args = ap.parse_args()
    mode = 'realtime' if args.realtime else 'lockstep'
    rtf, latency, outcomes = [], [], []
    peaks, cpus = {}, {}
    for k in range(args.runs):
        print(f'\rrun {k + 1}/{args.runs}', end='', file=sys.stderr)
        with tempfile.TemporaryDirectory() as d:
            data, peak, cpu = _one_run(mode, d, args.view)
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
