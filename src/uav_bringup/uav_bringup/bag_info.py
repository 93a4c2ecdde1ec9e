"""
``uav-bag info`` and ``uav-bag reindex``: read a bag's summary; rebuild a bag a crash left open.

No rclpy here: both work offline with ``rosbags`` and ``mcap`` only.

``reindex`` reads every complete record of the bag's .mcap file(s) with ``mcap``'s stream reader
(which stops at the first truncated record), and writes them again through ``rosbags`` into a
complete bag of the same name: MCAP summary, message indexes and metadata.yaml, with the topics'
offered QoS profiles carried over from the MCAP channels. A chunk cut by the crash is lost; the
recorder flushes its chunk every second so that is at most the last second (``bag_record``).
"""

from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
import re
import shutil
import tempfile

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
import yaml


class BagError(ValueError):
    """A bag that cannot be read (missing, not a rosbag2, no metadata)."""


@dataclass(frozen=True)
class TopicSummary:
    name: str
    type: str
    count: int
    serialization_format: str
    offered_qos: tuple


@dataclass(frozen=True)
class BagSummary:
    """
    What ``ros2 bag info`` prints.

    Attributes
    ----------
    path : Path
        Bag directory.
    files : tuple of str
        Storage files, relative to ``path``.
    size : int
        Total size of the storage files [bytes].
    storage : str
        Storage identifier (``mcap``).
    start_ns, end_ns, duration_ns : int
        First and last message receive time and their difference [ns].
    message_count : int
        Messages in the bag.
    topics : tuple of TopicSummary
        Per topic, sorted by name.

    """

    path: Path
    files: tuple
    size: int
    storage: str
    start_ns: int
    end_ns: int
    duration_ns: int
    message_count: int
    topics: tuple
    ros_distro: str


def check_bag(path):
    path = Path(path)
    if not path.is_dir():
        raise BagError(f'bag {path} is not a directory')
    if not (path / 'metadata.yaml').is_file():
        mcaps = sorted(path.glob('*.mcap'))
        hint = (f"; it holds {', '.join(p.name for p in mcaps)}: run `uav-bag reindex {path}` "
                f'to rebuild it (the recorder was killed?)') if mcaps else ''
        raise BagError(f'bag {path} has no metadata.yaml{hint}')
    return path


def summarize(path):
    """
    Return the :class:`BagSummary` of a rosbag2 directory.

    Raises
    ------
    BagError
        Not a directory, no metadata.yaml, or a bag rosbags cannot open.

    """
    path = check_bag(path)
    try:
        with Reader(path) as reader:
            topics = []
            for name, info in reader.topics.items():
                conns = info.connections
                topics.append(TopicSummary(
                    name, info.msgtype or '', int(info.msgcount),
                    conns[0].ext.serialization_format if conns else '',
                    tuple(conns[0].ext.offered_qos_profiles) if conns else ()))
            count = int(reader.message_count)
            # rosbags reports end_time exclusive (start + duration + 1): show the last stamp.
            start = int(reader.start_time) if count else 0
            end = int(reader.end_time) - 1 if count else 0
        meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        files = tuple(Path(f).name for f in meta.get('relative_file_paths', []))
        size = sum((path / f).stat().st_size for f in files if (path / f).exists())
        storage = meta.get('storage_identifier', '')
        distro = meta.get('ros_distro', '') or ''
    except BagError:
        raise
    except Exception as err:  # noqa: BLE001 - rosbags raises several error types
        raise BagError(f'cannot read bag {path}: {err}') from None
    return BagSummary(path, files, size, storage, start, end, max(0, end - start), count,
                      tuple(sorted(topics, key=lambda t: t.name)), distro)


def _stamp(ns):
    t = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f'{t.strftime("%b %d %Y %H:%M:%S")}.{ns % 10**9 // 10**6:03d} ({ns / 1e9:.9f})'


def _size(n):
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n:.1f} {unit}' if unit != 'B' else f'{n} B'
        n /= 1024.0
    return f'{n} B'


def format_summary(s):
    """Return the text ``uav-bag info`` prints (the layout of ``ros2 bag info``)."""
    pad = 19
    lines = [f'{"Files:":<{pad}}{", ".join(s.files)}',
             f'{"Bag size:":<{pad}}{_size(s.size)}',
             f'{"Storage id:":<{pad}}{s.storage}',
             f'{"ROS Distro:":<{pad}}{s.ros_distro}',
             f'{"Duration:":<{pad}}{s.duration_ns / 1e9:.9f}s',
             f'{"Start:":<{pad}}{_stamp(s.start_ns)}',
             f'{"End:":<{pad}}{_stamp(s.end_ns)}',
             f'{"Messages:":<{pad}}{s.message_count}']
    head = 'Topic information: '
    if not s.topics:
        lines.append(head)
    for i, t in enumerate(s.topics):
        qos = ','.join(f'{q.reliability.name.lower()}/{q.durability.name.lower()}'
                       for q in t.offered_qos) or '-'
        lines.append(f'{head if i == 0 else " " * len(head)}Topic: {t.name} | Type: {t.type} | '
                     f'Count: {t.count} | Serialization Format: {t.serialization_format} | '
                     f'QoS: {qos}')
    return '\n'.join(lines)


def flush_writer(writer):
    """
    Write the open MCAP chunk of a rosbags ``Writer`` and flush the file; return True if done.

    After this every message written so far is in the file (in the OS page cache, not
    fsync'ed), so a process killed later loses none of them. Uses ``McapWriter.close_chunk``
    of rosbags 0.11.9; returns False (nothing done) for other storages or versions.

    """
    storage = writer.storage
    chunk = getattr(storage, 'chunk', None)
    if storage is None or chunk is None or not hasattr(storage, 'close_chunk'):
        return False
    if chunk.msgs:
        storage.close_chunk()
    storage.bio.flush()
    return True


# --- reindex ------------------------------------------------------------------------------

@dataclass(frozen=True)
class ReindexResult:
    """
    What :func:`reindex` found and wrote.

    Attributes
    ----------
    message_count : int
        Messages written into the rebuilt bag.
    counts : dict
        Messages per topic.
    truncated : bool
        True when a storage file ended in the middle of a record (the crash case).
    files_read : tuple of str
        Storage files read.

    """

    message_count: int
    counts: dict
    truncated: bool
    files_read: tuple


def _scan_mcap(path):
    """Yield ('schema'|'channel'|'message', record) from a possibly truncated MCAP file."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    with open(path, 'rb') as fh:
        reader = StreamReader(fh, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    yield 'schema', record
                elif isinstance(record, Channel):
                    yield 'channel', record
                elif isinstance(record, Message):
                    yield 'message', record
        except Exception:  # noqa: BLE001 - truncated or corrupt tail: stop there
            yield 'truncated', None


def _channel_qos(channel):
    text = channel.metadata.get('offered_qos_profiles', '')
    try:
        return parse_qos(text) if text else []
    except Exception:  # noqa: BLE001 - keep the messages even if the QoS text is bad
        return []


def _register_schema(typestore, name, encoding, text):
    """Register the types of a ros2msg schema (``MSG:`` sections) in ``typestore``."""
    if name in typestore.fielddefs or encoding != 'ros2msg':
        return
    sections = re.split(r'\n?={80}\nMSG: ', text)
    types = {}
    types.update(get_types_from_msg(sections[0], name))
    for sec in sections[1:]:
        sub_name, _, body = sec.partition('\n')
        sub_name = sub_name.strip()
        if '/msg/' not in sub_name:
            sub_name = sub_name.replace('/', '/msg/', 1)
        types.update(get_types_from_msg(body, sub_name))
    typestore.register({k: v for k, v in types.items() if k not in typestore.fielddefs})


def reindex(path):
    """
    Rebuild a bag whose recorder died: complete MCAP summary and metadata.yaml.

    Every complete message of the directory's .mcap files is copied, in file order, into a new
    bag of the same name; the old files are replaced only once the new bag is closed.

    Returns
    -------
    ReindexResult

    Raises
    ------
    BagError
        Not a directory or no .mcap file in it.

    """
    path = Path(path)
    if not path.is_dir():
        raise BagError(f'bag {path} is not a directory')
    mcaps = sorted(path.glob('*.mcap'))
    if not mcaps:
        raise BagError(f'bag {path} holds no .mcap file to reindex')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    tmp_root = Path(tempfile.mkdtemp(prefix='.reindex-', dir=path.parent))
    truncated = False
    counts = {}
    try:
        out = tmp_root / path.name
        writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        for mcap_path in mcaps:
            schemas, channels, conns = {}, {}, {}
            for kind, rec in _scan_mcap(mcap_path):
                if kind == 'truncated':
                    truncated = True
                elif kind == 'schema':
                    schemas[rec.id] = rec
                elif kind == 'channel':
                    channels[rec.id] = rec
                elif kind == 'message':
                    conn = conns.get(rec.channel_id)
                    if conn is None:
                        ch = channels.get(rec.channel_id)
                        schema = schemas.get(ch.schema_id) if ch is not None else None
                        if schema is None:
                            continue  # a message before its channel: cannot type it
                        conn = _add_connection(writer, typestore, ch, schema)
                        conns[rec.channel_id] = conn
                    writer.write(conn, rec.log_time, rec.data)
                    counts[conn.topic] = counts.get(conn.topic, 0) + 1
        writer.close()
        for old in mcaps:
            old.unlink()
        for produced in out.iterdir():
            shutil.move(str(produced), str(path / produced.name))
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return ReindexResult(sum(counts.values()), counts, truncated,
                         tuple(p.name for p in mcaps))


def _add_connection(writer, typestore, channel, schema):
    data = schema.data.decode() if isinstance(schema.data, (bytes, bytearray)) else schema.data
    try:
        _register_schema(typestore, schema.name, schema.encoding, data)
        rihs01 = typestore.hash_rihs01(schema.name)
    except Exception:  # noqa: BLE001 - an exotic definition: keep the data, no hash
        rihs01 = 'RIHS01_' + '0' * 64
    for existing in writer.connections:
        if existing.topic == channel.topic and existing.msgtype == schema.name:
            return existing
    return writer.add_connection(channel.topic, schema.name, msgdef=data, rihs01=rihs01,
                                 serialization_format=channel.message_encoding,
                                 offered_qos_profiles=_channel_qos(channel))
