"""
Environment for every ROS 2 process this project starts.

This is the one place that decides DDS discovery for the project: the orchestrator, the test
suite and the Makefile all build child environments with :func:`ros_environment`, so that no
process depends on the caller's shell. The default keeps discovery on loopback.
"""

import os
from pathlib import Path

#: ``--discovery-range`` choices and the ``ROS_AUTOMATIC_DISCOVERY_RANGE`` value each sets.
DISCOVERY_RANGES = {
    'localhost': 'LOCALHOST',
    'subnet': 'SUBNET',
    'off': 'OFF',
    'system_default': 'SYSTEM_DEFAULT',
}
DEFAULT_DISCOVERY_RANGE = 'localhost'

#: Highest ROS_DOMAIN_ID that Fast DDS maps to valid ports on Linux.
MAX_DOMAIN_ID = 101
#: The stack's Fast DDS profiles on loopback discovery (the XML says why): listening sockets
#: bound to 127.0.0.1 only, and service replies wait 1 s for the client's reader. Used unless
#: the caller names its own file.
FASTDDS_PROFILES = Path(__file__).with_name('fastdds_profiles.xml')
#: The same without the loopback transport, for the other discovery ranges (subnet, ...).
FASTDDS_PROFILES_ANY = Path(__file__).with_name('fastdds_profiles_any.xml')
PROFILES_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'


def ros_environment(base=None, *, domain_id=None, discovery_range=DEFAULT_DISCOVERY_RANGE,
                    log_dir=None):
    """
    Return a copy of ``base`` (default ``os.environ``) set up for a ROS 2 child process.

    Parameters
    ----------
    base : mapping, optional
        Environment to start from; ``os.environ`` when None. It is not modified.
    domain_id : int, optional
        ``ROS_DOMAIN_ID`` in [0, 101]; left as in ``base`` when None.
    discovery_range : str
        One of :data:`DISCOVERY_RANGES`; ``'localhost'`` unless the caller asks otherwise.
    log_dir : str or path, optional
        ``ROS_LOG_DIR`` for the rclpy log files.

    Returns
    -------
    dict
        The environment.

    Raises
    ------
    ValueError
        Unknown discovery range or a domain id outside [0, 101].

    """
    if discovery_range not in DISCOVERY_RANGES:
        raise ValueError(f'discovery_range={discovery_range!r} is not one of '
                         f'{sorted(DISCOVERY_RANGES)}')
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = DISCOVERY_RANGES[discovery_range]
    # A stale static-peers list would reach other machines whatever the range says.
    if discovery_range == 'localhost':
        env.pop('ROS_STATIC_PEERS', None)
    if domain_id is not None:
        domain_id = int(domain_id)
        if not 0 <= domain_id <= MAX_DOMAIN_ID:
            raise ValueError(f'domain_id={domain_id} is outside [0, {MAX_DOMAIN_ID}]')
        env['ROS_DOMAIN_ID'] = str(domain_id)
    if log_dir is not None:
        env['ROS_LOG_DIR'] = str(log_dir)
    env.setdefault('PYTHONUNBUFFERED', '1')
    _default_profiles(env)
    return env


def profiles_file(discovery_range):
    """
    Return the stack's Fast DDS profiles file for a ``ROS_AUTOMATIC_DISCOVERY_RANGE`` value.

    :data:`FASTDDS_PROFILES` (loopback transport) for ``LOCALHOST``, else
    :data:`FASTDDS_PROFILES_ANY`: a transport restricted to 127.0.0.1 would cut a subnet off
    (an unset range is rcl's default, SUBNET; our processes always set one).
    """
    local = str(discovery_range or '').upper() == 'LOCALHOST'
    return FASTDDS_PROFILES if local else FASTDDS_PROFILES_ANY


def _default_profiles(environ):
    """Set the profiles file for the range in ``environ``, unless the caller chose another."""
    current = environ.get(PROFILES_ENV)
    if current and current not in (str(FASTDDS_PROFILES), str(FASTDDS_PROFILES_ANY)):
        return
    path = profiles_file(environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'))
    if path.is_file():
        environ[PROFILES_ENV] = str(path)


def default_to_loopback(environ=None):
    """
    Set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in ``environ`` unless it is set already.

    The stack's Fast DDS profiles file is set for the range in force (:func:`profiles_file`).
    Called by every node's and tool's ``main()`` before rclpy starts, so that a process started
    by hand from a shell without the variable still stays on loopback; an explicit value (for
    example ``SUBNET``) is respected. Returns the value in force.

    """
    environ = os.environ if environ is None else environ
    value = environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE',
                               DISCOVERY_RANGES[DEFAULT_DISCOVERY_RANGE])
    _default_profiles(environ)
    return value
