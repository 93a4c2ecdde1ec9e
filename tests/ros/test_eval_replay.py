"""Encounters flown by the real nodes over DDS (lockstep): avoided, and equal to the batch run."""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest
from uav_eval.encounters import canonical, generate
from uav_eval.lockstep import run_encounter
from uav_eval.replay import batch_twin, write_mission

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
#: [m] batch vs DDS: the batch runs the nodes' cores in the same lockstep order, so only
#: floating-point summation order can differ (measured ~1e-12 m).
ATOL = 1e-6
#: The flight figures both take from uav_common.flight_metrics (the result keys).
FLIGHT_FIGURES = ('cross_track_rms_m', 'cross_track_max_m', 'max_command_step',
                  'flown_length_m', 'nominal_length_m', 'overhead')
CLEARANCE_MARGIN = 5.0       # [m] the avoider's default clearance_margin


def _fly(args, tmp_path):
    run = subprocess.run(
        [str(BIN / 'uav-mission'), *args, '--no-record', '--quiet', '--no-progress',
         '--log-dir', str(tmp_path)],
        env=dict(os.environ), capture_output=True, text=True, timeout=300)
    assert (tmp_path / 'result.json').exists(), run.stdout[-2000:] + run.stderr[-2000:]
    return json.loads((tmp_path / 'result.json').read_text()), run


def _agree(dds, batch, run):
    assert (dds['outcome'] == 'collision') == batch['collision'], run.stdout[-2000:]
    assert len(dds['interrupt_points']) == batch['interrupts']
    for got, want in zip(dds['interrupt_points'], batch['interrupt_points'], strict=True):
        assert got == pytest.approx(want, abs=ATOL)
    if not batch['collision']:
        assert dds['outcome'] == 'goal_reached' and batch['goal_reached']
        # the DDS run stops at a collision, the batch flies on: compare clean runs only
        assert dds['min_clearance_m'] == pytest.approx(batch['min_clearance_m'], abs=ATOL)
        for key in FLIGHT_FIGURES:       # overhead is relative: 1e-6 of a 1 km path is 1 mm
            assert dds[key] == pytest.approx(batch[key], abs=ATOL), key


@pytest.mark.parametrize('kind', ['head_on', 'crossing', 'overtaking', 'faster'])
def test_textbook_encounters_are_avoided_over_dds(kind, tmp_path):
    enc = canonical(kind)
    mission = write_mission(tmp_path / 'mission.yaml', enc, 'bands')
    # two processes (the simulator; the planner, avoider and tracker together): between real
    # processes over DDS, and cheaper than four on two cores (the per-node layout is the
    # paper mission's and the batch agreement's below; identical in lockstep anyway)
    dds, run = _fly([str(mission), '--process', 'per_vehicle'], tmp_path)
    assert dds['process'] == 'per_vehicle' and len(dds['pids']) == 2
    assert dds['outcome'] == 'goal_reached', run.stdout[-2000:]
    assert dds['min_clearance_m'] >= CLEARANCE_MARGIN
    assert len(dds['interrupt_points']) >= 1
    _agree(dds, run_encounter(enc, 'bands'), run)


# 0:2, which the paper's method collides with (bands: the textbook runs above)
@pytest.mark.parametrize('index, config', [(2, 'paper_verified')])
def test_batch_and_dds_agree_on_an_encounter(index, config, tmp_path):
    dds, run = _fly(['--encounter', f'0:{index}', '--encounter-config', config], tmp_path)
    _agree(dds, run_encounter(batch_twin(generate(0, index)), config), run)


#: The slow set (issue 11): 20 seeded encounters of seed 1, flown by the nodes and the batch.
SLOW_SEED = 1


@pytest.mark.slow
@pytest.mark.parametrize('index', range(20))
def test_twenty_seeded_encounters_agree_over_dds_and_in_the_batch(index, tmp_path):
    # ``python -m pytest --run-slow -m slow tests/ros/test_eval_replay.py`` (about 10 min)
    dds, run = _fly(['--encounter', f'{SLOW_SEED}:{index}', '--encounter-config', 'bands',
                     '--process', 'per_vehicle'], tmp_path)
    _agree(dds, run_encounter(batch_twin(generate(SLOW_SEED, index)), 'bands'), run)
