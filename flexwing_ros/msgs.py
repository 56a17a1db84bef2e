"""Message types of flexwing_ros, read from ``msg_defs/flexwing_msgs/msg/*.msg``.

:data:`TYPESTORE` is a rosbags typestore holding the ROS 2 Jazzy standard types plus every
``flexwing_msgs`` type, registered at import from the ``.msg`` files (the one definition of each
message; there are no hand-written Python copies). Messages are the typestore's dataclasses, so
the same objects serialize to CDR for bags and DDS.

Helpers here build standard headers and times and convert between numpy arrays and the flat
message arrays.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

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


def _build_typestore() -> Any:
    store = get_typestore(Stores.ROS2_JAZZY)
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


def time_msg(t: float) -> Any:
    """``builtin_interfaces/msg/Time`` for simulated time ``t`` seconds (t >= 0)."""
    ns = round(t * 1e9)
    return _cls("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_to_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/msg/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_seconds(stamp: Any) -> float:
    """Seconds of a ``builtin_interfaces/msg/Time`` (the double nearest to its nanoseconds / 1e9,
    so ``stamp_seconds(time_msg(t)) == t`` for any t on the nanosecond grid)."""
    return time_to_ns(stamp) / 1e9


def header(t: float, frame_id: str = "wing") -> Any:
    """``std_msgs/msg/Header`` stamped at simulated time ``t``."""
    return _cls("std_msgs/msg/Header")(stamp=time_msg(t), frame_id=frame_id)


def make(typename: str, **fields: Any) -> Any:
    """Build a message, converting numpy arrays to the dtypes the type expects.

    Fields not given take zero/empty defaults, so callers only name what they fill.
    """
    cls = _cls(typename)
    msgdef = TYPESTORE.get_msgdef(typename)
    values: dict[str, Any] = {}
    for fname, ftype in msgdef.fields:
        if fname in fields:
            values[fname] = _coerce(fields.pop(fname), ftype)
        else:
            values[fname] = _default(ftype)
    if fields:
        raise TypeError(f"{typename} has no field(s) {sorted(fields)}")
    return cls(**values)


_NP_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


def _default(ftype: Any) -> Any:
    kind = ftype[0]
    if kind == 1:  # base type
        name = ftype[1][0]
        return "" if name == "string" else (False if name == "bool" else 0)
    if kind == 2:  # name of a message type
        return make(ftype[1])
    if kind in (3, 4):  # array / sequence
        sub, count = ftype[1]
        if sub[0] == 1 and sub[1][0] in _NP_DTYPES:
            return np.zeros(count if kind == 3 else 0, dtype=_NP_DTYPES[sub[1][0]])
        return [_default(sub) for _ in range(count)] if kind == 3 else []
    raise TypeError(f"unsupported field type {ftype}")


def _coerce(value: Any, ftype: Any) -> Any:
    kind = ftype[0]
    if kind in (3, 4):
        sub = ftype[1][0]
        if sub[0] == 1 and sub[1][0] in _NP_DTYPES:
            arr = np.ascontiguousarray(np.asarray(value, dtype=_NP_DTYPES[sub[1][0]]).ravel())
            if kind == 3 and arr.size != ftype[1][1]:
                raise ValueError(f"fixed array needs {ftype[1][1]} values, got {arr.size}")
            return arr
        return list(value)
    if kind == 1:
        name = ftype[1][0]
        if name == "string":
            return str(value)
        if name == "bool":
            return bool(value)
        if name in ("float32", "float64"):
            return float(value)
        return int(value)
    return value


def serialize(msg: Any, typename: str) -> bytes:
    """CDR (little endian, with encapsulation header) of ``msg``, as rosbag2 and DDS carry it."""
    return bytes(TYPESTORE.serialize_cdr(msg, typename))


def deserialize(data: bytes | memoryview, typename: str) -> Any:
    """Inverse of :func:`serialize`."""
    return TYPESTORE.deserialize_cdr(data, typename)


def msgdef_text(typename: str) -> str:
    """The full ROS 2 message definition (with dependencies) as embedded in MCAP schemas."""
    text, _ = TYPESTORE.generate_msgdef(typename, ros_version=2)
    return text


__all__ = [
    "T_ADXL",
    "T_CLOCK",
    "T_CONDITION",
    "T_FBG",
    "T_FIELD",
    "T_IMU",
    "T_LOADS",
    "T_MARKERS",
    "T_POINT",
    "T_SERVO",
    "T_SHAPE",
    "T_STATE",
    "CUSTOM_TYPES",
    "MSG_DIR",
    "PACKAGE",
    "TYPESTORE",
    "deserialize",
    "header",
    "make",
    "msg_class",
    "msgdef_text",
    "serialize",
    "stamp_seconds",
    "time_msg",
    "time_to_ns",
]
