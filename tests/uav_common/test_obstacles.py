"""Obstacle array layout and its PointCloud2 converter (uav_common.obstacles[_ros])."""

import struct

from builtin_interfaces.msg import Time
import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField

from uav_common.obstacles import (
    OBSTACLE_DTYPE,
    OBSTACLE_FIELDS,
    bad_row_mask,
    count_bad,
    empty_obstacles,
    make_obstacles,
    split_valid,
)
from uav_common.obstacles_ros import cloud_to_obstacles, obstacles_to_cloud


def _sample(n=5, seed=3):
    rng = np.random.default_rng(seed)
    return make_obstacles(np.arange(n) * 7 + 1, rng.uniform(-500, 500, (n, 2)),
                          rng.uniform(-40, 40, (n, 2)), rng.uniform(1, 50, n))


def test_layout_is_packed_44_bytes_in_canonical_order():
    assert OBSTACLE_DTYPE.names == OBSTACLE_FIELDS
    assert OBSTACLE_DTYPE.itemsize == 4 + 5 * 8


def test_round_trip_is_bit_exact_and_keeps_stamp_and_frame():
    arr = _sample()
    msg = obstacles_to_cloud(arr, Time(sec=12, nanosec=340_000_000), 'map')
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (1, 5, 44, 220)
    assert msg.is_dense and not msg.is_bigendian
    assert [(f.name, f.datatype) for f in msg.fields] == [
        ('id', PointField.UINT32)] + [(n, PointField.FLOAT64) for n in OBSTACLE_FIELDS[1:]]
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 340_000_000)
    back, frame = cloud_to_obstacles(msg)
    assert frame == 'map'
    assert back.dtype == OBSTACLE_DTYPE
    assert back.tobytes() == arr.tobytes()


def test_empty_set_round_trips():
    msg = obstacles_to_cloud(empty_obstacles(0), Time(), 'map')
    back, _ = cloud_to_obstacles(msg)
    assert back.size == 0 and msg.width == 0 and len(msg.data) == 0


def test_hand_built_cloud_with_other_order_extra_fields_and_padding_is_read_by_name():
    # Field order radius, vy, (intensity float32), id as uint16, x, vx, y; 4 bytes of padding.
    fields = [('radius', 0, PointField.FLOAT64, 'd'), ('vy', 8, PointField.FLOAT64, 'd'),
              ('intensity', 16, PointField.FLOAT32, 'f'), ('id', 20, PointField.UINT16, 'H'),
              ('x', 24, PointField.FLOAT64, 'd'), ('vx', 32, PointField.FLOAT64, 'd'),
              ('y', 40, PointField.FLOAT64, 'd')]
    point_step = 52
    fmt = '<dd f H 2x d d d 4x'.replace(' ', '')
    assert struct.calcsize(fmt) == point_step
    rows = [(20.0, 4.6, 0.5, 3, 36.0, 39.7, 62.5), (7.5, -1.0, 9.0, 65535, -1.0e3, 0.0, 2.25)]
    msg = PointCloud2()
    msg.header.frame_id = 'map'
    msg.height, msg.width = 1, len(rows)
    msg.fields = [PointField(name=n, offset=o, datatype=d, count=1) for n, o, d, _ in fields]
    msg.point_step, msg.row_step = point_step, point_step * len(rows)
    msg.data = b''.join(struct.pack(fmt, *r) for r in rows)
    arr, frame = cloud_to_obstacles(msg)
    assert frame == 'map'
    assert arr['id'].tolist() == [3, 65535]
    assert arr['x'].tolist() == [36.0, -1.0e3]
    assert arr['y'].tolist() == [62.5, 2.25]
    assert arr['vx'].tolist() == [39.7, 0.0]
    assert arr['vy'].tolist() == [4.6, -1.0]
    assert arr['radius'].tolist() == [20.0, 7.5]


def test_big_endian_cloud_is_read():
    arr = _sample(3)
    msg = obstacles_to_cloud(arr, Time(), 'map')
    swapped = arr.astype(OBSTACLE_DTYPE.newbyteorder('>'))
    msg.is_bigendian = True
    msg.data = swapped.tobytes()
    back, _ = cloud_to_obstacles(msg)
    assert back.tobytes() == arr.tobytes()


def test_missing_field_is_named():
    msg = obstacles_to_cloud(_sample(2), Time(), 'map')
    msg.fields = [f for f in msg.fields if f.name != 'vy']
    with pytest.raises(ValueError, match="'vy'"):
        cloud_to_obstacles(msg)


def test_short_buffer_is_refused():
    msg = obstacles_to_cloud(_sample(2), Time(), 'map')
    msg.data = bytes(msg.data)[:-1]
    with pytest.raises(ValueError, match='needs 88'):
        cloud_to_obstacles(msg)


def test_field_beyond_point_step_is_refused():
    msg = obstacles_to_cloud(_sample(2), Time(), 'map')
    msg.fields[5].offset = 40
    with pytest.raises(ValueError, match='radius'):
        cloud_to_obstacles(msg)


def test_split_valid_separates_nan_inf_and_non_positive_radius():
    arr = _sample(7)
    arr['x'][1] = np.nan
    arr['vy'][2] = np.inf
    arr['radius'][3] = 0.0
    arr['radius'][4] = -2.0
    arr['radius'][5] = np.nan
    good, bad = split_valid(arr)
    assert good['id'].tolist() == [arr['id'][0], arr['id'][6]]
    assert bad['id'].tolist() == arr['id'][1:6].tolist()
    assert bad_row_mask(arr).tolist() == [False, True, True, True, True, True, False]
    assert count_bad(arr) == {'non_finite': 3, 'bad_radius': 2, 'total': 5}


def test_a_row_is_counted_once_and_a_non_finite_radius_is_non_finite():
    arr = _sample(4)
    arr['radius'][1] = np.nan
    arr['radius'][2] = -1.0
    arr['x'][3] = np.inf
    arr['radius'][3] = 0.0
    assert count_bad(arr) == {'non_finite': 2, 'bad_radius': 1, 'total': 3}
    assert bad_row_mask(arr).tolist() == [False, True, True, True]


def test_make_obstacles_checks_shapes_and_ids():
    with pytest.raises(ValueError, match='positions'):
        make_obstacles([1, 2], [[0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [1.0, 1.0])
    with pytest.raises(ValueError, match='ids'):
        make_obstacles([-1], [[0.0, 0.0]], [[0.0, 0.0]], [1.0])


def test_editing_one_cloud_does_not_change_the_next():
    rows = np.zeros(1, dtype=OBSTACLE_DTYPE)
    first = obstacles_to_cloud(rows, Time(sec=1))
    first.fields[5].offset = 40          # a reader edits its message (as the test above does)
    second = obstacles_to_cloud(rows, Time(sec=2))
    assert [f.offset for f in second.fields] == [0, 4, 12, 20, 28, 36]
    assert cloud_to_obstacles(second)[0].tolist() == rows.tolist()
