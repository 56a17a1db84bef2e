"""Decoding a taken sample: the generated CDR deserializer of each message type.

rosbags' ``deserialize_cdr`` walks the message field by field (about 110 us for a BeamState, 50 us
for AeroLoads or GustField on the shared 2-core machine), and a dds node process decodes every
sample it takes, the lock step's two (/wing/state at the aero node, /aero/loads at the structure)
on the critical path. The decoder below is generated once per type from the same msgdefs, as
:func:`flexwing_ros.msgs.serialize`'s serializer is: runs of scalar fields (nested messages
flattened, string lengths and sequence counts included) come out of one ``struct.unpack_from``
whose padding is precomputed for each of the 8 phases the run can start at, and numeric arrays are
read-only ``numpy.frombuffer`` views of the sample, as rosbags gives them. It reads the padded DDS
payload in place (the XTypes padding is past the end of the message), so the unpadding copy goes
too.

The result equals rosbags' (types, values, dtypes, read-only arrays):
``test/transport/test_dds_decode.py`` holds the two equal over random payloads of every typestore
type. Big-endian samples (a foreign peer's), a type the generator cannot handle and a sample it
cannot read (truncated, a size mismatch, bad UTF-8) go to rosbags, which decodes or raises as before.
"""

from __future__ import annotations

import functools
import struct
import sys
from typing import Any, Callable

import numpy as np

from flexwing_ros import msgs
from flexwing_ros.transport.dds.settings import unpad_payload

_SCALAR_FMT = msgs.CdrCodeWriter.SCALAR_FMT
#: the dtypes of the arrays rosbags gives (byte arrays are int8 there)
_NP_DTYPES = {
    "bool": np.bool_, "byte": np.int8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


class _Unsupported(Exception):
    """A type the generator does not handle: rosbags decodes it."""


class _Gen(msgs.CdrCodeWriter):
    """Generates the source of one type's decoder (nested types inlined).

    The generated function reads ``data`` (bytes, the 4-byte encapsulation header first) from
    ``off``; the CDR position is ``off - 4``, so alignment to ``a`` adds ``-(off - 4) % a``.
    """

    def __init__(self) -> None:
        super().__init__({"_frombuffer": np.frombuffer})

    def flush(self, indent: int) -> None:
        """Read the pending scalar run with one unpack, its padding chosen by the phase of off."""
        if not self.run:
            return
        names = [v for v, _ in self.run]
        structs = self.phase_structs()
        name = self.var("_U")
        self.env[name] = tuple(st.unpack_from for st in structs)
        self.env[name + "n"] = tuple(st.size for st in structs)
        self.emit("ph = off & 7", indent)
        target = ", ".join(names) + ("," if len(names) == 1 else "")
        self.emit(f"{target} = {name}[ph](data, off)", indent)
        self.emit(f"off += {name}n[ph]", indent)
        self.run = []

    def message(self, typename: str, indent: int) -> str:
        """Emit the reads of ``typename``'s fields; the expression that builds it."""
        cls = self.var("_C")
        self.env[cls] = msgs.msg_class(typename)
        args = [self.field(ftype, indent) for _, ftype in msgs.TYPESTORE.get_msgdef(typename).fields]
        return f"{cls}({', '.join(args)})"

    def field(self, ftype: Any, indent: int) -> str:
        kind = ftype[0]
        if kind == 1:
            name = ftype[1][0]
            if name == "string":
                length = self.var("n")
                self.run.append((length, "I"))
                self.flush(indent)
                text = self.var("s")
                self.emit(f"if not {length}:", indent)
                self.emit("    raise ValueError('a string without its NUL')", indent)
                self.emit(f"{text} = data[off:off + {length} - 1].decode()", indent)
                self.emit(f"off += {length}", indent)
                return text
            if name in _SCALAR_FMT:
                local = self.var("x")
                self.run.append((local, _SCALAR_FMT[name]))
                return local
            raise _Unsupported(name)
        if kind == 2:
            return self.message(ftype[1], indent)
        if kind in (3, 4):
            sub, count = ftype[1]
            if kind == 4:
                count_var = self.var("c")
                self.run.append((count_var, "I"))
                count_expr = count_var
            else:
                count_expr = str(count)
            self.flush(indent)
            local = self.var("v")
            if sub[0] == 1 and sub[1][0] in _SCALAR_FMT:
                dtype = np.dtype(_NP_DTYPES[sub[1][0]])
                dt = self.var("_dt")
                self.env[dt] = dtype
                size = dtype.itemsize
                if size > 1:
                    # a sequence's elements are aligned only when there are some
                    guard = f"if {count_expr}: " if kind == 4 else ""
                    self.emit(f"{guard}off += -(off - 4) % {size}", indent)
                self.emit(f"{local} = _frombuffer(data, {dt}, {count_expr}, off)", indent)
                self.emit(f"off += {count_expr} * {size}" if size > 1 else f"off += {count_expr}", indent)
                return local
            self.emit(f"{local} = []", indent)
            self.emit(f"for _ in range({count_expr}):", indent)
            item = self.field(sub, indent + 1)
            self.flush(indent + 1)
            self.emit(f"    {local}.append({item})", indent)
            return local
        raise _Unsupported(str(ftype))


@functools.lru_cache(maxsize=None)
def _decoder(typename: str) -> Callable[[bytes], tuple[Any, int]] | None:
    """The generated decoder of ``typename`` (message, end offset), or None for rosbags."""
    if sys.byteorder != "little":
        return None
    gen = _Gen()
    try:
        gen.emit("def dec(data):", 0)
        gen.emit("off = 4", 1)
        expr = gen.message(typename, 1)
        gen.flush(1)
        gen.emit(f"return {expr}, off", 1)
    except _Unsupported:
        return None
    src = "\n".join(gen.lines) + "\n"
    exec(compile(src, f"<flexwing_ros.transport.dds.decode {typename}>", "exec"), gen.env)  # noqa: S102 - our own source
    return gen.env["dec"]


def decoder(typename: str) -> Callable[[bytes], Any]:
    """``decode(payload)``: the message of a taken DDS payload (padded, as :func:`pad_payload`
    left it), equal to ``msgs.deserialize(unpad_payload(payload), typename)``."""
    dec = _decoder(typename)

    def rosbags(data: bytes) -> Any:
        return msgs.deserialize(unpad_payload(data), typename)

    if dec is None:
        return rosbags

    def decode(data: bytes) -> Any:
        if data[1] != 1 or data[0] != 0:  # not CDR_LE: a big-endian peer's sample
            return rosbags(data)
        try:
            msg, end = dec(data)
        except (struct.error, UnicodeDecodeError, ValueError, IndexError):
            return rosbags(data)  # cannot be read: rosbags says why
        # rosbags' size check on the unpadded message: at most 3 bytes past the end
        if len(data) - (data[3] & 3) - end > 3 or end > len(data):
            return rosbags(data)
        return msg

    return decode


__all__ = ["decoder"]
