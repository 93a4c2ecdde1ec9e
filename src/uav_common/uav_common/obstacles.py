"""
Layout of an obstacle state set: one numpy structured array, the same in every node.

The simulator publishes the states of all obstacles on ``obstacles``; the VO avoider reads them.
Both sides hold them as a structured array of dtype :data:`OBSTACLE_DTYPE`, one row per
obstacle, and :mod:`uav_common.obstacles_ros` is the one converter to and from
sensor_msgs/PointCloud2 (same field names).

=========  =======  =========  ===============================================
field      dtype    unit       meaning
=========  =======  =========  ===============================================
id         uint32   --         obstacle identifier, stable over a run
x, y       float64  m          centre position in frame ``map`` (REP-103 ENU)
vx, vy     float64  m/s        centre velocity in frame ``map``
radius     float64  m          obstacle radius (no safety margin added), > 0
=========  =======  =========  ===============================================
"""

import numpy as np

#: Frame of every obstacle position and velocity.
OBSTACLE_FRAME = 'map'

#: Field names in their canonical order.
OBSTACLE_FIELDS = ('id', 'x', 'y', 'vx', 'vy', 'radius')
#: Ids from here on are cooperative traffic, another vehicle of the fleet (uav_sim fleet_traffic:
#: vehicle i is TRAFFIC_ID_BASE + i); the avoider's traffic_rule applies to them.
TRAFFIC_ID_BASE = 1_000_000

#: The obstacle state layout (packed, little-endian, 44 bytes a row).
OBSTACLE_DTYPE = np.dtype([('id', '<u4'), ('x', '<f8'), ('y', '<f8'), ('vx', '<f8'),
                           ('vy', '<f8'), ('radius', '<f8')])

_FLOAT_FIELDS = OBSTACLE_FIELDS[1:]


def empty_obstacles(n=0):
    """
    Return a zeroed obstacle array of ``n`` rows.

    Parameters
    ----------
    n : int
        Number of rows, >= 0.

    Returns
    -------
    ndarray, shape (n,), dtype OBSTACLE_DTYPE

    """
    if int(n) < 0:
        raise ValueError(f'n must be >= 0, got {n!r}')
    return np.zeros(int(n), dtype=OBSTACLE_DTYPE)


def make_obstacles(ids, positions, velocities, radii):
    """
    Build an obstacle array from plain arrays.

    Parameters
    ----------
    ids : array_like of int, shape (n,)
        Identifiers, each in [0, 2**32).
    positions, velocities : array_like, shape (n, 2)
        Centres [m] and velocities [m/s] in frame ``map``.
    radii : array_like, shape (n,)
        Radii [m]. Not validated here (see :func:`split_valid`), so that bad feeds can be built.

    Returns
    -------
    ndarray, shape (n,), dtype OBSTACLE_DTYPE

    Raises
    ------
    ValueError
        Shapes that do not agree, or an id outside the uint32 range.

    """
    ids = np.asarray(ids).reshape(-1)
    n = ids.size
    positions = np.asarray(positions, dtype=float).reshape(-1, 2) if n else np.zeros((0, 2))
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 2) if n else np.zeros((0, 2))
    radii = np.asarray(radii, dtype=float).reshape(-1)
    for name, arr, want in (('positions', positions, (n, 2)), ('velocities', velocities, (n, 2)),
                            ('radii', radii, (n,))):
        if arr.shape != want:
            raise ValueError(f'{name} must have shape {want}, got {arr.shape}')
    if n and (not np.all(np.isfinite(ids.astype(float))) or ids.min() < 0
              or ids.max() > np.iinfo(np.uint32).max or np.any(ids != np.round(ids))):
        raise ValueError(f'ids must be integers in [0, 2**32), got {ids.tolist()}')
    out = empty_obstacles(n)
    out['id'] = ids.astype(np.uint32)
    out['x'], out['y'] = positions[:, 0], positions[:, 1]
    out['vx'], out['vy'] = velocities[:, 0], velocities[:, 1]
    out['radius'] = radii
    return out


def as_obstacles(array):
    """
    Return ``array`` as an OBSTACLE_DTYPE array, checking its fields.

    Extra fields are dropped and the canonical field order is restored, so an array with the same
    named fields in another order or with more fields is accepted.

    Raises
    ------
    ValueError
        Not a structured array, or a field missing.

    """
    array = np.asarray(array)
    names = array.dtype.names
    if names is None:
        raise ValueError(f'array must be a structured array with fields {OBSTACLE_FIELDS}, '
                         f'got dtype {array.dtype}')
    missing = [f for f in OBSTACLE_FIELDS if f not in names]
    if missing:
        raise ValueError(f'array lacks the obstacle field(s) {missing}; it has {list(names)}')
    out = empty_obstacles(array.size)
    for name in OBSTACLE_FIELDS:
        out[name] = array[name].reshape(-1)
    return out


def _row_faults(array):
    """Return (non_finite, bad_radius): the two disjoint row masks of what makes a row bad."""
    array = as_obstacles(array)
    finite = np.ones(array.size, dtype=bool)
    for name in _FLOAT_FIELDS:
        finite &= np.isfinite(array[name])
    bad_radius = np.zeros(array.size, dtype=bool)
    bad_radius[finite] = ~(array['radius'][finite] > 0.0)
    return ~finite, bad_radius


def bad_row_mask(array):
    """
    Return a boolean mask of the rows that are not usable obstacle states.

    A row is bad when any of x, y, vx, vy, radius is NaN or infinite, or when the radius is
    zero or negative.

    Parameters
    ----------
    array : ndarray of OBSTACLE_DTYPE (or with those fields)
        Obstacle states.

    Returns
    -------
    ndarray of bool, shape (n,)

    """
    non_finite, bad_radius = _row_faults(array)
    return non_finite | bad_radius


def split_valid(array):
    """
    Split an obstacle array into its good rows and its bad rows (:func:`bad_row_mask`).

    Returns
    -------
    good, bad : ndarray of OBSTACLE_DTYPE
        The rows that pass :func:`bad_row_mask` and those that do not, in input order.

    """
    array = as_obstacles(array)
    bad = bad_row_mask(array)
    return array[~bad], array[bad]


def count_bad(array):
    """
    Count the bad rows of an obstacle array, by reason.

    Returns
    -------
    dict
        ``non_finite`` (a NaN or infinity in any float field), ``bad_radius`` (finite but
        radius <= 0) and ``total`` (rows that are bad for either reason).

    """
    non_finite, bad_radius = _row_faults(array)
    return {'non_finite': int(np.count_nonzero(non_finite)),
            'bad_radius': int(np.count_nonzero(bad_radius)),
            'total': int(np.count_nonzero(non_finite | bad_radius))}
