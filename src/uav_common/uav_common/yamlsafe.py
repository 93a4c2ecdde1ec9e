"""
YAML files from users, read with limits: size, nesting, no aliases, plain numbers (pure).

Every file the stack reads from a user (mission files, params files, ``ph-plan`` plan files)
goes through :func:`load_file`, so that a malformed or hostile file is one clear message and
never a traceback or an unbounded parse:

- at most ``MAX_BYTES`` bytes, UTF-8 (the offset of a bad byte is named);
- no aliases or anchors (a 2 kB "billion laughs" file would expand without bound);
- at most ``MAX_DEPTH`` levels of nesting;
- integers within ±1e15 (a 400-digit integer is not a parameter value).
"""

from pathlib import Path

import yaml

MAX_BYTES = 1_000_000
MAX_DEPTH = 32
MAX_INT = 10 ** 15


class YamlFileError(ValueError):
    """A file that cannot be read as a bounded YAML document (the message says why)."""


def _check_events(text, where, max_depth):
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.AliasEvent) or getattr(event, 'anchor', None):
                raise YamlFileError(f'{where}: YAML anchors and aliases are not accepted '
                                    f'(line {event.start_mark.line + 1})')
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                depth += 1
                if depth > max_depth:
                    raise YamlFileError(f'{where}: nested deeper than {max_depth} levels '
                                        f'(line {event.start_mark.line + 1})')
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                depth -= 1
    except yaml.YAMLError as err:
        raise YamlFileError(f'{where}: not valid YAML: {err}') from None


def _check_values(value, where):
    if isinstance(value, bool):
        return
    if isinstance(value, int) and abs(value) > MAX_INT:
        raise YamlFileError(f'{where}: the integer {str(value)[:20]}... is out of range '
                            f'(|n| <= {MAX_INT:.0e})')
    if isinstance(value, dict):
        for k, v in value.items():
            _check_values(k, where)
            _check_values(v, where)
    elif isinstance(value, list):
        for v in value:
            _check_values(v, where)


def load_text(text, where='<text>', max_depth=MAX_DEPTH):
    """Parse YAML text with the limits of this module; raise YamlFileError naming ``where``."""
    if len(text) > MAX_BYTES:
        raise YamlFileError(f'{where}: {len(text)} characters, more than {MAX_BYTES}')
    _check_events(text, where, max_depth)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise YamlFileError(f'{where}: not valid YAML: {err}') from None
    _check_values(data, where)
    return data


def load_file(path, what='file', max_depth=MAX_DEPTH):
    """Read a YAML file with the limits of this module; raise YamlFileError naming it."""
    path = Path(path)
    if not path.is_file():
        raise YamlFileError(f'{path}: {what} not found')
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise YamlFileError(f'{path}: {size} bytes, more than {MAX_BYTES} for a {what}')
        raw = path.read_bytes()
    except OSError as err:
        raise YamlFileError(f'{path}: cannot read the {what}: {err.strerror}') from None
    try:
        text = raw.decode('utf-8')
    except UnicodeDecodeError as err:
        raise YamlFileError(f'{path}: not UTF-8 text (byte {err.start})') from None
    return load_text(text, str(path), max_depth)
