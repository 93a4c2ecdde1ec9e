"""
Lockstep real-time factor of a mission by process layout (per_node, per_vehicle, single).

Runs ``uav-mission MISSION --no-record --process MODE`` for each mission and layout in turn,
``--repeat`` times (interleaved, so that the machine's load drifts over every layout alike),
and prints the median and range of the real-time factor (simulated time / wall time of the
stepping, from the result JSON) and the wall time of the whole run, as a Markdown table. It
also checks that every layout flew the same odometry as the first per_node run.

    .venv/bin/python bench/bench_process.py --repeat 3
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
MISSIONS = {'paper (4 nodes)': ROOT / 'config' / 'mission_paper.yaml',
            'fleet4 (13 nodes)': ROOT / 'config' / 'mission_fleet4.yaml'}
MODES = ('per_node', 'per_vehicle', 'single')


def run(mission, mode, folder):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    out = subprocess.run([str(BIN / 'uav-mission'), str(mission), '--no-record', '--quiet',
                          '--no-progress', '--process', mode, '--log-dir', str(folder)],
                         env=env, capture_output=True, text=True, timeout=900)
    res = json.loads((folder / 'result.json').read_text())
    if res['outcome'] != 'goal_reached':
        raise SystemExit(f'{mission} {mode}: {res["outcome"]}\n{out.stdout[-2000:]}')
    return res


def trajectories(res):
    if res.get('vehicles'):
        return {k: np.array(v['trajectory']) for k, v in res['vehicles'].items()}
    return {'': np.array(res['trajectory'])}


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--repeat', type=int, default=3, help='runs per mission and layout')
    args = p.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, mission in MISSIONS.items():
            rtf = {m: [] for m in MODES}
            wall = {m: [] for m in MODES}
            ref, same = None, True
            for r in range(args.repeat):
                for mode in MODES:
                    res = run(mission, mode, Path(tmp) / f'{label[:5]}_{mode}_{r}')
                    rtf[mode].append(res['real_time_factor'])
                    wall[mode].append(res['wall_time_s'])
                    tr = trajectories(res)
                    ref = ref if ref is not None else tr
                    diff = [k for k in ref if ref[k].shape != tr[k].shape
                            or not np.array_equal(ref[k], tr[k])]
                    if diff:
                        print(f'{label} {mode} run {r}: odometry differs for {diff}',
                              file=sys.stderr)
                    same = same and not diff
                    print(f'{label} {mode} run {r}: {res["real_time_factor"]:.2f}x, wall '
                          f'{res["wall_time_s"]:.1f} s', file=sys.stderr, flush=True)
            for mode in MODES:
                rows.append((label, mode, statistics.median(rtf[mode]), min(rtf[mode]),
                             max(rtf[mode]), statistics.median(wall[mode]), same))
    print('| mission | process | real-time factor, median (min-max) | wall time of the run '
          '| odometry identical to per_node |')
    print('|---|---|---|---|---|')
    for label, mode, med, lo, hi, w, same in rows:
        print(f'| {label} | {mode} | {med:.1f}x ({lo:.1f}-{hi:.1f}) | {w:.1f} s | '
              f'{"yes" if same else "NO"} |')


if __name__ == '__main__':
    main()
