"""The ph-plan command as a user runs it (a real process, no ROS)."""

import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from ph_planner.quintic import PHQuintic

PH_PLAN = str(Path(sys.executable).parent / 'ph-plan')


def _run(*args):
    return subprocess.run([PH_PLAN, *map(str, args)], capture_output=True, text=True,
                          timeout=120)


def test_no_arguments_plans_the_paper_poses_and_prints_the_result():
    run = _run()
    assert run.returncode == 0, run.stderr
    assert 'length' in run.stdout and 'max |curvature|' in run.stdout
    assert 'P5 = (  200.000000,   500.000000)' in run.stdout


def test_json_has_the_documented_keys_and_exact_values(tmp_path):
    run = _run('--json', '--start', 0, 0, math.pi / 9, '--goal', 200, 500, 17 * math.pi / 18,
               '--kmax', 0.01)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    for key in ('control_points', 'length', 'max_curvature', 'eps_start', 'eps_goal',
                'rotation_index'):
        assert key in out
    cp = np.array(out['control_points'])
    assert cp.shape == (1, 6, 2)
    curve = PHQuintic.from_control_points(cp[0])
    assert curve.length == pytest.approx(out['length'], rel=1e-12)
    assert curve.max_abs_curvature()[0] == pytest.approx(out['max_curvature'], rel=1e-9)
    assert out['max_curvature'] <= 0.01
    assert np.allclose(cp[0, 5], [200.0, 500.0], atol=1e-9)


def test_fixed_tangent_lengths_are_used_as_given():
    run = _run('--json', '--eps-start', 300, '--eps-goal', 300, '--kmax', 1.0)
    out = json.loads(run.stdout)
    assert out['eps_start'] == 300.0 and out['eps_goal'] == 300.0
    cp = np.array(out['control_points'][0])
    assert np.hypot(*(cp[1] - cp[0])) == pytest.approx(300.0 / 5, rel=1e-12)


def test_infeasible_kmax_exits_2_with_the_best_curvature():
    run = _run('--start', 0, 0, 0, '--goal', 10, 0, math.pi, '--kmax', 0.01)
    assert run.returncode == 2
    assert 'the best is' in run.stderr and '1/m' in run.stderr


def test_bad_input_exits_2_with_a_message():
    run = _run('--kmax', -1)
    assert run.returncode == 2 and '--kmax' in run.stderr
    run = _run('--eps-start', 100)
    assert run.returncode == 2 and 'both' in run.stderr


def test_yaml_file_and_plot(tmp_path):
    spec = tmp_path / 'plan.yaml'
    spec.write_text('start: [0.0, 0.0, 0.349]\ngoal: [200.0, 500.0, 2.967]\n'
                    'via: [[215.0, 200.0, 1.35]]\nkmax: 0.02\n')
    png = tmp_path / 'path.png'
    run = _run(spec, '--json', '--plot', png)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert len(out['control_points']) == 2
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    bad = tmp_path / 'bad.yaml'
    bad.write_text('start: [0, 0]\n')
    run = _run(bad)
    assert run.returncode == 2 and 'start' in run.stderr


def test_help():
    run = _run('--help')
    assert run.returncode == 0 and '--kmax' in run.stdout


@pytest.mark.parametrize('text, match', [('kmax: [1]\n', 'kmax must be a number'),
                                         ('via: 5\n', 'via must be a list'),
                                         ('a: &x 1\nb: *x\n', 'aliases')])
def test_bad_plan_files_are_one_line_and_exit_2(tmp_path, capsys, text, match):
    from ph_planner.cli import main
    f = tmp_path / 'plan.yaml'
    f.write_text(text)
    assert main([str(f)]) == 2
    err = capsys.readouterr().err
    assert match in err and 'Traceback' not in err and len(err.strip().splitlines()) == 1


def test_a_figure_is_saved_into_a_new_folder_and_closed(tmp_path):
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from ph_planner.cli import main
    fleet = Path(__file__).resolve().parents[2] / 'config' / 'fleet_swap4.yaml'
    for args, png in ((['--plot'], tmp_path / 'new' / 'a' / 'path.png'),
                      (['--fleet', str(fleet), '--plot'], tmp_path / 'new' / 'b' / 'fleet.png')):
        before = set(plt.get_fignums())
        assert main([*args, str(png)]) == 0
        assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
        assert set(plt.get_fignums()) == before          # the figure was closed
