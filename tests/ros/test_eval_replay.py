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
#: [m] batch vs DDS minimum clearance: the batch runs the nodes' cores in the same lockstep
#: order, so only floating-point summation order can differ (measured ~1e-12 m).
ATOL_CLEARANCE = 1e-6
RTOL_CROSS_TRACK = 1e-3      # cross-track RMS: the orchestrator samples tracker/errors


@pytest.mark.parametrize('index', [2, 3])    # 0:2 avoids its two obstacles, 0:3 does not
def test_batch_and_dds_agree_on_an_encounter(index, tmp_path):
    run = subprocess.run(
        [str(BIN / 'uav-mission'), '--encounter', f'0:{index}', '--no-record', '--quiet',
         '--no-progress', '--log-dir', str(tmp_path)],
        env=dict(os.environ), capture_output=True, text=True, timeout=300)
    dds = json.loads((tmp_path / 'result.json').read_text())
    batch = run_encounter(batch_twin(generate(0, index)), 'paper_verified')
    assert (dds['outcome'] == 'collision') == batch['collision'], run.stdout[-2000:]
    assert len(dds['interrupt_points']) == batch['interrupts']
    if not batch['collision']:
        assert dds['outcome'] == 'goal_reached' and batch['goal_reached']
        # the DDS run stops at a collision, the batch flies on: compare clean runs only
        assert dds['min_clearance_m'] == pytest.approx(batch['min_clearance_m'],
                                                       abs=ATOL_CLEARANCE)
        assert dds['cross_track_rms_m'] == pytest.approx(batch['cross_track_rms_m'],
                                                         rel=RTOL_CROSS_TRACK)
