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
import keyword
import struct
import sys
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
        return list, list
    raise TypeError(f"unsupported field type {ftype}")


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
                          "_pack_records": _pack_records})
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
                self.emit(f"buf += _pack_records('{char}', [x for {item} in {local} for x in ({values},)])", body)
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


def serialize(msg: Any, typename: str) -> bytes:
    """CDR (little endian, with encapsulation header) of ``msg``, as rosbag2 and DDS carry it.

    Byte for byte what rosbags' ``serialize_cdr`` gives, generated per type (see above); a type
    the generator cannot handle goes to rosbags.
    """
    ser = _cdr_serializer(typename)
    if ser is None:
        return bytes(TYPESTORE.serialize_cdr(msg, typename, little_endian=True))
    return ser(msg)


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
    "MSG_DIR",
    "PACKAGE",
    "TYPESTORE",
    "builder",
    "deserialize",
    "header",
    "make",
    "msg_class",
    "msgdef_text",
    "serialize",
    "serialize_reference",
    "stamp_seconds",
    "time_msg",
    "time_to_ns",
]
