"""Batch runs: same records for any worker count and on dask; the CLI's files; replay."""

import json

import pytest
from uav_eval.cli import main
from uav_eval.encounters import generate
from uav_eval.replay import batch_twin, mission_for, write_mission
from uav_eval.report import strip_timing
from uav_eval.runner import chunks, run_batch
import yaml

CONFIGS = ('no_avoidance', 'direct_vo')
N = 4


@pytest.fixture(scope='module')
def local_records():
    return run_batch(N, seed=11, configs=CONFIGS, workers=1, chunk=3)


def test_chunks_cover_the_range():
    assert chunks(7, 3) == [[0, 1, 2], [3, 4, 5], [6]]


def test_order_and_worker_count_do_not_matter(local_records):
    assert [(r['index'], r['config']) for r in local_records] == \
        [(i, c) for i in range(N) for c in CONFIGS]
    pooled = run_batch(N, seed=11, configs=CONFIGS, workers=2, chunk=1)
    assert strip_timing(pooled) == strip_timing(local_records)


def test_dask_local_cluster_equals_local_run(local_records):
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        seen = []
        records = run_batch(N, seed=11, configs=CONFIGS, scheduler=cluster.scheduler_address,
                            chunk=2, progress=lambda done, total: seen.append(done))
    assert strip_timing(records) == strip_timing(local_records)
    assert sorted(seen)[-1] == N


def test_bad_arguments():
    with pytest.raises(ValueError, match='configs'):
        run_batch(2, configs=('nope',), workers=1)
    with pytest.raises(ValueError, match='n must be'):
        run_batch(0, workers=1)


def test_cli_writes_the_documented_files(tmp_path, capsys):
    out = tmp_path / 'eval'
    assert main(['--n', '3', '--seed', '11', '--out', str(out), '--workers', '1',
                 '--configs', 'no_avoidance', '--no-progress']) == 0
    res = json.loads((out / 'results.json').read_text())
    c = res['configurations']['no_avoidance']
    for key in ('collision_free_rate', 'collision_free_ci95', 'min_clearance_m',
                'max_curvature_ratio', 'cross_track_rms_m', 'path_overhead',
                'decision_time_ms', 'replan_time_ms', 'by_kind'):
        assert key in c
    assert set(c['min_clearance_m']) == set(res['quantile_levels'])
    assert res['n'] == 3 and len(res['worst_encounters']['ids']) == 3
    for name in ('results.md', 'encounters.jsonl', 'clearance.png', 'success_by_kind.png',
                 'cross_track_by_law.png', 'worst_encounters.png'):
        assert (out / name).stat().st_size > 0
    assert main(['--n', '2', '--configs', 'nope', '--out', str(out)]) == 2


def test_replay_mission_carries_the_encounter(tmp_path):
    enc = generate(3, 4)
    m = mission_for(enc)
    sim = m['nodes']['uav_sim']['parameters']
    assert (sim['x0'], sim['y0'], sim['yaw0']) == enc.start
    assert sim['gust_std'] == 0.0 and batch_twin(enc).gust_std == 0.0
    assert m['scenario']['obstacles']['x'] == [o.position[0] for o in enc.obstacles]
    assert m['nodes']['vo_avoider']['parameters']['detection_range'] == enc.detection_range
    assert mission_for('3:4') == m
    path = write_mission(tmp_path / 'm.yaml', enc)
    assert yaml.safe_load(path.read_text()) == m
    with pytest.raises(ValueError, match='config'):
        mission_for(enc, 'direct_vo')


def test_replay_mission_passes_the_orchestrator_validation(tmp_path):
    mission = pytest.importorskip('uav_bringup.mission')
    path = write_mission(tmp_path / 'm.yaml', generate(3, 4), 'paper_verified/lsp')
    loaded = mission.load_mission(str(path))
    assert len(loaded.scenario.obstacles['x']) == len(generate(3, 4).obstacles)
