"""The front page and the docs pages: links resolve, parameter tables equal the schemas."""

from pathlib import Path
import re
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]
LINK = re.compile(r'\[[^\]]*\]\(([^)\s]+)\)')


def _anchors(path):
    """GitHub-style anchors of a Markdown file's headings."""
    out = set()
    for line in path.read_text().splitlines():
        m = re.match(r'#+\s+(.*)', line)
        if m:
            text = re.sub(r'[`*]', '', m.group(1)).strip().lower()   # GitHub keeps '_'
            text = re.sub(r'[^\w\- ]', '', text, flags=re.UNICODE).replace(' ', '-')
            out.add(text)
    return out


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_relative_link_resolves(page):
    bad = []
    for target in LINK.findall(page.read_text()):
        if re.match(r'[a-z]+://', target) or target.startswith('mailto:'):
            continue
        file, _, anchor = target.partition('#')
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists():
            bad.append(f'{target}: no such file')
        elif anchor and dest.suffix == '.md' and anchor not in _anchors(dest):
            bad.append(f'{target}: no heading #{anchor} in {dest.name}')
    assert bad == []


def test_parameter_tables_are_generated_from_the_schemas():
    run = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'param_tables.py'), '--check'],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    # and each node's page holds its table
    for pkg in ('ph_planner', 'vo_avoider', 'backstep_tracker', 'uav_sim'):
        assert f'<!-- params: {pkg} -->' in (ROOT / 'docs' / f'{pkg}.md').read_text()


def test_a_stale_table_is_caught(tmp_path, monkeypatch):
    sys.path.insert(0, str(ROOT / 'scripts'))
    try:
        import param_tables
    finally:
        sys.path.pop(0)
    page = tmp_path / 'x.md'
    page.write_text('<!-- params: vo_avoider -->\n| stale |\n<!-- /params -->\n')
    assert '`decision`' in param_tables.render(page.read_text())
    assert param_tables.render(param_tables.render(page.read_text())) == \
        param_tables.render(page.read_text())
