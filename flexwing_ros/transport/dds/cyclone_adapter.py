"""The only place the dds transport touches cyclonedds internals.

cyclonedds' public ``DataWriter.write`` and ``DataReader.take`` serialize and deserialize
IdlStruct samples in Python. The transport already holds the CDR bytes (rosbags makes them, and
``test/transport/test_dds_types.py`` proves them byte-identical to cyclonedds' own XCDR1), so it
writes and takes raw bytes through three private names of cyclonedds:

- ``cyclonedds._clayer.ddspy_write_ts(writer_ref, data, source_timestamp_ns) -> int``
  (a negative DDS return code on failure);
- ``cyclonedds._clayer.ddspy_take(reader_ref, mask, n) -> list[(bytes, SampleInfo)] | int``
  (the mask argument exists since cyclonedds 11.0; 0.10.x took ``(reader_ref, n)``);
- ``Entity._ref``, the C handle of a writer or reader.

They were checked against :data:`CHECKED_VERSIONS` (setup.py pins that range).
``test/transport/test_dds_cyclone_adapter.py`` fails, naming the missing name, when an upgrade
removes or changes one of them; so does the transport itself, with
:class:`CycloneInternalsError`, on first use.
"""

from __future__ import annotations

import functools
import importlib
from typing import Any, Callable

from flexwing_ros.errors import TransportError

#: cyclonedds releases whose internals above were read and tested (clayer/pysertype.c).
CHECKED_VERSIONS = ("11.0.0", "11.0.1")
#: (module, attribute) pairs the transport calls.
REQUIRED = (("cyclonedds._clayer", "ddspy_take"), ("cyclonedds._clayer", "ddspy_write_ts"))

#: A raw take on one reader: ``take(mask, n)`` -> list of (bytes, SampleInfo), or an error code.
RawTake = Callable[[int, int], Any]
#: A raw write on one writer: ``write(data, source_timestamp_ns)`` -> DDS return code.
RawWrite = Callable[[bytes, int], int]


class CycloneInternalsError(TransportError):
    """The installed cyclonedds lacks an internal name the dds transport relies on."""


def installed_version() -> str:
    try:
        from importlib.metadata import version

        return version("cyclonedds")
    except Exception:  # noqa: BLE001 - not installed as a distribution (a source tree)
        return "unknown"


def _missing(name: str) -> CycloneInternalsError:
    return CycloneInternalsError(
        f"cyclonedds {installed_version()} has no {name}, which the dds transport uses "
        f"(checked against cyclonedds {', '.join(CHECKED_VERSIONS)}); install one of those "
        f"versions (pip install 'cyclonedds>=11.0,<11.1')")


@functools.lru_cache(maxsize=None)
def _functions() -> dict[str, Any]:
    found: dict[str, Any] = {}
    for module_name, attr in REQUIRED:
        try:
            module = importlib.import_module(module_name)
        except ImportError:
            raise _missing(module_name) from None
        function = getattr(module, attr, None)
        if not callable(function):
            raise _missing(f"{module_name}.{attr}")
        found[attr] = function
    return found


def check() -> None:
    """Raise :class:`CycloneInternalsError` unless every internal function is there."""
    _functions.cache_clear()
    _functions()


def entity_ref(entity: Any) -> int:
    """The C handle of a cyclonedds entity (``Entity._ref``)."""
    ref = getattr(entity, "_ref", None)
    if not isinstance(ref, int):
        raise _missing(f"{type(entity).__module__}.{type(entity).__name__}._ref (an int handle)")
    return ref


def raw_take(reader: Any) -> RawTake:
    """``take(mask, n)`` on ``reader``: the raw CDR bytes and SampleInfo of up to n samples."""
    return functools.partial(_functions()["ddspy_take"], entity_ref(reader))


def raw_write(writer: Any) -> RawWrite:
    """``write(data, stamp_ns)`` on ``writer``: raw CDR bytes, with that DDS source timestamp."""
    return functools.partial(_functions()["ddspy_write_ts"], entity_ref(writer))


def any_sample_mask() -> int:
    """The take mask for every sample: any sample, view and instance state (public cyclonedds)."""
    from cyclonedds.core import InstanceState, SampleState, ViewState

    return SampleState.Any | ViewState.Any | InstanceState.Any


__all__ = ["CHECKED_VERSIONS", "any_sample_mask", "CycloneInternalsError", "check", "entity_ref", "installed_version",
           "raw_take", "raw_write"]
