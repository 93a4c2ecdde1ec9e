#!/usr/bin/env python3
"""
Write each node's parameter table into its docs page, from the node's own schema.

Usage: ``.venv/bin/python scripts/param_tables.py [--check]``.

The table of package P sits in ``docs/P.md`` between the lines ``<!-- params: P -->`` and
``<!-- /params -->`` and is generated from the config dataclass the node declares its ROS
parameters from (``uav_bringup.mission.SCHEMAS``): name, default, range or choices, meaning
(with its unit). So the pages can never disagree with the code: ``--check`` exits 1 and names
the stale pages (a test runs it).
"""

import argparse
from dataclasses import MISSING, fields
import importlib
import math
from pathlib import Path
import re
import sys

from uav_bringup.mission import SCHEMAS

DOCS = Path(__file__).resolve().parents[1] / 'docs'
MARK = re.compile(r'(<!-- params: (\w+) -->\n)(.*?)(<!-- /params -->)', re.S)


def _value(v):
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        if v != 0.0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f'{v:.3g}'
        return f'{v:.10g}' if v != int(v) else f'{v:.1f}'
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(_value(x) for x in v) + ']'
    if v is None or v == '':
        return "''" if v == '' else '[]'
    return str(v)


def _bound(v):
    if v is None:
        return ''
    if isinstance(v, float) and math.isinf(v):
        return '∞' if v > 0 else '-∞'
    return _value(v)


def table(package):
    """Return the Markdown parameter table of a package's schema."""
    module, name = SCHEMAS[package]
    schema = getattr(importlib.import_module(module), name)
    rows = ['| parameter | default | range or choices | meaning |', '|---|---|---|---|']
    for f in fields(schema):
        meta = f.metadata
        default = f.default if f.default is not MISSING else (
            f.default_factory() if f.default_factory is not MISSING else None)
        allowed = ''
        if meta.get('choices'):
            allowed = ', '.join(str(c) for c in meta['choices'])
        elif meta.get('range') and meta['range'] != (None, None):
            lo, hi = meta['range']
            allowed = f'[{_bound(lo)}, {_bound(hi)}]'
        doc = meta.get('doc', '').replace('|', '\\|')
        if meta.get('read_only'):
            doc += ' (read-only)'
        rows.append(f'| `{f.name}` | {_value(default)} | {allowed} | {doc} |')
    return '\n'.join(rows) + '\n'


def render(text):
    """Return ``text`` with every marked table regenerated."""
    return MARK.sub(lambda m: m.group(1) + table(m.group(2)) + m.group(4), text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--check', action='store_true',
                    help='exit 1 if a page is stale instead of writing it')
    args = ap.parse_args(argv)
    stale = []
    for page in sorted(DOCS.glob('*.md')):
        text = page.read_text()
        if not MARK.search(text):
            continue
        new = render(text)
        if new != text:
            stale.append(page.name)
            if not args.check:
                page.write_text(new)
    if args.check and stale:
        print(f'param_tables: stale parameter tables in {stale}; run scripts/param_tables.py',
              file=sys.stderr)
        return 1
    print('param_tables: ' + ('written: ' + ', '.join(stale) if stale and not args.check
                              else 'up to date'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
