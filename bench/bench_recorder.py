"""
Recorder throughput: nav_msgs/Odometry from another process into ``uav-bag record``.

For each target rate a publisher process sends Odometry for a few seconds (reliable, keep-last
10, like the simulator's ``uav/odom``; paced by a sleep-to-deadline loop since rclpy wall timers
miss periods above ~500 Hz, ../shared/TOOLCHAIN.md) and the recorder writes them into a bag.
The bag's message count against the number sent gives the drops. Prints a markdown table.

Usage: ``.venv/bin/python bench/bench_recorder.py [--seconds 3] [--rates 500 1000 2000 0]``
(rate 0 = as fast as possible). Runs on its own loopback domain.
"""

import argparse
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

BIN = Path(sys.executable).parent
TOPIC = '/bench/odom'


def publisher(rate, seconds):
    """Publish Odometry at ``rate`` Hz (0: flat out) for ``seconds``; print count and rate."""
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    rclpy.init()
    node = rclpy.create_node('bench_publisher')
    pub = node.create_publisher(Odometry, TOPIC, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)  # let the recorder's subscription finish matching
    msg = Odometry()
    msg.header.frame_id = 'map'
    msg.child_frame_id = 'base_link'
    n = 0
    t0 = time.perf_counter()
    while True:
        now = time.perf_counter()
        if now - t0 >= seconds:
            break
        if rate > 0:
            target = t0 + n / rate
            if target > now:
                time.sleep(target - now)
        msg.pose.pose.position.x = float(n)
        pub.publish(msg)
        n += 1
    elapsed = time.perf_counter() - t0
    size = len(__import__('rclpy.serialization', fromlist=['x']).serialize_message(msg))
    pub.wait_for_all_acked(__import__('rclpy.duration', fromlist=['x']).Duration(seconds=5))
    print(f'{n} {elapsed:.6f} {size}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def run_one(rate, seconds, env, work):
    from uav_bringup.bag_info import summarize

    out = work / f'bag_{rate}'
    rec = subprocess.Popen([str(BIN / 'uav-bag'), 'record', TOPIC, '-o', str(out), '-q'],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    pub = subprocess.run([sys.executable, __file__, '--publisher', str(rate), str(seconds)],
                         env=env, capture_output=True, text=True, timeout=120)
    if pub.returncode != 0:
        rec.send_signal(signal.SIGINT)
        rec.wait()
        raise RuntimeError(pub.stderr)
    sent, elapsed, size = pub.stdout.split()
    sent, elapsed, size = int(sent), float(elapsed), int(size)
    time.sleep(1.0)  # let the recorder drain its queue
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=30)
    got = summarize(out).message_count
    return {'rate': rate, 'sent': sent, 'pub_rate': sent / elapsed, 'got': got,
            'rec_rate': got / elapsed, 'mbps': got * size / elapsed / 1e6, 'size': size}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument('--seconds', type=float, default=3.0)
    p.add_argument('--rates', type=float, nargs='+', default=[500, 1000, 2000, 3000, 4000, 0])
    p.add_argument('--publisher', nargs=2, type=float, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.publisher:
        publisher(*args.publisher)
        return 0
    from uav_common.procs import clean_orphan_shm
    from uav_common.ros_env import ros_environment
    work = Path(tempfile.mkdtemp(prefix='bench-recorder-'))
    env = ros_environment(domain_id=random.randint(50, 99), log_dir=work / 'log')
    rows = [run_one(r, args.seconds, env, work) for r in args.rates]
    clean_orphan_shm()
    print(f'Recorder throughput, nav_msgs/Odometry ({rows[0]["size"]} B CDR), '
          f'{args.seconds:g} s per row, reliable keep-last 10 publisher, standard executor\n')
    print('| target [Hz] | sent | published [msg/s] | recorded | dropped | '
          'recorded [msg/s] | recorded [MB/s] |')
    print('|---|---|---|---|---|---|---|')
    for r in rows:
        target = 'max' if r['rate'] == 0 else f'{r["rate"]:.0f}'
        print(f'| {target} | {r["sent"]} | {r["pub_rate"]:.0f} | {r["got"]} | '
              f'{r["sent"] - r["got"]} ({100 * (r["sent"] - r["got"]) / r["sent"]:.1f} %) | '
              f'{r["rec_rate"]:.0f} | {r["mbps"]:.2f} |')
    return 0


if __name__ == '__main__':
    os.environ.setdefault('PYTHONUNBUFFERED', '1')
    sys.exit(main())
