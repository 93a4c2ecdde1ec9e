"""An encounter of uav-eval flown by the real nodes over DDS agrees with the batch simulator."""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest
from uav_eval.encounters import generate
from uav_eval.replay import batch_twin
from uav_eval.simulate import run_encounter

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
#: [m] batch vs DDS: the batch runs the nodes' cores in the same lockstep order, so only
#: floating-point summation order can differ (measured ~1e-12 m).
ATOL = 1e-6
RTOL_CROSS_TRACK = 1e-3      # cross-track RMS: the orchestrator samples tracker/errors


def _fly(index, config, tmp_path):
    run = subprocess.run(
        [str(BIN / 'uav-mission'), '--encounter', f'0:{index}', '--encounter-config', config,
         '--no-record', '--quiet', '--no-progress', '--log-dir', str(tmp_path)],
        env=dict(os.environ), capture_output=True, text=True, timeout=300)
    assert (tmp_path / 'result.json').exists(), run.stdout[-2000:] + run.stderr[-2000:]
    return json.loads((tmp_path / 'result.json').read_text()), run


# 0:2 the paper's method collides with, bands avoids it; 0:3 bands turns twice
@pytest.mark.parametrize('index, config', [(2, 'bands'), (3, 'bands'), (2, 'paper_verified')])
def test_batch_and_dds_agree_on_an_encounter(index, config, tmp_path):
    dds, run = _fly(index, config, tmp_path)
    batch = run_encounter(batch_twin(generate(0, index)), config)
    assert (dds['outcome'] == 'collision') == batch['collision'], run.stdout[-2000:]
    assert len(dds['interrupt_points']) == batch['interrupts']
    for got, want in zip(dds['interrupt_points'], batch['interrupt_points'], strict=True):
        assert got == pytest.approx(want, abs=ATOL)
    if not batch['collision']:
        assert dds['outcome'] == 'goal_reached' and batch['goal_reached']
        # the DDS run stops at a collision, the batch flies on: compare clean runs only
        assert dds['min_clearance_m'] == pytest.approx(batch['min_clearance_m'], abs=ATOL)
        assert dds['cross_track_rms_m'] == pytest.approx(batch['cross_track_rms_m'],
                                                         rel=RTOL_CROSS_TRACK)
        assert dds['cross_track_max_m'] == pytest.approx(batch['cross_track_max_m'],
                                                         rel=RTOL_CROSS_TRACK)
