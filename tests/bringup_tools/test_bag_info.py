"""uav-bag info and reindex on bags written with rosbags (no ROS graph)."""

import shutil

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mission_bag import write_mission_bag
import numpy as np
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from uav_bringup import bag
from uav_bringup.bag_info import BagError, flush_writer, format_summary, reindex, summarize


@pytest.fixture
def mission(tmp_path):
    path = tmp_path / 'mission'
    return path, write_mission_bag(path)


def test_info_reports_what_was_written(mission):
    path, truth = mission
    s = summarize(path)
    assert {t.name: t.count for t in s.topics} == truth.counts
    assert s.message_count == sum(truth.counts.values())
    assert s.start_ns == 1000 * 10**9                      # first stamp written
    assert s.end_ns == int(round((1000.0 + truth.odom[-1, 0]) * 1e9))
    assert s.duration_ns == s.end_ns - s.start_ns
    assert {t.name: t.type for t in s.topics}['/uav/odom'] == 'nav_msgs/msg/Odometry'
    assert all(t.serialization_format == 'cdr' for t in s.topics)
    latched = {t.name for t in s.topics
               if all(q.durability.name == 'TRANSIENT_LOCAL' for q in t.offered_qos)}
    assert latched == {'/planned_path', '/interrupt_point'}
    text = format_summary(s)
    assert f'Messages:          {s.message_count}' in text
    assert 'Topic: /uav/odom | Type: nav_msgs/msg/Odometry | Count: 120 | ' \
           'Serialization Format: cdr' in text


def test_bag_opens_in_rosbags_and_in_mcap_ros2_and_every_message_decodes(mission):
    path, truth = mission
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        n = sum(1 for c, _, d in reader.messages() if store.deserialize_cdr(d, c.msgtype))
    assert n == sum(truth.counts.values())
    counts = {}
    with open(next(path.glob('*.mcap')), 'rb') as fh:
        for _, channel, _, decoded in make_reader(
                fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/uav/odom':
                assert decoded.child_frame_id == 'base_link'
    assert counts == truth.counts


def test_info_cli_and_clear_errors(mission, tmp_path, capsys):
    path, _ = mission
    assert bag.main(['info', str(path)]) == 0
    assert 'Duration:' in capsys.readouterr().out
    assert bag.main(['info', str(tmp_path / 'nope')]) == 1
    err = capsys.readouterr().err
    assert 'is not a directory' in err and 'Traceback' not in err
    (path / 'metadata.yaml').unlink()
    assert bag.main(['info', str(path)]) == 1
    assert 'uav-bag reindex' in capsys.readouterr().err
    with pytest.raises(BagError, match='no .mcap'):
        reindex(tmp_path)


def _crashed_bag(tmp_path, n_flushed, n_unflushed, garbage=b''):
    """Leave a bag as a SIGKILL does: flushed chunks on disk, no summary, no metadata.yaml."""
    store = get_typestore(Stores.ROS2_JAZZY)
    Str = store.types['std_msgs/msg/String']
    live = tmp_path / 'live'
    writer = Writer(live, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=store)
    for i in range(n_flushed + n_unflushed):
        writer.write(conn, 10**9 + i, store.serialize_cdr(Str(data=f'm{i}'), conn.msgtype))
        if i % 7 == 6 or i == n_flushed - 1:
            if i < n_flushed:
                assert flush_writer(writer)
    crashed = tmp_path / 'crashed'
    crashed.mkdir()
    shutil.copy(live / 'live.mcap', crashed / 'crashed.mcap')   # what is on disk now
    with open(crashed / 'crashed.mcap', 'ab') as fh:
        fh.write(garbage)
    writer.close()
    return crashed


@pytest.mark.parametrize('garbage', [b'', b'\x06\x10\x00\x00'])
def test_reindex_recovers_every_flushed_message(tmp_path, garbage):
    crashed = _crashed_bag(tmp_path, n_flushed=30, n_unflushed=5, garbage=garbage)
    with pytest.raises(BagError):
        summarize(crashed)
    res = reindex(crashed)
    assert res.message_count == 30 and res.truncated
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(crashed) as reader:
        got = [(t, store.deserialize_cdr(d, c.msgtype).data) for c, t, d in reader.messages()]
    assert got == [(10**9 + i, f'm{i}') for i in range(30)]
    assert summarize(crashed).message_count == 30
    assert [p.name for p in crashed.iterdir()] and not list(tmp_path.glob('.reindex-*'))


def test_reindex_of_a_complete_bag_keeps_everything(mission):
    path, truth = mission
    res = reindex(path)
    assert res.counts == truth.counts and not res.truncated
    s = summarize(path)
    assert {t.name: t.count for t in s.topics} == truth.counts
    latched = {t.name for t in s.topics
               if all(q.durability.name == 'TRANSIENT_LOCAL' for q in t.offered_qos)}
    assert latched == {'/planned_path', '/interrupt_point'}     # QoS carried over
    assert np.isclose(s.duration_ns, truth.odom[-1, 0] * 1e9, rtol=0, atol=1)
