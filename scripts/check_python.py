"""Refuse a Python older than 3.11 with a clear message (run by `make setup`)."""
import sys

REQUIRED = (3, 11)

if sys.version_info < REQUIRED:
    sys.exit(
        f'error: Python {REQUIRED[0]}.{REQUIRED[1]} or newer is required, found '
        f'{sys.version.split()[0]} at {sys.executable}. The ROS 2 Jazzy wheels from PyPI need '
        f'3.11+. Run `make PYTHON=/path/to/python3.11 ...`.')
