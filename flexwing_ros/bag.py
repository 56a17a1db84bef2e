"""rosbag2 bags (MCAP storage, CDR, version 9): record, read, inspect, verify, repair.

:class:`BagRecorder` streams messages into a rosbag2 directory (``metadata.yaml`` + one MCAP file
with every message definition embedded in its schemas and the offered QoS of each topic in the
channel metadata), through :class:`_McapWriter`. Every chunk carries the CRC-32 of its
records. A chunk ends when a message's stamp reaches the next multiple of ``chunk_period`` of
simulated time (or the chunk reaches :data:`CHUNK_BYTES`), and is handed to the operating system
at once. So the file depends only on the messages and their order, never on wall time; memory
stays flat however long the run; and a process that dies, even by SIGKILL, leaves a readable
MCAP missing at most the chunk in progress. :func:`reindex` then rebuilds the summary and
``metadata.yaml`` from what reached the disk.

:func:`read_messages` iterates a bag (decoded with :data:`flexwing_ros.msgs.TYPESTORE`),
:func:`bag_info` summarizes one and :func:`verify_bag` checks every chunk's CRC.
"""

from __future__ import annotations

import errno
import logging
import os
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from flexwing_ros import __version__
from flexwing_ros.errors import BagError
from flexwing_ros.msgs import TYPESTORE

if TYPE_CHECKING:
    from rosbags.rosbag2 import Reader

log = logging.getLogger(__name__)

BAG_VERSION = 9
#: metadata.yaml's ros_distro: the distribution whose message definitions the bags use (the
#: typestore's ROS 2 Jazzy types, flexwing_ros.msgs).
ROS_DISTRO = "jazzy"
_INFINITE = QosTime(sec=2147483647, nsec=4294967295)

#: Simulated time (s) after which the recorder closes a chunk and writes it out: the most of a
#: recording that a killed process can lose. One 2 ms step of the default config is about ten
#: messages and 9 KB; a chunk per 10 ms keeps the per-chunk cost (index records, CRC, one write
#: call) small per step and the file overhead near 1 %.
CHUNK_PERIOD = 0.01

#: A chunk is closed earlier when its records reach this size (as rosbag2 and the mcap library do).
CHUNK_BYTES = 1 << 20


def qos_profile(*, reliable: bool = True, transient_local: bool = False, depth: int = 100,
                keep_all: bool = False) -> Qos:
    """A rosbag2 offered-QoS profile (what ``ros2 bag`` records and replays with). ``keep_all``:
    the publisher keeps every sample (``depth`` is then only its queue's size)."""
    return Qos(
        history=QosHistory.KEEP_ALL if keep_all else QosHistory.KEEP_LAST,
        depth=depth,
        reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


_SEPARATOR = "=" * 80 + "\n"


def schema_text(typename: str) -> tuple[str, str]:
    """The MCAP schema (encoding, text) of ``typename``: its definition, then each type it uses
    after a ``MSG: pkg/Name`` line, as ``ros2 bag`` embeds them. A flexwing_msgs type is its own
    .msg file, comments included, so readers such as Foxglove show every field's unit; the
    standard types it uses are as the typestore generates them (it has no comments for them)."""
    from flexwing_ros.msgs import CUSTOM_TYPES, MSG_DIR

    msgdef, _ = TYPESTORE.generate_msgdef(typename, ros_version=2)
    if msgdef.startswith(_SEPARATOR + "IDL: "):
        return "ros2idl", msgdef
    sections = msgdef.split(_SEPARATOR)
    if typename in CUSTOM_TYPES:
        sections[0] = (MSG_DIR / f"{typename.rsplit('/', 1)[1]}.msg").read_text().rstrip("\n") + "\n"
    for i, section in enumerate(sections[1:], 1):
        head, _, _body = section.partition("\n")
        dep = head.removeprefix("MSG: ").replace("/", "/msg/", 1)
        if dep in CUSTOM_TYPES:
            sections[i] = head + "\n" + (MSG_DIR / f"{dep.rsplit('/', 1)[1]}.msg").read_text().rstrip("\n") + "\n"
    return "ros2msg", _SEPARATOR.join(sections)


#: File in the bag directory holding the custom data from the moment the bag is opened.
CUSTOM_DATA_FILE = "flexwing_custom_data.yaml"

#: The default offered QoS: reliable, volatile, keep last 100.
DEFAULT_QOS = qos_profile()


def _qos_dicts(profiles: list[Qos]) -> list[dict[str, Any]]:
    """Offered QoS as rosbag2's version-9 metadata lists it (rosbags' ``dump_qos_v9``, whose
    module would import rosbags' whole bag reader at start-up; test_bag.py holds the two equal)."""

    def span(t: QosTime) -> dict[str, int]:
        return {"sec": t.sec, "nsec": t.nsec}

    return [{"history": q.history.name.lower(), "depth": q.depth, "reliability": q.reliability.name.lower(),
             "durability": q.durability.name.lower(), "deadline": span(q.deadline), "lifespan": span(q.lifespan),
             "liveliness": q.liveliness.name.lower(), "liveliness_lease_duration": span(q.liveliness_lease_duration),
             "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions} for q in profiles]


_QOS_YAML: dict[Qos, str] = {}


def _dump_qos(profiles: list[Qos]) -> str:
    """Offered QoS as rosbag2 stores it in MCAP channel metadata (a YAML list); each profile's text
    made once (the graph's fifteen topics have three profiles)."""
    import yaml

    key = tuple(profiles)
    got = _QOS_YAML.get(key)
    if got is None:
        got = _QOS_YAML[key] = yaml.safe_dump(_qos_dicts(profiles), default_flow_style=False).strip()
    return got


_RECORD_HEADER = struct.Struct("<BQ")
_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_MESSAGE_INDEX = 2, 3, 4, 5, 6, 7


def _size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 100_000 else f"{n / 1e3:.1f} kB"


_U32 = struct.Struct("<I")
_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length; channel, sequence, log and publish time
_INDEX_ENTRY = struct.Struct("<QQ")  # log time, offset of the message in the chunk's records


def _str(text: str) -> bytes:
    raw = text.encode()
    return _U32.pack(len(raw)) + raw


def _record(op: int, body: bytes) -> bytes:
    return _RECORD_HEADER.pack(op, len(body)) + body


class _McapWriter:
    """A minimal chunked MCAP writer (uncompressed chunks, each with its CRC-32, full summary).

    Why not the mcap library's ``Writer``: it builds the same file but costs 36-53 us per message
    against 8-14 us here (4808 messages of 900 bytes, 10 ms chunks, a loaded 2-core machine), i.e.
    0.4-0.5 ms of every 2 ms step of the default graph, a quarter of the real-time budget. rosbags'
    writer writes CRC 0. test/test_bag_integrity.py keeps this writer equal to the library's:
    the same calls give the same schemas, channels, messages and statistics through mcap's reader
    with CRC validation.

    The file only ever grows by whole chunks, each followed by its message indexes, written with
    one ``os.write`` call as :meth:`end_chunk` ends it; what is on the file is therefore always a
    readable MCAP prefix (:attr:`on_disk` bytes). Schemas and channels are written into the chunk
    of their first message (so a recording cut short keeps them) and repeated in the summary.
    Everything written depends only on the calls made, never on the time or the machine.
    """

    def __init__(self, fd: int, library: str) -> None:
        self.fd = fd
        self.on_disk = 0
        self._out = bytearray(_MAGIC)
        self._out += _record(1, _str("ros2") + _str(library))
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk = bytearray()  # records of the chunk in progress
        self._index: dict[int, bytearray] = {}  # channel -> its index entries in the chunk
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}
        self._start = 0
        self._end = 0
        self.messages = 0
        self.pending = 0  # messages in the chunk in progress
        self.push()

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        rec = _record(_OP_SCHEMA, struct.pack("<H", sid) + _str(name) + _str(encoding) + _U32.pack(len(data)) + data)
        self._schemas.append(rec)
        self._chunk += rec
        return sid

    def add_channel(self, topic: str, schema_id: int, encoding: str, metadata: dict[str, str]) -> int:
        cid = len(self._channels) + 1
        meta = b"".join(_str(k) + _str(v) for k, v in sorted(metadata.items()))
        rec = _record(_OP_CHANNEL, struct.pack("<HH", cid, schema_id) + _str(topic) + _str(encoding)
                      + _U32.pack(len(meta)) + meta)
        self._channels.append(rec)
        self._counts[cid] = 0
        self._chunk += rec
        return cid

    def add_message(self, cid: int, stamp: int, data: bytes | memoryview) -> None:
        chunk = self._chunk
        if not self.pending:
            self._chunk_start = self._chunk_end = stamp
        elif stamp < self._chunk_start:
            self._chunk_start = stamp
        elif stamp > self._chunk_end:
            self._chunk_end = stamp
        index = self._index.get(cid)
        if index is None:
            index = self._index[cid] = bytearray()
        index += _INDEX_ENTRY.pack(stamp, len(chunk))
        chunk += _MSG_HEAD.pack(_OP_MESSAGE, 22 + len(data), cid, 0, stamp, stamp)
        chunk += data
        self._counts[cid] += 1
        self.pending += 1

    @property
    def chunk_size(self) -> int:
        return len(self._chunk)

    def end_chunk(self) -> None:
        """Append the chunk in progress and its indexes to the output (nothing if it holds no message)."""
        if not self.pending:
            return
        records = bytes(self._chunk)
        body = (struct.pack("<QQQI", self._chunk_start, self._chunk_end, len(records), zlib.crc32(records))
                + _str("") + struct.pack("<Q", len(records)) + records)
        chunk_offset = self.on_disk + len(self._out)
        self._out += _record(_OP_CHUNK, body)
        indexes_offset = self.on_disk + len(self._out)
        offsets = bytearray()
        for cid in sorted(self._index):
            offsets += struct.pack("<HQ", cid, self.on_disk + len(self._out))
            entries = self._index[cid]
            self._out += _record(_OP_MESSAGE_INDEX, struct.pack("<H", cid) + _U32.pack(len(entries)) + entries)
        self._chunk_indexes.append(_record(8, struct.pack("<QQQQ", self._chunk_start, self._chunk_end, chunk_offset,
                                                           indexes_offset - chunk_offset)
                                           + _U32.pack(len(offsets)) + offsets
                                           + struct.pack("<Q", self.on_disk + len(self._out) - indexes_offset)
                                           + _str("") + struct.pack("<QQ", len(records), len(records))))
        if self.messages == 0:
            self._start, self._end = self._chunk_start, self._chunk_end
        else:
            self._start, self._end = min(self._start, self._chunk_start), max(self._end, self._chunk_end)
        self.messages += self.pending
        self.pending = 0
        self._chunk = bytearray()
        self._index = {}

    def push(self) -> None:
        """Write the output to the file (raises OSError; the file may then end in a torn record)."""
        view = memoryview(self._out)
        done = 0
        try:
            while done < len(view):
                done += os.write(self.fd, view[done:])
        finally:
            view.release()
            self.on_disk += done
            del self._out[:done]

    def finish(self) -> None:
        """Append the data end, the summary (schemas, channels, chunk indexes, statistics,
        offsets), the footer with the summary CRC and the closing magic."""
        self.end_chunk()
        self._out += _record(15, _U32.pack(0))  # data end (no data-section CRC: each chunk has its own)
        summary_start = self.on_disk + len(self._out)
        summary = bytearray()
        groups = []
        stats = (struct.pack("<QHIIIIQQ", self.messages, len(self._schemas), len(self._channels), 0, 0,
                             len(self._chunk_indexes), self._start, self._end)
                 + _U32.pack(10 * len(self._counts))
                 + b"".join(struct.pack("<HQ", cid, n) for cid, n in sorted(self._counts.items())))
        for op, recs in ((_OP_SCHEMA, self._schemas), (_OP_CHANNEL, self._channels), (8, self._chunk_indexes),
                         (11, [_record(11, stats)])):
            if recs:
                groups.append((op, summary_start + len(summary), sum(len(r) for r in recs)))
                for r in recs:
                    summary += r
        offsets_start = summary_start + len(summary)
        for op, start, length in groups:
            summary += _record(14, struct.pack("<BQQ", op, start, length))
        crc = zlib.crc32(struct.pack("<BQQQ", _OP_FOOTER, 20, summary_start, offsets_start), zlib.crc32(summary))
        self._out += summary
        self._out += _record(_OP_FOOTER, struct.pack("<QQI", summary_start, offsets_start, crc))
        self._out += _MAGIC
        self.push()


class BagRecorder:
    """Stream messages into a new rosbag2 (MCAP) directory.

    Use as a context manager, or call :meth:`close`. Topics are added on first use or explicitly
    with :meth:`add_topic`.

    Args:
        path: the bag directory to create (must not exist).
        chunk_period: simulated seconds a chunk spans at most (default :data:`CHUNK_PERIOD`): a
            chunk is closed and written to the file before the first message stamped at or after
            the next multiple of it, so a killed recording loses at most the chunk in progress.
        custom_data: string key/values stored in ``metadata.yaml`` (config name, seed, ...).

    Attributes:
        message_count: messages given to :meth:`write`.
        messages_written, bytes_written, last_time_ns: messages and bytes in whole chunks on
            disk, and the latest stamp among those messages (what a crash now would keep).
        error: the :class:`BagError` a failed write raised (the recorder is closed then).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_period: float | None = None,
        custom_data: dict[str, str] | None = None,
    ) -> None:
        if chunk_period is None:
            chunk_period = CHUNK_PERIOD
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists already; choose another --out or remove it")
        if not chunk_period > 0:
            raise BagError(f"chunk_period must be > 0 s, got {chunk_period}")
        self.custom_data = {"flexwing_version": __version__, **{str(k): str(v) for k, v in (custom_data or {}).items()}}
        self.chunk_period_ns = max(1, round(chunk_period * 1e9))
        self._connections: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._qos: dict[str, Qos] = {}
        self._schemas: dict[str, int] = {}
        self._counts: dict[str, int] = {}
        self.message_count = 0
        self.messages_written = 0
        self.bytes_written = 0
        self.last_time_ns: int | None = None
        self.error: BagError | None = None
        self.closed = False
        self._start_ns: int | None = None
        self._end_ns = 0
        self._pending = 0
        self._pending_last: int | None = None
        self._boundary = 0
        self._fd = -1
        import yaml

        created = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.mkdir()
            created = True
            # rosbag2 writes custom_data into metadata.yaml only at close; keep a copy from the
            # start so that `flexwing bag reindex` can restore it after a crash
            (self.path / CUSTOM_DATA_FILE).write_text(yaml.safe_dump(self.custom_data, sort_keys=True))
            self._fd = os.open(self.mcap_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            self._writer = _McapWriter(self._fd, f"flexwing_ros-{__version__}")
        except OSError as exc:
            if self._fd >= 0:
                os.close(self._fd)
            if created:  # nothing half-made left behind (a full disk at the very start)
                import shutil

                shutil.rmtree(self.path, ignore_errors=True)
            raise BagError(f"cannot create bag {self.path}: {exc.strerror or exc}") from None

    @property
    def mcap_path(self) -> Path:
        """The MCAP file inside the bag directory."""
        return self.path / f"{self.path.name}.mcap"

    def add_topic(self, topic: str, typename: str, qos: Qos | None = None) -> None:
        """Declare ``topic`` with message type ``typename`` and its offered QoS."""
        if topic in self._connections:
            if self._types[topic] != typename:
                raise BagError(f"topic {topic} recorded as {self._types[topic]}, not {typename}")
            return
        if typename not in TYPESTORE.types:
            raise BagError(f"unknown message type {typename} for topic {topic}")
        self._check_open()
        if typename not in self._schemas:
            encoding, msgdef = schema_text(typename)
            self._schemas[typename] = self._writer.add_schema(typename, encoding, msgdef.encode())
        qos = qos or DEFAULT_QOS
        self._connections[topic] = self._writer.add_channel(
            topic, self._schemas[typename], "cdr", {"offered_qos_profiles": _dump_qos([qos])}
        )
        self._types[topic] = typename
        self._qos[topic] = qos
        self._counts[topic] = 0

    def write(self, topic: str, typename: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Record one CDR-serialized message received at ``timestamp_ns`` (simulated time)."""
        cid = self._connections.get(topic)
        if cid is None or self.error is not None or self.closed:
            if self.error is not None or self.closed:
                self._check_open()
            if cid is None:
                self.add_topic(topic, typename)
                cid = self._connections[topic]
        stamp = timestamp_ns if type(timestamp_ns) is int else int(timestamp_ns)
        if type(data) is not bytes:
            data = bytes(data)
        pending = self._pending
        if pending and stamp >= self._boundary:
            self._end_chunk()
            pending = 0
        if not pending:
            self._boundary = (stamp // self.chunk_period_ns + 1) * self.chunk_period_ns
            self._pending_last = stamp
        elif stamp > self._pending_last:  # type: ignore[operator]
            self._pending_last = stamp
        self._pending = pending + 1
        self._writer.add_message(cid, stamp, data)
        self.message_count += 1
        self._counts[topic] += 1
        # comparisons, not min()/max(): a few microseconds of every message
        start = self._start_ns
        if start is None or stamp < start:
            self._start_ns = stamp
        if stamp > self._end_ns:
            self._end_ns = stamp
        if len(self._writer._chunk) >= CHUNK_BYTES:
            self._end_chunk()

    def write_msg(self, topic: str, typename: str, timestamp_ns: int, msg: Any) -> None:
        """Serialize ``msg`` to CDR and record it."""
        self.write(topic, typename, timestamp_ns, TYPESTORE.serialize_cdr(msg, typename))

    def flush(self) -> None:
        """Close the chunk in progress and write it to the file."""
        self._check_open()
        self._end_chunk()

    def _check_open(self) -> None:
        if self.error is not None:
            raise self.error
        if self.closed:
            raise BagError(f"bag {self.path} is closed")

    def _end_chunk(self) -> None:
        if self._pending:
            self._writer.end_chunk()
            self._push()

    def _push(self) -> None:
        """Write what the mcap writer has produced; on failure keep the file a clean prefix."""
        try:
            self._writer.push()
        except OSError as exc:
            self._fail(exc)
        self.bytes_written = self._writer.on_disk
        self.messages_written += self._pending
        if self._pending_last is not None:
            last = self._pending_last
            self.last_time_ns = last if self.last_time_ns is None else max(self.last_time_ns, last)
        self._pending = 0
        self._pending_last = None

    def _fail(self, exc: OSError) -> None:
        """A write failed (full disk, file too large): cut the torn tail, close, raise a BagError."""
        good = self.bytes_written  # the end of the last whole push
        try:
            os.ftruncate(self._fd, good)  # frees space: possible on a full disk
        except OSError:
            pass
        os.close(self._fd)
        self.closed = True
        reason = {errno.ENOSPC: "the disk is full", errno.EFBIG: "the file size limit is reached",
                  errno.EDQUOT: "the disk quota is reached"}.get(exc.errno or 0, exc.strerror or str(exc))
        upto = f" up to sim time {self.last_time_ns * 1e-9:.3f} s" if self.last_time_ns is not None else ""
        err = BagError(
            f"cannot write bag {self.path}: {reason}; {self.messages_written} of {self.message_count} messages "
            f"({_size(good)}){upto} are in it, recover them with `flexwing bag reindex {self.path}` "
            f"on a disk with room"
        )
        err.messages_written = self.messages_written  # type: ignore[attr-defined]
        err.bytes_written = good  # type: ignore[attr-defined]
        err.last_time_ns = self.last_time_ns  # type: ignore[attr-defined]
        err.path = str(self.path)  # type: ignore[attr-defined]
        self.error = err
        raise err

    def close(self) -> None:
        """Write the MCAP summary and ``metadata.yaml``. Safe to call twice.

        After a failed write (:attr:`error` set) it does nothing: the failure was raised already,
        and the file holds every whole chunk, ready for :func:`reindex`.
        """
        if self.closed:
            return
        self._end_chunk()  # the last messages first, on their own: they survive a full disk at the summary
        try:
            self._writer.finish()
            os.fsync(self._fd)
        except OSError as exc:
            self._fail(exc)
        self.bytes_written = self._writer.on_disk
        os.close(self._fd)
        self.closed = True
        topics = [(topic, self._types[topic], _qos_dicts([self._qos[topic]]), self._counts[topic])
                  for topic in self._connections]
        start = self._start_ns or 0
        duration = self._end_ns - start if self.message_count else 0
        try:
            _write_metadata_file(self.path, self.mcap_path.name, topics, start, duration, self.custom_data, ROS_DISTRO)
        except OSError as exc:
            raise BagError(f"cannot write {self.path / 'metadata.yaml'}: {exc.strerror or exc}; the MCAP is "
                           f"complete, `flexwing bag reindex {self.path}` rebuilds it on a disk with room") from None

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _write_metadata_file(bag: Path, mcap_name: str, topics: list[tuple[str, str, Any, int]], start: int,
                         duration: int, custom: dict[str, str], distro: str) -> None:
    """Write ``metadata.yaml`` as rosbag2 does (through a temporary file, removed on failure).

    ``topics`` holds (name, type, offered QoS as rosbag2's YAML list, message count).
    """
    import yaml

    count = sum(t[3] for t in topics)
    info = {
        "rosbag2_bagfile_information": {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [mcap_name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name,
                        "type": typename,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": qos,
                        "type_description_hash": TYPESTORE.hash_rihs01(typename) if typename in TYPESTORE.types else "",
                    },
                    "message_count": n,
                }
                for name, typename, qos, n in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": mcap_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": custom or None,
            "ros_distro": distro,
        }
    }
    tmp = bag / "metadata.yaml.tmp"
    try:
        tmp.write_text(yaml.safe_dump(info, sort_keys=False))
        tmp.replace(bag / "metadata.yaml")
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


# ---------------------------------------------------------------------------------------------
# Reading.


@dataclass(frozen=True)
class BagMessage:
    """One recorded message."""

    topic: str
    typename: str
    timestamp_ns: int
    data: bytes

    def decode(self) -> Any:
        """The message as a typestore dataclass.

        Raises:
            BagError: the bytes are not a valid CDR message of the topic's type (a damaged bag).
        """
        try:
            return TYPESTORE.deserialize_cdr(self.data, self.typename)
        except Exception as exc:  # noqa: BLE001 - rosbags raises SerdeError, struct, index, unicode errors
            raise BagError(
                f"the message on {self.topic} at sim time {self.timestamp_ns * 1e-9:.6f} s is not a valid "
                f"{self.typename} ({type(exc).__name__}: {exc}); the bag is damaged"
            ) from None


def _reader_api() -> tuple[type[Reader], type[Exception]]:
    """rosbags' bag reader and its error, imported when a bag is read (the package loads every
    storage plugin: a recording run never needs it)."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    return Reader, ReaderError


def _open_reader(path: str | Path) -> Reader:
    Reader, ReaderError = _reader_api()  # noqa: N806 - the classes' own names
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag not found: {path}")
    if path.is_file():
        raise BagError(f"{path} is a file; give the bag directory (the one holding metadata.yaml)")
    if not (path / "metadata.yaml").exists():
        if not any(path.glob("*.mcap")):  # nothing reindex could recover: not a bag at all
            raise BagError(f"{path} is not a bag: it holds no metadata.yaml and no .mcap file")
        raise BagError(
            f"{path} has no metadata.yaml (did the recording die?); repair it with: flexwing bag reindex {path}"
        )
    try:
        reader = Reader(path)
        reader.open()
    except ReaderError as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from None
    return reader


def read_messages(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Iterate the messages of a bag in timestamp order, optionally only ``topics``.

    Raises:
        BagError: the bag cannot be opened, or a chunk read fails its CRC (the message names the
            chunk's topics and time range).
    """
    reader = _open_reader(path)
    _, ReaderError = _reader_api()  # noqa: N806
    try:
        wanted = set(topics) if topics is not None else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, timestamp, data in reader.messages(connections=conns):
            yield BagMessage(conn.topic, conn.msgtype, timestamp, bytes(data))
    except ReaderError as exc:
        _raise_if_corrupt(Path(path))
        raise BagError(f"cannot read bag {path}: {exc}") from None
    finally:
        reader.close()


def read_topic(path: str | Path, topic: str) -> list[Any]:
    """All decoded messages of one topic."""
    return [m.decode() for m in read_messages(path, [topic])]


@dataclass
class TopicInfo:
    """What ``bag info`` reports for a topic."""

    name: str
    type: str
    count: int
    rate_hz: float
    qos: str = ""


@dataclass
class BagInfo:
    """Summary of a bag."""

    path: str
    storage: str
    version: int
    start_ns: int
    duration_ns: int
    message_count: int
    size_bytes: int
    topics: list[TopicInfo] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)


def bag_info(path: str | Path) -> BagInfo:
    """Topics, types, counts, duration and rates of a bag."""
    reader = _open_reader(path)
    try:
        duration = max(0, reader.duration - 1) if reader.message_count else 0
        topics = []
        for topic, meta in sorted(reader.topics.items()):
            count = meta.msgcount
            rate = (count - 1) / (duration * 1e-9) if count > 1 and duration > 0 else 0.0
            qos = ""
            conns = [c for c in reader.connections if c.topic == topic]
            if conns and getattr(conns[0].ext, "offered_qos_profiles", None):
                q = conns[0].ext.offered_qos_profiles[0]
                keep = "keep all" if q.history == QosHistory.KEEP_ALL else f"depth {q.depth}"
                qos = f"{q.reliability.name.lower()}, {q.durability.name.lower()}, {keep}"
            topics.append(TopicInfo(topic, meta.msgtype or "", count, rate, qos))
        size = sum(p.stat().st_size for p in Path(path).iterdir() if p.is_file())
        meta = _metadata(Path(path))
        custom = {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()}
        return BagInfo(
            path=str(path),
            storage=str(meta.get("storage_identifier", "mcap")),
            version=int(meta.get("version", 0)),
            start_ns=reader.start_time if reader.message_count else 0,
            duration_ns=duration,
            message_count=reader.message_count,
            size_bytes=size,
            topics=topics,
            custom_data=custom,
        )
    finally:
        reader.close()


def _metadata(path: Path) -> dict[str, Any]:
    import yaml

    try:
        data = yaml.safe_load((path / "metadata.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f"cannot read {path / 'metadata.yaml'}: {exc}") from None
    return dict(data.get("rosbag2_bagfile_information") or {})


def format_bag_info(info: BagInfo) -> str:
    """Human-readable ``bag info`` text (like ``ros2 bag info``)."""
    lines = [
        f"Files:        {info.path}",
        f"Bag size:     {info.size_bytes / 1024:.1f} KiB",
        f"Storage:      {info.storage} (rosbag2 version {info.version})",
        f"Duration:     {info.duration_ns * 1e-9:.3f} s",
        f"Start:        {info.start_ns * 1e-9:.3f} s (simulated time)",
        f"Messages:     {info.message_count}",
        "Topics:",
    ]
    width = max((len(t.name) for t in info.topics), default=0)
    twidth = max((len(t.type) for t in info.topics), default=0)
    for t in info.topics:
        lines.append(
            f"  {t.name:<{width}}  {t.type:<{twidth}}  {t.count:>8} msgs  {t.rate_hz:9.2f} Hz  [{t.qos}]"
        )
    if info.custom_data:
        lines.append("Custom data:")
        for k, v in sorted(info.custom_data.items()):
            text = str(v)
            if "\n" in text:  # e.g. the resolved config of the run: name it, do not flood the summary
                text = f"({text.count(chr(10)) + 1} lines of YAML)"
            lines.append(f"  {k}: {text}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Integrity: a scan of the MCAP records, chunk by chunk.


@dataclass
class ChunkCheck:
    """One chunk as :func:`scan_mcap` found it."""

    offset: int
    start_ns: int
    end_ns: int
    messages: int
    channel_ids: list[int]
    #: True: CRC matches; False: damaged (see ``problem``); None: written without a CRC.
    crc_ok: bool | None
    problem: str = ""


@dataclass
class McapScan:
    """What a sequential read of an MCAP file found."""

    path: Path
    schemas: dict[int, Any] = field(default_factory=dict)
    channels: dict[int, Any] = field(default_factory=dict)
    chunks: list[ChunkCheck] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    complete: bool = False  # the footer was reached
    torn: str = ""  # why the scan stopped before the footer ("" when it did not)
    end_offset: int = 0  # where the intact records end

    @property
    def damaged(self) -> list[ChunkCheck]:
        return [c for c in self.chunks if c.crc_ok is False]

    @property
    def unchecked(self) -> int:
        return sum(1 for c in self.chunks if c.crc_ok is None)

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def topics_of(self, chunk: ChunkCheck) -> str:
        names = sorted({self.channels[c].topic if c in self.channels else f"channel {c}" for c in chunk.channel_ids})
        return ", ".join(names) if names else "unknown topics"

    def describe(self, chunk: ChunkCheck) -> str:
        return (f"the chunk of sim time {_span(chunk)} (at byte {chunk.offset}; "
                f"{chunk.messages or 'an unknown number of'} messages on {self.topics_of(chunk)}) {chunk.problem}")


def _span(chunk: ChunkCheck) -> str:
    return f"{chunk.start_ns * 1e-9:.3f}-{chunk.end_ns * 1e-9:.3f} s"


def _chunk_records(body: bytes) -> tuple[Any, bytes, str]:
    """(the Chunk record, its decompressed records, a problem or "") of a chunk record's body."""
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk

    chunk = Chunk.read(ReadDataStream(BytesIO(body)))
    try:
        if chunk.compression == "":
            data = chunk.data
        elif chunk.compression == "zstd":  # rosbag2's own writer may compress chunks
            try:
                from compression import zstd  # type: ignore[import-not-found]  # Python >= 3.14
            except ImportError:
                from backports import zstd  # installed with rosbags

            data = zstd.decompress(chunk.data)
        elif chunk.compression == "lz4":
            import lz4.frame

            data = lz4.frame.decompress(chunk.data)
        else:
            return chunk, b"", f"uses the unsupported compression {chunk.compression!r}"
    except Exception as exc:  # noqa: BLE001 - any decompressor failure means damaged data
        return chunk, b"", f"does not decompress ({exc})"
    if len(data) != chunk.uncompressed_size:
        return chunk, b"", f"holds {len(data)} bytes where its header says {chunk.uncompressed_size}"
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        return chunk, b"", "fails its CRC check (the data was altered after it was written)"
    return chunk, data, ""


def _inner_records(data: bytes) -> Iterator[tuple[int, memoryview]]:
    view = memoryview(data)
    pos = 0
    while pos < len(view):
        if pos + 9 > len(view):
            raise ValueError("a record is cut short")
        op, length = _RECORD_HEADER.unpack_from(view, pos)
        if pos + 9 + length > len(view):
            raise ValueError("a record overruns its chunk")
        yield op, view[pos + 9:pos + 9 + length]
        pos += 9 + length


def scan_mcap(mcap_path: Path, on_message: Any = None) -> McapScan:
    """Read an MCAP file record by record, checking every chunk's CRC.

    Stops quietly at a torn tail (a record cut short, as a killed recording leaves), recording why
    in ``torn``. ``on_message(channel_id, log_time, publish_time, sequence, data)`` is called for
    every message of an intact chunk, in file order.
    """
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, MessageIndex, Schema

    scan = McapScan(mcap_path)

    def take(op: int, body: memoryview, chunk: ChunkCheck | None) -> None:
        if op == _OP_SCHEMA:
            rec = Schema.read(ReadDataStream(BytesIO(body)))
            scan.schemas[rec.id] = rec
        elif op == _OP_CHANNEL:
            rec = Channel.read(ReadDataStream(BytesIO(body)))
            scan.channels[rec.id] = rec
        elif op == _OP_MESSAGE:
            cid, seq, log_time, pub_time = struct.unpack_from("<HIQQ", body, 0)
            scan.counts[cid] = scan.counts.get(cid, 0) + 1
            scan.start_ns = log_time if scan.start_ns is None else min(scan.start_ns, log_time)
            scan.end_ns = max(scan.end_ns, log_time)
            if chunk is not None:
                chunk.messages += 1
                if cid not in chunk.channel_ids:
                    chunk.channel_ids.append(cid)
            if on_message is not None:
                on_message(cid, log_time, pub_time, seq, bytes(body[22:]))

    with mcap_path.open("rb") as f:
        if f.read(8) != _MAGIC:
            raise BagError(f"{mcap_path} is not an MCAP file (no MCAP magic at its start)")
        pos = 8
        last_chunk: ChunkCheck | None = None
        while True:
            head = f.read(9)
            if len(head) < 9:
                scan.torn = "the file ends without the MCAP footer" if not head else "the last record is cut short"
                break
            op, length = _RECORD_HEADER.unpack(head)
            if length > (1 << 40):
                scan.torn = f"a record at byte {pos} has an impossible length"
                break
            body = f.read(length)
            if len(body) < length:
                scan.torn = "the last record is cut short"
                break
            if op == _OP_CHUNK:
                try:
                    rec, data, problem = _chunk_records(body)
                except Exception:  # noqa: BLE001 - a chunk header that does not parse
                    scan.torn = f"the chunk at byte {pos} has a damaged header"
                    break
                check = ChunkCheck(pos, rec.message_start_time, rec.message_end_time, 0, [],
                                   None if not rec.uncompressed_crc else not problem, problem)
                if problem:
                    check.crc_ok = False
                scan.chunks.append(check)
                last_chunk = check
                if not problem:
                    try:
                        inner = list(_inner_records(data))
                    except ValueError as exc:
                        check.crc_ok, check.problem = False, f"is malformed ({exc})"
                        inner = []
                    for iop, ibody in inner:
                        try:
                            take(iop, ibody, check)
                        except OSError:  # the caller's own write failing (reindex onto a full disk), not the record
                            raise
                        except Exception as exc:  # noqa: BLE001 - a malformed record inside the chunk
                            check.crc_ok, check.problem = False, f"holds a malformed record ({exc})"
                            break
            elif op == _OP_MESSAGE_INDEX and last_chunk is not None:
                # names the channels (and counts the messages) of a damaged chunk, whose own
                # records cannot be trusted
                try:
                    index = MessageIndex.read(ReadDataStream(BytesIO(body)))
                except Exception:  # noqa: BLE001
                    index = None
                if index is not None and index.channel_id not in last_chunk.channel_ids:
                    last_chunk.channel_ids.append(index.channel_id)
                if index is not None and last_chunk.crc_ok is False:
                    last_chunk.messages += len(index.records)
            elif op in (_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE):
                try:
                    take(op, memoryview(body), None)
                except Exception:  # noqa: BLE001
                    scan.torn = f"the record at byte {pos} is malformed"
                    break
            elif op == _OP_FOOTER:
                scan.complete = True
                pos += 9 + length
                break
            if op not in (_OP_CHUNK, _OP_MESSAGE_INDEX):
                last_chunk = None
            pos += 9 + length
        scan.end_offset = pos
    if scan.torn:
        log.info("MCAP %s ends early: %s", mcap_path, scan.torn)
    return scan


@dataclass
class VerifyReport:
    """What :func:`verify_bag` checked."""

    mcap_path: str
    chunks: int
    messages: int
    unchecked_chunks: int


def verify_bag(path: str | Path) -> VerifyReport:
    """Check the CRC of every chunk of a bag's MCAP.

    Raises:
        BagError: a chunk is damaged (the message names its topics and sim-time range), or the
            file ends early (a recording that died: ``flexwing bag reindex`` repairs it).
    """
    bag = Path(path)
    if not bag.exists():
        raise BagError(f"bag not found: {bag}")
    mcap_path = _find_mcap(bag)
    scan = scan_mcap(mcap_path)
    _raise_damaged(bag, scan)
    if not scan.complete:
        raise BagError(f"{mcap_path} is incomplete ({scan.torn}; did the recording die?); "
                       f"repair it with: flexwing bag reindex {bag}")
    return VerifyReport(str(mcap_path), len(scan.chunks), scan.message_count, scan.unchecked)


def _raise_damaged(bag: Path, scan: McapScan) -> None:
    bad = scan.damaged
    if len(bad) == 1:
        raise BagError(f"bag {bag} is corrupt: {scan.describe(bad[0])}")
    if bad:
        spans = ", ".join(_span(c) for c in bad[:10]) + (", ..." if len(bad) > 10 else "")
        raise BagError(f"bag {bag} is corrupt: {len(bad)} of {len(scan.chunks)} chunks are damaged (sim time {spans}); "
                       f"the first: {scan.describe(bad[0])}")


def _raise_if_corrupt(bag: Path) -> None:
    """After a read failed: raise the precise BagError if a chunk is damaged."""
    try:
        scan = scan_mcap(_find_mcap(bag))
    except BagError:
        return
    _raise_damaged(bag, scan)


# ---------------------------------------------------------------------------------------------
# Repair.


@dataclass
class ReindexReport:
    """What :func:`reindex` found and did."""

    mcap_path: str
    messages: int
    topics: int
    truncated: bool
    rewrote_mcap: bool
    #: damaged chunks at the torn end of a recording that died, left out of the repaired copy
    dropped_chunks: list[str] = field(default_factory=list)


def _find_mcap(path: Path) -> Path:
    if not path.is_dir():
        raise BagError(f"bag directory not found: {path}")
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise BagError(f"{path} holds no .mcap file to reindex")
    if len(files) > 1:
        raise BagError(f"{path} holds several .mcap files; reindex supports one ({', '.join(f.name for f in files)})")
    return files[0]


def reindex(path: str | Path) -> ReindexReport:
    """Rebuild a bag's MCAP summary (when damaged) and its ``metadata.yaml`` from what was written.

    A recording that died leaves an MCAP without summary or footer, possibly ending in a torn
    record, and no ``metadata.yaml``. Every message of an intact chunk is kept; the file is
    rewritten (into a temporary file that replaces the original only once complete) with a full
    summary, and the metadata rebuilt from the channels' embedded QoS and message counts.

    Raises:
        BagError: nothing to recover; a chunk inside the file is damaged (reindex recovers torn
            tails, it does not guess at altered data); or the disk has no room for the copy (the
            bag is left as it was).
    """
    import yaml

    bag = Path(path)
    mcap_path = _find_mcap(bag)
    scan = scan_mcap(mcap_path)
    if not scan.channels:
        raise BagError(f"{mcap_path} holds no readable channel; nothing to recover")
    dropped: list[str] = []
    if not scan.complete and scan.damaged:
        # a recording that died (power loss) can end in a chunk whose bytes never all reached the
        # disk: damaged chunks with no intact one after them are its torn end, not altered data
        first_bad = scan.chunks.index(scan.damaged[0])
        if all(c.crc_ok is False for c in scan.chunks[first_bad:]):
            dropped = [scan.describe(c) for c in scan.chunks[first_bad:]]
            scan.chunks = scan.chunks[:first_bad]
    _raise_damaged(bag, scan)
    truncated = not scan.complete
    rewrote = False
    if truncated:
        _rewrite(bag, mcap_path, scan)
        rewrote = True
    topics = []
    for cid, ch in sorted(scan.channels.items()):
        schema = scan.schemas.get(ch.schema_id)
        qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "[]")) or []
        topics.append((ch.topic, schema.name if schema else "", qos, scan.counts.get(cid, 0)))
    start = scan.start_ns or 0
    duration = scan.end_ns - start + 1 if scan.message_count else 0
    custom = {**_sidecar(bag), "reindexed_by": f"flexwing_ros {__version__}"}
    try:
        _write_metadata_file(bag, mcap_path.name, topics, start, duration, custom, ROS_DISTRO)
    except OSError as exc:
        raise BagError(f"cannot write {bag / 'metadata.yaml'}: {exc.strerror or exc}; run "
                       f"`flexwing bag reindex {bag}` again on a disk with room") from None
    return ReindexReport(str(mcap_path), scan.message_count, len(scan.channels), truncated, rewrote, dropped)


def _rewrite(bag: Path, mcap_path: Path, scan: McapScan) -> None:
    """Copy the intact messages into a fresh MCAP with a summary, replacing the original."""
    tmp = mcap_path.with_name(mcap_path.name + ".reindex")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        raise BagError(f"{tmp} exists (another reindex running?); remove it and try again") from None
    except OSError as exc:
        raise BagError(f"cannot reindex {bag}: {exc.strerror or exc}") from None
    try:
        try:
            writer = _McapWriter(fd, f"flexwing_ros-{__version__} reindex")
            schema_ids = {sid: writer.add_schema(sc.name, sc.encoding, sc.data)
                          for sid, sc in sorted(scan.schemas.items())}
            channel_ids = {
                cid: writer.add_channel(c.topic, schema_ids.get(c.schema_id, 0), c.message_encoding, dict(c.metadata))
                for cid, c in sorted(scan.channels.items())
            }

            def copy(cid: int, log_time: int, pub_time: int, seq: int, data: bytes) -> None:
                if cid in channel_ids:
                    writer.add_message(channel_ids[cid], log_time, data)
                    if writer.chunk_size >= CHUNK_BYTES:
                        writer.end_chunk()
                        writer.push()

            again = scan_mcap(mcap_path, on_message=copy)
            if again.message_count != scan.message_count:
                raise BagError(f"{mcap_path} changed while it was being reindexed; try again")
            writer.finish()
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise BagError(f"cannot reindex {bag}: {exc.strerror or exc} writing the repaired copy (it needs about "
                       f"{_size(mcap_path.stat().st_size)} free beside the bag); the bag is unchanged") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(mcap_path)


def _sidecar(bag: Path) -> dict[str, str]:
    """The custom data saved when the bag was opened ({} when absent or unreadable)."""
    import yaml

    try:
        data = yaml.safe_load((bag / CUSTOM_DATA_FILE).read_text()) or {}
    except (OSError, yaml.YAMLError):
        return {}
    return {str(k): str(v) for k, v in data.items()} if isinstance(data, dict) else {}


__all__ = [
    "CHUNK_BYTES",
    "CHUNK_PERIOD",
    "DEFAULT_QOS",
    "BagInfo",
    "BagMessage",
    "BagRecorder",
    "ReindexReport",
    "TopicInfo",
    "VerifyReport",
    "bag_info",
    "format_bag_info",
    "qos_profile",
    "read_messages",
    "read_topic",
    "reindex",
    "scan_mcap",
    "verify_bag",
]
