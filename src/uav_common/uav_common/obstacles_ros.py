"""
Obstacle states <-> sensor_msgs/PointCloud2, the one converter for the ``obstacles`` topic.

Layout of the message written by :func:`obstacles_to_cloud` (one point per obstacle):

=========  ======  =============  ======  ==========================================
field      offset  datatype       count   meaning
=========  ======  =============  ======  ==========================================
id         0       UINT32 (6)     1       obstacle identifier
x          4       FLOAT64 (8)    1       centre x [m], frame ``header.frame_id``
y          12      FLOAT64 (8)    1       centre y [m]
vx         20      FLOAT64 (8)    1       velocity x [m/s]
vy         28      FLOAT64 (8)    1       velocity y [m/s]
radius     36      FLOAT64 (8)    1       obstacle radius [m]
=========  ======  =============  ======  ==========================================

``height`` = 1, ``width`` = n, ``point_step`` = 44, ``row_step`` = 44 n, little-endian,
``is_dense`` = true, ``header.stamp`` = the time the states hold for, ``header.frame_id`` =
``map``. :func:`cloud_to_obstacles` reads by field name and offset, so a cloud with extra fields,
another field order, padding or other numeric datatypes is read too.
"""

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from uav_common.obstacles import OBSTACLE_DTYPE, OBSTACLE_FIELDS, OBSTACLE_FRAME, as_obstacles

#: PointField datatype -> numpy scalar type (little-endian; byte order is set per message).
_NUMPY_OF = {PointField.INT8: 'i1', PointField.UINT8: 'u1', PointField.INT16: 'i2',
             PointField.UINT16: 'u2', PointField.INT32: 'i4', PointField.UINT32: 'u4',
             PointField.FLOAT32: 'f4', PointField.FLOAT64: 'f8'}


def _fields():
    out = []
    for name in OBSTACLE_FIELDS:
        datatype = PointField.UINT32 if name == 'id' else PointField.FLOAT64
        out.append(PointField(name=name, offset=OBSTACLE_DTYPE.fields[name][1],
                              datatype=datatype, count=1))
    return out


#: The fields of every cloud this module writes (the layout above). Each message gets its own
#: copies (:func:`obstacles_to_cloud`): a message's fields are mutable, and a reader that edits
#: one must not change the next message written.
CLOUD_FIELDS = tuple(_fields())


def obstacles_to_cloud(array, stamp, frame_id=OBSTACLE_FRAME):
    """
    Pack an obstacle array into a PointCloud2.

    Parameters
    ----------
    array : ndarray with the fields of OBSTACLE_DTYPE, shape (n,)
        Obstacle states (n may be 0).
    stamp : builtin_interfaces.msg.Time
        Time the states hold for.
    frame_id : str
        Frame of positions and velocities.

    Returns
    -------
    sensor_msgs.msg.PointCloud2

    """
    array = as_obstacles(array)
    msg = PointCloud2()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = int(array.size)
    msg.fields = _fields()
    msg.is_bigendian = False
    msg.point_step = OBSTACLE_DTYPE.itemsize
    msg.row_step = OBSTACLE_DTYPE.itemsize * int(array.size)
    msg.data = array.tobytes()
    msg.is_dense = True
    return msg


def cloud_to_obstacles(msg):
    """
    Unpack a PointCloud2 into an obstacle array, reading each field by name and offset.

    Parameters
    ----------
    msg : sensor_msgs.msg.PointCloud2
        The obstacle feed.

    Returns
    -------
    array : ndarray, shape (height * width,), dtype OBSTACLE_DTYPE
        The states, in the order of the points. Not validated: use
        :func:`uav_common.obstacles.split_valid` to drop bad rows.
    frame_id : str
        ``msg.header.frame_id``.

    Raises
    ------
    ValueError
        A field missing or of an unknown datatype, a field that does not fit in ``point_step``,
        or a data buffer shorter than the layout says.

    """
    by_name = {f.name: f for f in msg.fields}
    missing = [name for name in OBSTACLE_FIELDS if name not in by_name]
    if missing:
        raise ValueError(f'obstacle cloud lacks field(s) {missing}; it has {list(by_name)}')
    order = '>' if msg.is_bigendian else '<'
    names, formats, offsets = [], [], []
    for name in OBSTACLE_FIELDS:
        f = by_name[name]
        if f.datatype not in _NUMPY_OF:
            raise ValueError(f'field {name!r} has unknown PointField datatype {f.datatype}')
        fmt = np.dtype(order + _NUMPY_OF[f.datatype])
        if f.offset + fmt.itemsize > msg.point_step:
            raise ValueError(f'field {name!r} at offset {f.offset} does not fit in '
                             f'point_step={msg.point_step}')
        names.append(name)
        formats.append(fmt)
        offsets.append(f.offset)
    point = np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                      'itemsize': msg.point_step})
    height, width = int(msg.height), int(msg.width)
    data = bytes(msg.data)
    need = (height - 1) * msg.row_step + width * msg.point_step if height and width else 0
    if len(data) < need:
        raise ValueError(f'obstacle cloud data holds {len(data)} bytes; the layout '
                         f'(height={height}, width={width}, point_step={msg.point_step}, '
                         f'row_step={msg.row_step}) needs {need}')
    rows = [np.frombuffer(data, dtype=point, count=width, offset=r * msg.row_step)
            for r in range(height)] if width else []
    out = np.zeros(height * width, dtype=OBSTACLE_DTYPE)
    for r, row in enumerate(rows):
        for name in OBSTACLE_FIELDS:
            out[name][r * width:(r + 1) * width] = row[name]
    return out, msg.header.frame_id
