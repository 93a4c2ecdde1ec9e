"""The README's runnable commands run (so the front page cannot rot)."""

import os
from pathlib import Path
import re
import shlex
import subprocess

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r'^```[a-z]*\s+runnable\s*\n(.*?)^```', re.M | re.S)


def runnable_commands():
    out = []
    for block in BLOCK.findall((ROOT / 'README.md').read_text()):
        for line in block.splitlines():
            cmd = re.split(r'\s#\s', line)[0].strip()         # a trailing comment
            if cmd.startswith(('make', '.venv/bin/')):
                out.append(cmd)
    return out


def test_the_readme_has_runnable_blocks():
    cmds = runnable_commands()
    assert 'make demo' in cmds and any(c.startswith('.venv/bin/') for c in cmds)


@pytest.mark.parametrize('cmd', runnable_commands())
def test_readme_command_runs(cmd, tmp_path):
    argv = shlex.split(cmd)
    if argv[0] == 'make':
        if argv[1:] == ['test']:
            pytest.skip('make test is what CI runs')      # pragma: no cover
        argv += [f'OUT={tmp_path / "demo"}']               # keep the clone's out/ untouched
    else:
        argv = [str(ROOT / argv[0])] + [str(tmp_path / a[4:]) if a.startswith('out/') else a
                                          for a in argv[1:]]
    proc = subprocess.run(argv, cwd=ROOT, env=os.environ.copy(), capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, f'{cmd} exited {proc.returncode}:\n{proc.stdout[-2000:]}\n' \
        f'{proc.stderr[-2000:]}'
    if argv[0] == 'make':
        figures = sorted(p.name for p in (tmp_path / 'demo' / 'figures').glob('*.png'))
        assert figures == [f'fig{k}_{n}.png' for k, n in
                           ((3, 'planning'), (4, 'x_error'), (5, 'y_error'),
                            (6, 'heading_error'), (7, 'control_input'), (8, 'path_tracking'))]
        assert '"outcome": "goal_reached"' in (tmp_path / 'demo' / 'result.json').read_text()
