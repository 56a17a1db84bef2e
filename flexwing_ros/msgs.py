"""Message types of flexwing_ros, read from ``msg_defs/flexwing_msgs/msg/*.msg``.

:data:`TYPESTORE` is a rosbags typestore holding the ROS 2 Jazzy standard types plus every
``flexwing_msgs`` type, registered at import from the ``.msg`` files (the one definition of each
message; there are no hand-written Python copies). Messages are the typestore's dataclasses, so
the same objects serialize to CDR for bags and DDS.

Helpers here build standard headers and times and convert between numpy arrays and the flat
message arrays.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import keyword
import struct
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.base import normalize_fieldname
from rosbags.typesys.store import Typestore

PACKAGE = "flexwing_msgs"

# The message types of the tunnel graph.
T_CLOCK = "rosgraph_msgs/msg/Clock"
T_CONDITION = "flexwing_msgs/msg/TunnelCondition"
T_SERVO = "flexwing_msgs/msg/GustServo"
T_FIELD = "flexwing_msgs/msg/GustField"
T_LOADS = "flexwing_msgs/msg/AeroLoads"
T_STATE = "flexwing_msgs/msg/BeamState"
T_FBG = "flexwing_msgs/msg/FbgScan"
T_ADXL = "flexwing_msgs/msg/Adxl345Raw"
T_IMU = "sensor_msgs/msg/Imu"
T_SHAPE = "flexwing_msgs/msg/WingShape"
T_POINT = "geometry_msgs/msg/PointStamped"
T_MARKERS = "visualization_msgs/msg/MarkerArray"
T_TF = "tf2_msgs/msg/TFMessage"
T_LATTICE = "flexwing_msgs/msg/AeroLattice"


def _msg_dir() -> Path:
    """Locate the msg directory in a source checkout or an installed share/ tree."""
    here = Path(__file__).resolve().parent
    candidates = [
        here.parent / "msg_defs" / PACKAGE / "msg",
        Path(sys.prefix) / "share" / "flexwing_ros" / "msg_defs" / PACKAGE / "msg",
    ]
    for cand in candidates:
        if cand.is_dir() and any(cand.glob("*.msg")):
            return cand
    raise FileNotFoundError(f"cannot find {PACKAGE} message definitions in {candidates}")


MSG_DIR = _msg_dir()

#: Names of every custom message, e.g. ``flexwing_msgs/msg/BeamState``.
CUSTOM_TYPES: tuple[str, ...] = tuple(
    f"{PACKAGE}/msg/{p.stem}" for p in sorted(MSG_DIR.glob("*.msg"))
)


class _OnDemand(dict):  # type: ignore[type-arg]
    """A typestore table whose misses (a lookup, an ``in``) first load the full Jazzy store."""

    def __init__(self, complete: Callable[[], bool]) -> None:
        super().__init__()
        self._complete = complete

    def __missing__(self, key: str) -> Any:
        if self._complete():
            return self[key]
        raise KeyError(key)

    def __contains__(self, key: object) -> bool:
        return dict.__contains__(self, key) or (self._complete() and dict.__contains__(self, key))


class _LazyMsgdef:
    """A rosbags ``Msgdef`` whose name, fields and class are there at once and whose other members
    (the generated serializers) come from rosbags' own ``get_msgdef`` when first asked for."""

    def __init__(self, store: Typestore, typename: str, fields: Any) -> None:
        self.name = typename
        self.fields = [(normalize_fieldname(name), desc) for name, desc in fields]  # as rosbags'
        self.cls = store.types[typename]
        self._store = store

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        full = Typestore.get_msgdef(self._store, self.name)
        for member in dataclasses.fields(full):  # all at once: the next access is a plain attribute
            if member.name not in ("name", "fields", "cls"):
                setattr(self, member.name, getattr(full, member.name))
        return getattr(full, attr)


class _Typestore(Typestore):
    """rosbags' typestore holding the graph's standard types (:mod:`flexwing_ros._std_types`) and
    ours; a standard type outside them loads rosbags' whole ROS 2 Jazzy store on first use, so the
    store answers as ``get_typestore(Stores.ROS2_JAZZY)`` would, without paying for it at start-up."""

    def __init__(self) -> None:
        super().__init__()
        self._full = False
        self._lazy: dict[str, _LazyMsgdef] = {}
        self.types = _OnDemand(self._complete)
        self.fielddefs = _OnDemand(self._complete)

    def get_msgdef(self, typename: str) -> Any:
        """The type's msgdef; its name, fields and class at once, its (de)serializers generated on
        first use: rosbags generates all sixteen of a type (CDR both ways and ends, ROS 1) on its
        first ``get_msgdef``, and most types of a run are only asked for their fields."""
        got = self._lazy.get(typename)
        if got is None:
            if typename in self.cache:
                return self.cache[typename]
            fields = self.fielddefs[typename][1]  # a KeyError for an unknown type, as rosbags'
            got = self._lazy[typename] = _LazyMsgdef(self, typename, fields)
        return got

    def _complete(self) -> bool:
        """Add the Jazzy types not held yet; False when that was done already."""
        if self._full:
            return False
        self._full = True
        full = get_typestore(Stores.ROS2_JAZZY)
        for name, fdef in full.fielddefs.items():
            if not dict.__contains__(self.fielddefs, name):
                dict.__setitem__(self.fielddefs, name, fdef)
                dict.__setitem__(self.types, name, full.types[name])
        return True


def std_fielddefs(store: Any, roots: tuple[str, ...]) -> dict[str, Any]:
    """The field definitions in ``store`` of ``roots`` and of every type they contain, sorted by
    name, node types as plain ints (the table :mod:`flexwing_ros._std_types` holds)."""

    def nested(desc: Any) -> Any:
        if desc[0] == 2:
            yield desc[1]
        elif desc[0] in (3, 4):
            yield from nested(desc[1][0])

    def plain(x: Any) -> Any:
        if isinstance(x, (tuple, list)):
            return type(x)(plain(v) for v in x)
        return int(x) if isinstance(x, int) and not isinstance(x, bool) else x

    seen: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(t for _, desc in store.fielddefs[name][1] for t in nested(desc))
    return {name: plain(store.fielddefs[name]) for name in sorted(seen)}


def _build_typestore() -> Any:
    from flexwing_ros import _std_types

    store = _Typestore()
    store.register(_std_types.FIELDDEFS)
    types: dict[str, Any] = {}
    for name in CUSTOM_TYPES:
        text = (MSG_DIR / f"{name.rsplit('/', 1)[1]}.msg").read_text()
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


#: rosbags typestore: ROS 2 Jazzy standard types + flexwing_msgs.
TYPESTORE = _build_typestore()


def msg_class(typename: str) -> type:
    """The dataclass of message type ``typename`` (e.g. ``sensor_msgs/msg/Imu``)."""
    return TYPESTORE.types[typename]


@functools.lru_cache(maxsize=None)
def _cls(typename: str) -> type:
    return TYPESTORE.types[typename]


_TIME = TYPESTORE.types["builtin_interfaces/msg/Time"]  # fields (sec, nanosec)
_HEADER = TYPESTORE.types["std_msgs/msg/Header"]  # fields (stamp, frame_id)


def time_msg(t: float) -> Any:
    """``builtin_interfaces/msg/Time`` for simulated time ``t`` seconds (t >= 0)."""
    ns = round(t * 1e9)
    return _TIME(ns // 1_000_000_000, ns % 1_000_000_000)


def time_to_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/msg/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_seconds(stamp: Any) -> float:
    """Seconds of a ``builtin_interfaces/msg/Time`` (the double nearest to its nanoseconds / 1e9,
    so ``stamp_seconds(time_msg(t)) == t`` for any t on the nanosecond grid)."""
    return time_to_ns(stamp) / 1e9


def header(t: float, frame_id: str = "wing") -> Any:
    """``std_msgs/msg/Header`` stamped at simulated time ``t``."""
    ns = round(t * 1e9)
    return _HEADER(_TIME(ns // 1_000_000_000, ns % 1_000_000_000), frame_id)


def make(typename: str, **fields: Any) -> Any:
    """Build a message, converting numpy arrays to the dtypes the type expects.

    Fields not given take zero/empty defaults, so callers only name what they fill. Unknown
    fields raise TypeError, a fixed-size array of the wrong length ValueError.
    """
    return builder(typename)(**fields)


_NP_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}
_SCALAR_COERCE = {"string": str, "bool": bool, "float32": float, "float64": float}
_MISSING = object()


def _numeric_array(dtype: Any, count: int | None) -> Callable[[Any], np.ndarray]:
    """Coercion of a numeric array field: a flat C-contiguous array of ``dtype`` (the caller's
    own array when it is one already: messages are read-only once built)."""
    dt = np.dtype(dtype)

    def coerce(value: Any) -> np.ndarray:
        arr = np.asarray(value, dtype=dt)
        if arr.ndim != 1 or not arr.flags.c_contiguous:
            arr = np.ascontiguousarray(arr.ravel())
        if count is not None and arr.size != count:
            raise ValueError(f"fixed array needs {count} values, got {arr.size}")
        return arr

    return coerce


def _field_spec(ftype: Any) -> tuple[Callable[[Any], Any] | None, Callable[[], Any] | Any]:
    """(coercion or None, default) of one field; a callable default is a factory (a fresh value
    per message), anything else an immutable constant."""
    kind = ftype[0]
    if kind == 1:  # base type
        name = ftype[1][0]
        default = "" if name == "string" else (False if name == "bool" else 0)
        return _SCALAR_COERCE.get(name, int), _Const(default)
    if kind == 2:  # a nested message: its own builder with no arguments
        return None, builder(ftype[1])
    if kind in (3, 4):  # array / sequence
        sub, count = ftype[1]
        if sub[0] == 1 and sub[1][0] in _NP_DTYPES:
            dt = _NP_DTYPES[sub[1][0]]
            size = count if kind == 3 else 0
            return _numeric_array(dt, count if kind == 3 else None), functools.partial(np.zeros, size, dtype=dt)
        if kind == 3:
            _, sub_default = _field_spec(sub)
            return list, functools.partial(_fixed_list, sub_default, count)
        return _message_sequence, list
    raise TypeError(f"unsupported field type {ftype}")


def _message_sequence(value: Any) -> Any:
    """Coercion of a sequence of messages: a list, or a :class:`RecordArray` kept as it is."""
    return value if type(value) is RecordArray else list(value)


class _Const:
    """An immutable default (a number, a string, False)."""

    __slots__ = ("value",)

    def __init__(self, value: Any) -> None:
        self.value = value


def _fixed_list(default: Any, count: int) -> list[Any]:
    return [default.value if isinstance(default, _Const) else default() for _ in range(count)]


@functools.lru_cache(maxsize=None)
def builder(typename: str) -> Callable[..., Any]:
    """A fast constructor of ``typename``: ``builder(T)(**fields)`` is ``make(T, **fields)``.

    Generated once per type from its msgdef: keyword arguments in field order, each coerced as
    :func:`make` documents, defaults from prebuilt factories (no msgdef walk per message).
    """
    cls = _cls(typename)
    fields = TYPESTORE.get_msgdef(typename).fields
    env: dict[str, Any] = {"_cls": cls, "_M": _MISSING, "_typename": typename, "_unknown": _unknown_fields}
    params, args = [], []
    for i, (fname, ftype) in enumerate(fields):
        coerce, default = _field_spec(ftype)
        env[f"_c{i}"], env[f"_d{i}"] = coerce, (default.value if isinstance(default, _Const) else default)
        value = fname if coerce is None else f"_c{i}({fname})"
        fallback = f"_d{i}" if isinstance(default, _Const) else f"_d{i}()"
        params.append(f"{fname}=_M")
        args.append(f"({fallback} if {fname} is _M else {value})")
    if not all(name.isidentifier() and not keyword.iskeyword(name) for name, _ in fields):
        return functools.partial(_make_slow, typename)  # a field name Python cannot take as a keyword
    src = (f"def build(*, {', '.join(params + ['**_extra'])}):\n"
           f"    if _extra:\n        _unknown(_typename, _extra)\n"
           f"    return _cls({', '.join(args)})\n")
    exec(compile(src, f"<flexwing_ros.msgs builder {typename}>", "exec"), env)  # noqa: S102 - our own source
    build = env["build"]
    build.__doc__ = f"Build a {typename} (see flexwing_ros.msgs.make)."
    return build


def _unknown_fields(typename: str, extra: dict[str, Any]) -> None:
    raise TypeError(f"{typename} has no field(s) {sorted(extra)}")


def _make_slow(typename: str, **fields: Any) -> Any:
    values = {}
    for fname, ftype in TYPESTORE.get_msgdef(typename).fields:
        coerce, default = _field_spec(ftype)
        if fname in fields:
            value = fields.pop(fname)
            values[fname] = value if coerce is None else coerce(value)
        else:
            values[fname] = default.value if isinstance(default, _Const) else default()
    if fields:
        _unknown_fields(typename, fields)
    return _cls(typename)(**values)


# --- CDR serialization -------------------------------------------------------------------
#
# rosbags' serialize_cdr walks the message field by field (a size pass, then a pack_into per
# field), ~70 us for a BeamState. The serializer below is generated once per type from the same
# msgdefs: runs of scalar fields (nested messages flattened, string lengths and sequence counts
# included) go out in one struct.pack whose padding is precomputed for each of the 8 phases
# the run can start at; numeric arrays go out as one ndarray.tobytes. The bytes are rosbags'
# exactly (little-endian XCDR1, alignment from the end of the 4-byte encapsulation header,
# padding zero, no trailing padding, no alignment of an empty sequence's elements);
# test/test_msgs_cdr.py holds the two equal over random payloads of every graph type.

_CDR_HEADER = b"\x00\x01\x00\x00"  # CDR_LE encapsulation
_SCALAR_FMT = {"bool": "?", "byte": "b", "char": "B", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
               "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q", "float32": "f", "float64": "d"}
_FMT_SIZE = {c: struct.calcsize(c) for c in set(_SCALAR_FMT.values())}
#: _PAD[a][len(buf) & 7]: the zero bytes that align the next item to ``a`` (the buffer holds the
#: 4-byte header, so the CDR position is len(buf) - 4).
_PAD = {a: tuple(bytes(-(n - 4) % a) for n in range(8)) for a in (1, 2, 4, 8)}


def _contiguous(value: Any, dtype: np.dtype) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(value, dtype=dtype).ravel())


class _Unsupported(Exception):
    """A type the generator does not handle: rosbags serializes it."""


class CdrCodeWriter:
    """What the generated CDR serializers (here) and decoders (transport/dds/decode.py) share: the
    source lines, the names they bind, fresh local names, and the scalar run pending as one
    struct."""

    #: the struct character of each ROS scalar type (little-endian CDR)
    SCALAR_FMT = _SCALAR_FMT

    def __init__(self, env: dict[str, Any]) -> None:
        self.lines: list[str] = []
        self.env = env
        self.run: list[tuple[str, str]] = []  # pending scalar run: (expression or local name, struct char)
        self.n = 0

    def var(self, prefix: str) -> str:
        self.n += 1
        return f"{prefix}{self.n}"

    def emit(self, line: str, indent: int) -> None:
        self.lines.append("    " * indent + line)

    def phase_structs(self) -> list[struct.Struct]:
        """The pending run's struct for each phase (byte offset & 7) of the stream: the stream holds
        the 4-byte encapsulation header first, so the CDR position is the offset - 4, and each
        scalar is aligned to its size from there."""
        chars = [c for _, c in self.run]
        structs = []
        for phase in range(8):
            pos, fmt = phase - 4, "<"
            for c in chars:
                size = _FMT_SIZE[c]
                pad = -pos % size
                fmt += "x" * pad + c
                pos += pad + size
            structs.append(struct.Struct(fmt))
        return structs


class _CdrGen(CdrCodeWriter):
    """Generates the source of one type's serializer (the nested types inlined)."""

    def __init__(self) -> None:
        super().__init__({"_PAD": _PAD, "_contiguous": _contiguous, "_ndarray": np.ndarray,
                          "_pack_records": _pack_records, "_RecordArray": RecordArray})
        self.helpers: dict[str, str] = {}

    def flush(self, indent: int) -> None:
        """Emit the pending scalar run as one pack, its padding chosen by the buffer's phase."""
        if not self.run:
            return
        exprs = [e for e, _ in self.run]
        name = self.var("_S")
        self.env[name] = tuple(st.pack for st in self.phase_structs())
        self.emit(f"buf += {name}[len(buf) & 7]({', '.join(exprs)})", indent)
        self.run = []

    def fields(self, typename: str, obj: str, indent: int) -> None:
        for fname, ftype in TYPESTORE.get_msgdef(typename).fields:
            self.field(f"{obj}.{fname}", ftype, indent)

    def field(self, expr: str, ftype: Any, indent: int) -> None:
        kind = ftype[0]
        if kind == 1:
            name = ftype[1][0]
            if name == "string":
                enc = self.var("s")
                self.emit(f"{enc} = {expr}.encode()", indent)
                self.run.append((f"len({enc}) + 1", "I"))
                self.flush(indent)
                self.emit(f"buf += {enc}", indent)
                self.emit("buf.append(0)", indent)
            elif name in _SCALAR_FMT:
                self.run.append((expr, _SCALAR_FMT[name]))
            else:
                raise _Unsupported(name)
        elif kind == 2:
            local = self.var("m")
            self.emit(f"{local} = {expr}", indent)
            self.fields(ftype[1], local, indent)
        elif kind in (3, 4):
            sub, count = ftype[1]
            local = self.var("v")
            self.emit(f"{local} = {expr}", indent)
            if kind == 3:
                self.emit(f"if len({local}) != {count}:", indent)
                self.emit(f"    raise ValueError('a fixed array of {count} holds ' + str(len({local})))", indent)
            else:
                self.run.append((f"len({local})", "I"))
            if sub[0] == 1 and sub[1][0] in _SCALAR_FMT:
                self.flush(indent)
                dtype = np.dtype(_NP_DTYPES[sub[1][0]])  # native: the generator is only used on little-endian hosts
                size = dtype.itemsize
                dt = self.var("_dt")
                self.env[dt] = dtype
                # the arrays msgs.make builds pass the identity test; anything else is converted
                self.emit(f"if type({local}) is not _ndarray or ({local}.dtype is not {dt} and {local}.dtype != {dt}):",
                          indent)
                self.emit(f"    {local} = _contiguous({local}, {dt})", indent)
                body = indent
                if kind == 4:  # an empty sequence: no alignment of its (absent) elements
                    self.emit(f"if len({local}):", indent)
                    body = indent + 1
                if size > 1:
                    self.emit(f"buf += _PAD[{size}][len(buf) & 7]", body)
                self.emit(f"buf += {local}.tobytes()", body)  # C order whatever the strides
            elif sub[0] == 2 and _flat_record(sub[1]) is not None:
                # items of one scalar type only (Point, ColorRGBA): records without padding between
                # them once the first is aligned, so the whole sequence goes out in one pack
                names, char = _flat_record(sub[1])  # type: ignore[misc]
                self.flush(indent)
                body = indent
                if kind == 4:
                    self.emit(f"if len({local}):", indent)
                    body = indent + 1
                if _FMT_SIZE[char] > 1:
                    self.emit(f"buf += _PAD[{_FMT_SIZE[char]}][len(buf) & 7]", body)
                item = self.var("i")
                values = ", ".join(f"{item}.{n}" for n in names)
                # a RecordArray of this type holds the records' bytes already (C order, native
                # little-endian, the struct char's dtype): one copy, no objects
                self.emit(f"if type({local}) is _RecordArray and {local}.typename == {sub[1]!r}:", body)
                self.emit(f"    buf += {local}.array.tobytes()", body)
                self.emit("else:", body)
                self.emit(f"    buf += _pack_records('{char}', [x for {item} in {local} for x in ({values},)])", body)
            else:
                self.flush(indent)
                item = self.var("i")
                self.emit(f"for {item} in {local}:", indent)
                self.field(item, sub, indent + 1)
                self.flush(indent + 1)
        else:
            raise _Unsupported(str(ftype))


@functools.lru_cache(maxsize=None)
def _flat_record(typename: str) -> tuple[tuple[str, ...], str] | None:
    """(field names, struct char) of a type whose fields are all scalars of one type, else None."""
    fields = TYPESTORE.get_msgdef(typename).fields
    chars = {_SCALAR_FMT.get(ftype[1][0]) if ftype[0] == 1 else None for _, ftype in fields}
    if len(chars) != 1 or None in chars:
        return None
    return tuple(name for name, _ in fields), chars.pop()  # type: ignore[return-value]


def _pack_records(char: str, values: list[Any]) -> bytes:
    return struct.pack(f"<{len(values)}{char}", *values)


_RECORD_DTYPES = {"d": np.float64, "f": np.float32}


class RecordArray(Sequence):  # type: ignore[type-arg]
    """A read-only sequence of messages whose fields are all floats of one type
    (``geometry_msgs/msg/Point``, ``std_msgs/msg/ColorRGBA``), held as one (n, fields) array.

    It stands for the list of messages in a message field (``Marker.points``, ``Marker.colors``):
    iterating or indexing it gives the messages, it equals the list of the same messages, and the
    generated serializer writes its array in one go instead of n objects' fields (the bytes are
    the list's, see test/nodes/test_viz_bytes.py). For the viewer's hundreds of vertices per frame.

    Args:
        typename: the record type. values: anything of n * fields numbers, converted to the
            type's dtype (float64, or float32 rounded to nearest as the CDR packing rounds).
    """

    __slots__ = ("typename", "array", "_cls")

    def __init__(self, typename: str, values: Any) -> None:
        record = _flat_record(typename)
        if record is None or record[1] not in _RECORD_DTYPES:
            raise TypeError(f"{typename} is not a record of floats of one type")
        names, char = record
        arr = np.ascontiguousarray(np.asarray(values, dtype=_RECORD_DTYPES[char]).reshape(-1, len(names))).view()
        arr.flags.writeable = False  # messages are read-only once built (a view: the caller's array is untouched)
        self.typename = typename
        self.array = arr
        self._cls = _cls(typename)

    def __len__(self) -> int:
        return self.array.shape[0]

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            part = RecordArray.__new__(RecordArray)  # a view of checked rows: no checks again
            part.typename, part.array, part._cls = self.typename, self.array[index], self._cls
            return part
        return self._cls(*self.array[index].tolist())

    def __iter__(self) -> Any:
        return itertools.starmap(self._cls, self.array.tolist())

    def __eq__(self, other: object) -> bool:
        if type(other) is RecordArray:
            return self.typename == other.typename and bool(np.array_equal(self.array, other.array))
        if isinstance(other, (list, tuple)):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"RecordArray({self.typename!r}, {len(self)} records)"


@functools.lru_cache(maxsize=None)
def _cdr_serializer(typename: str) -> Callable[[Any], bytes] | None:
    """The generated serializer of ``typename``, or None for a type left to rosbags."""
    if sys.byteorder != "little":
        return None
    gen = _CdrGen()
    try:
        gen.emit("def ser(msg):", 0)
        gen.emit("buf = bytearray(HEADER)", 1)
        gen.fields(typename, "msg", 1)
        gen.flush(1)
        gen.emit("return bytes(buf)", 1)
    except _Unsupported:
        return None
    gen.env["HEADER"] = _CDR_HEADER
    src = "\n".join(gen.lines) + "\n"
    exec(compile(src, f"<flexwing_ros.msgs cdr {typename}>", "exec"), gen.env)  # noqa: S102 - our own source
    return gen.env["ser"]


def prepare(typename: str) -> None:
    """Generate ``typename``'s serializer now (once per type and process, a few ms), not at its
    first message: a publisher calls this when it is made, so a node's first publish in a run
    paced to the wall clock costs what the later ones do."""
    _cdr_serializer(typename)


def serialize(msg: Any, typename: str) -> bytes:
    """CDR (little endian, with encapsulation header) of ``msg``, as rosbag2 and DDS carry it.

    Byte for byte what rosbags' ``serialize_cdr`` gives, generated per type (see above); a type
    the generator cannot handle goes to rosbags. A message built by :meth:`CdrLayout.message`
    carries its bytes already (they are the ones the generated serializer gives).
    """
    held = getattr(msg, PREPARED_ATTR, None)
    if held is not None:
        return held if type(held) is bytes else held.tobytes()
    ser = _cdr_serializer(typename)
    if ser is None:
        return bytes(TYPESTORE.serialize_cdr(msg, typename, little_endian=True))
    return ser(msg)


def serialize_generated(msg: Any, typename: str) -> bytes:
    """:func:`serialize` ignoring any bytes a prepared message carries (what the tests hold them to)."""
    ser = _cdr_serializer(typename)
    if ser is None:
        return bytes(TYPESTORE.serialize_cdr(msg, typename, little_endian=True))
    return ser(msg)


# --- Prepared layouts ----------------------------------------------------------------------
#
# A node publishing the same message type every step with the same strings and array lengths
# (the beam state of N elements, a scan of G gratings) pays for building the message object and
# then for serializing it field by field. A CdrLayout serializes one prototype once and records
# where each field lies in those bytes; a message is then a copy of the template with the
# changing scalars packed in place and its arrays written into the buffer, and the message's
# array fields are views of that buffer, so its bytes are ready when the transport asks for them
# (serialize returns them). The buffer is float64 words with the CDR stream starting at byte 8
# (the 4-byte encapsulation header at bytes 4..7): every float64 array of the stream is then an
# aligned float64 view, which compiled kernels take as they take any array.

#: The attribute of a message holding its prepared CDR bytes (bytes, or a uint8 view of its buffer).
PREPARED_ATTR = "_flexwing_cdr"
#: struct character of each numpy item type of a numeric array (numpy's own characters differ: int64)
_STRUCT_OF_DTYPE = {np.dtype(_NP_DTYPES[name]).char: char for name, char in _SCALAR_FMT.items()}


@dataclass(frozen=True)
class CdrSlot:
    """Where one field lies in a :class:`CdrLayout`'s buffer.

    Attributes:
        offset: byte offset in the buffer (the CDR position + 8).
        fmt: struct character of a scalar, or the numpy dtype character of an array's items.
        count: items of an array (None for a scalar).
    """

    offset: int
    fmt: str
    count: int | None


class CdrLayout:
    """The CDR of ``typename`` with the strings and sequence lengths of ``prototype`` fixed.

    ``slots`` maps each numeric field (dotted path, e.g. ``header.stamp.sec``, ``strains``) to
    its :class:`CdrSlot`; strings and sequences of strings or messages keep the prototype's
    values. :meth:`buffer` gives a fresh buffer holding the prototype's bytes, :meth:`words` and
    :meth:`items` views of its numeric fields to write, :meth:`message` the message of a filled
    buffer. The bytes are the generated serializer's for the same field values (the layout is
    computed by the same rules and checked against it: test/test_msgs_cdr.py).
    """

    def __init__(self, typename: str, prototype: Any) -> None:
        self.typename = typename
        data = serialize_generated(prototype, typename)
        self.size = len(data)
        self.slots: dict[str, CdrSlot] = {}
        self._fixed: dict[str, bool] = {}  # array fields of a fixed size (float64[3]: no count)
        end = self._walk(typename, prototype, "", 4)
        if end != self.size:  # a type the walk does not model (the generator's fallback)
            raise ValueError(f"{typename}: the layout ends at {end}, the CDR at {self.size}")
        words = np.zeros((self.size + 4 + 7) // 8, dtype=np.float64)
        words.view(np.uint8)[4:4 + self.size] = np.frombuffer(data, dtype=np.uint8)
        self._template = words
        self._words = words.size

    def _walk(self, typename: str, obj: Any, prefix: str, pos: int) -> int:
        """Record the slots of ``obj``'s fields from byte ``pos`` of the serialized stream (the
        4-byte header included, as the generator counts); returns the end."""
        for fname, ftype in TYPESTORE.get_msgdef(typename).fields:
            pos = self._field(f"{prefix}{fname}", ftype, getattr(obj, fname), pos)
        return pos

    @staticmethod
    def _align(pos: int, size: int) -> int:
        return pos + (-(pos - 4) % size)

    def _field(self, path: str, ftype: Any, value: Any, pos: int) -> int:
        kind = ftype[0]
        if kind == 1:
            name = ftype[1][0]
            if name == "string":
                pos = self._align(pos, 4)
                return pos + 4 + len(value.encode()) + 1
            char = _SCALAR_FMT[name]
            pos = self._align(pos, _FMT_SIZE[char])
            self.slots[path] = CdrSlot(pos + 4, char, None)
            return pos + _FMT_SIZE[char]
        if kind == 2:
            return self._walk(ftype[1], value, f"{path}.", pos)
        sub, count = ftype[1]
        n = len(value)
        if kind == 4:
            pos = self._align(pos, 4) + 4
        if sub[0] == 1 and sub[1][0] in _SCALAR_FMT:
            dtype = np.dtype(_NP_DTYPES[sub[1][0]])
            if n or kind == 3:
                pos = self._align(pos, dtype.itemsize)
            self.slots[path] = CdrSlot(pos + 4, dtype.char, n)
            self._fixed[path] = kind == 3
            return pos + n * dtype.itemsize
        for i, item in enumerate(value):  # strings, messages: the prototype's, not slots
            pos = self._field(f"{path}[{i}]", sub, item, pos)
        return pos

    def buffer(self) -> np.ndarray:
        """A fresh buffer holding the prototype's bytes."""
        return self._template.copy()

    def words(self, path: str) -> slice:
        """The float64 words of array field ``path`` in a buffer (``buf[slice]`` is its view)."""
        slot = self.slots[path]
        if slot.fmt != "d" or slot.offset % 8:
            raise ValueError(f"{self.typename}.{path} is not an aligned float64 array")
        start = slot.offset // 8
        return slice(start, start + (slot.count or 0))

    def items(self, buf: np.ndarray, path: str) -> np.ndarray:
        """The view of array field ``path`` (any item type) in ``buf``."""
        slot = self.slots[path]
        size = np.dtype(slot.fmt).itemsize
        return buf.view(np.uint8)[slot.offset:slot.offset + size * (slot.count or 0)].view(slot.fmt)

    def scalars(self, *paths: str) -> tuple[int, struct.Struct]:
        """(byte offset, struct) packing the scalar fields ``paths`` in one call: they must follow
        one another in the stream (padding between them is packed as zeros)."""
        slots = [self.slots[p] for p in paths]
        fmt, pos = "<", slots[0].offset
        for path, s in zip(paths, slots):
            # a scalar, or the items of a fixed-size array (no count before them)
            char = _STRUCT_OF_DTYPE.get(s.fmt) if s.count is not None else s.fmt
            if char is None or (s.count is not None and not self._fixed.get(path)):
                raise ValueError(f"{self.typename}.{path} is neither a scalar nor a fixed-size numeric array")
            size = _FMT_SIZE[char]
            if s.offset != pos + (-(pos - 8) % size):  # only alignment padding may lie between them
                raise ValueError(f"{self.typename}: {paths} do not follow one another in the stream")
            fmt += "x" * (s.offset - pos) + (char if s.count is None else char * s.count)
            pos = s.offset + size * (1 if s.count is None else s.count)
        return slots[0].offset, struct.Struct(fmt)

    def splice(self, *runs: tuple[str, ...]) -> tuple[tuple[bytes, ...], tuple[Callable[..., bytes], ...]]:
        """The constant pieces of the stream around the scalar ``runs`` (each as :meth:`scalars`
        takes it, the runs in stream order) and each run's pack: the CDR bytes of a message are
        ``pieces[0] + packs[0](...) + pieces[1] + ... + pieces[-1]`` (one join, no buffer)."""
        data = self.payload(self._template).tobytes()
        pieces, packs, pos = [], [], 0
        for run in runs:
            at, st = self.scalars(*run)
            at -= 4  # buffer offset -> offset in the CDR bytes (which start at byte 4)
            if at < pos:
                raise ValueError(f"{self.typename}: the runs {runs} overlap or are out of order")
            pieces.append(data[pos:at])
            packs.append(st.pack)
            pos = at + st.size
        pieces.append(data[pos:])
        return tuple(pieces), tuple(packs)

    def payload(self, buf: np.ndarray) -> np.ndarray:
        """The CDR bytes of ``buf`` (a uint8 view: the message's serialization)."""
        return buf.view(np.uint8)[4:4 + self.size]

    def message(self, buf: np.ndarray | bytes, msg: Any) -> Any:
        """``msg`` (built by the caller with the views of ``buf`` as its arrays and the values
        packed into it as its scalars) carrying the bytes of ``buf`` (or ``buf`` itself, the
        bytes joined from :meth:`splice`)."""
        msg.__dict__[PREPARED_ATTR] = buf if type(buf) is bytes else buf.view(np.uint8)[4:4 + self.size]
        return msg


def serialize_reference(msg: Any, typename: str) -> bytes:
    """rosbags' CDR of ``msg`` (the reference :func:`serialize` is held equal to)."""
    return bytes(TYPESTORE.serialize_cdr(msg, typename, little_endian=True))


def deserialize(data: bytes | memoryview, typename: str) -> Any:
    """Inverse of :func:`serialize`."""
    return TYPESTORE.deserialize_cdr(data, typename)


def msgdef_text(typename: str) -> str:
    """The full ROS 2 message definition (with dependencies) as embedded in MCAP schemas."""
    text, _ = TYPESTORE.generate_msgdef(typename, ros_version=2)
    return text


def _write_std_types(path: Path) -> None:
    """Regenerate :mod:`flexwing_ros._std_types` from rosbags' Jazzy store (after a rosbags
    upgrade that changes a standard type, which test/test_msgs.py reports)."""
    import pprint

    from flexwing_ros import _std_types

    table = pprint.pformat(std_fielddefs(get_typestore(Stores.ROS2_JAZZY), _std_types.ROOTS), width=110,
                           sort_dicts=False)
    head = (_std_types.__doc__ or "").strip()
    path.write_text(f'"""{head}\n"""\n\n#: The types the graph publishes (all else here is what they contain).\n'
                    f"ROOTS: tuple[str, ...] = {_std_types.ROOTS!r}\n\n"
                    f"#: ``{{typename: (constants, fields)}}``, as rosbags' ``FIELDDEFS``.\n"
                    f"FIELDDEFS = {table}\n")


if __name__ == "__main__":  # python -m flexwing_ros.msgs --write-std-types
    if sys.argv[1:] != ["--write-std-types"]:
        sys.exit("usage: python -m flexwing_ros.msgs --write-std-types")
    _write_std_types(Path(__file__).with_name("_std_types.py"))


__all__ = [
    "T_ADXL",
    "T_CLOCK",
    "T_CONDITION",
    "T_FBG",
    "T_FIELD",
    "T_IMU",
    "T_LATTICE",
    "T_LOADS",
    "T_MARKERS",
    "T_POINT",
    "T_SERVO",
    "T_SHAPE",
    "T_STATE",
    "T_TF",
    "CUSTOM_TYPES",
    "CdrLayout",
    "CdrSlot",
    "PREPARED_ATTR",
    "MSG_DIR",
    "PACKAGE",
    "RecordArray",
    "TYPESTORE",
    "builder",
    "deserialize",
    "header",
    "make",
    "msg_class",
    "msgdef_text",
    "prepare",
    "serialize",
    "serialize_generated",
    "serialize_reference",
    "stamp_seconds",
    "time_msg",
    "time_to_ns",
]
