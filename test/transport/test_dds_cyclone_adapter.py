"""The cyclonedds internals behind transport/dds/cyclone_adapter.py: there, and doing what the
transport needs of them. A cyclonedds upgrade that removes or changes one fails here, naming it."""

from __future__ import annotations

import os
import sys
import time
import types

import pytest

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP
from flexwing_ros.transport.dds import DdsSettings, Participant, pad_payload, unpad_payload
from flexwing_ros.transport.dds import cyclone_adapter as cyclone


def test_the_internals_the_transport_uses_are_there() -> None:
    try:
        cyclone.check()
    except cyclone.CycloneInternalsError as exc:
        pytest.fail(str(exc))
    assert cyclone.installed_version() in cyclone.CHECKED_VERSIONS, (
        f"cyclonedds {cyclone.installed_version()} is installed, but the dds transport's use of its "
        f"internals was checked against {', '.join(cyclone.CHECKED_VERSIONS)} only: read "
        "transport/dds/cyclone_adapter.py against the new clayer/pysertype.c, then add the version "
        "there and widen the pin in setup.py")


def test_a_raw_write_is_taken_back_byte_for_byte_with_its_stamp() -> None:
    """write_ts(ref, bytes, stamp) and take(ref, mask, n) -> [(bytes, SampleInfo)]: the exact
    signatures and results the node loop and the recorder rely on."""
    part = Participant(DdsSettings(domain_id=int(os.environ["FLEXWING_DDS_DOMAIN"])))
    writer = part.writer("/clock", "rosgraph_msgs/msg/Clock", LOCKSTEP)
    reader = part.reader("/clock", "rosgraph_msgs/msg/Clock", LOCKSTEP)
    write, take = cyclone.raw_write(writer), cyclone.raw_take(reader)
    data = msgs.serialize(msgs.make("rosgraph_msgs/msg/Clock", clock=msgs.time_msg(1.25)), "rosgraph_msgs/msg/Clock")
    deadline = time.monotonic() + 10.0  # s for the writer to match its own participant's reader
    while writer.get_publication_matched_status().current_count < 1:
        assert time.monotonic() < deadline, "the writer never matched the reader"
        time.sleep(0.01)
    try:
        ret = write(pad_payload(data), 1_250_000_000)
    except TypeError as exc:
        pytest.fail(f"cyclonedds._clayer.ddspy_write_ts(ref, bytes, stamp_ns) changed signature: {exc}")
    assert ret >= 0, f"ddspy_write_ts returned {ret}"
    got: list = []
    while not got:
        assert time.monotonic() < deadline, "the sample never reached the reader"
        try:
            got = take(cyclone.any_sample_mask(), 64)
        except TypeError as exc:
            pytest.fail(f"cyclonedds._clayer.ddspy_take(ref, mask, n) changed signature: {exc}")
        assert not isinstance(got, int), f"ddspy_take returned the error code {got}"
        time.sleep(0.01)
    assert len(got) == 1
    raw, info = got[0]
    assert isinstance(raw, bytes) and unpad_payload(raw) == data
    assert info.valid_data and info.source_timestamp == 1_250_000_000
    assert isinstance(info.publication_handle, int)


def test_a_missing_internal_fails_loudly_naming_it_and_the_checked_versions(monkeypatch) -> None:
    """The can-fail twin: a cyclonedds without ddspy_take is refused in one line, not an
    AttributeError deep in a node process."""
    import cyclonedds._clayer as real

    fake = types.ModuleType("cyclonedds._clayer")
    fake.ddspy_write_ts = real.ddspy_write_ts  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "cyclonedds._clayer", fake)
    try:
        with pytest.raises(cyclone.CycloneInternalsError) as caught:
            cyclone.check()
    finally:
        monkeypatch.undo()
        cyclone.check()  # the real module again, for the rest of this process
    text = str(caught.value)
    assert "has no cyclonedds._clayer.ddspy_take" in text
    assert f"checked against cyclonedds {', '.join(cyclone.CHECKED_VERSIONS)}" in text
    assert f"cyclonedds {cyclone.installed_version()} " in text and "\n" not in text

    class Entity:  # an entity whose C handle is no longer `_ref`
        handle = 7

    with pytest.raises(cyclone.CycloneInternalsError, match=r"has no .*Entity\._ref \(an int handle\)"):
        cyclone.raw_write(Entity())



#: A reading participant in a process of its own (one domain per process): it reads /clock,
#: says READY, closes its participant when told, says CLOSED and ends as a node process does.
_READER = r"""
import os, sys
from flexwing_ros.transport.api import LOCKSTEP
from flexwing_ros.transport.dds import DdsSettings, Participant
part = Participant(DdsSettings(domain_id=int(os.environ["FLEXWING_DDS_DOMAIN"])))
reader = part.reader("/clock", "rosgraph_msgs/msg/Clock", LOCKSTEP)  # kept: collected, it is deleted
print("READY", flush=True)
sys.stdin.readline()
part.close()
part.close()  # idempotent
print("CLOSED", flush=True)
sys.stdin.readline()
os._exit(0)
"""


def test_a_closed_participant_leaves_the_domain_at_once() -> None:
    """Participant.close deletes the participant (Entity.__del__, cyclonedds' only way to dds_delete
    it): another participant's writer drops the closed one's reader at once, not after the 10 s
    lease (a node process ends with os._exit, which deletes nothing, and a reliable writer matched
    to a reader that never acknowledges blocks once its history is full)."""
    import subprocess

    part = Participant(DdsSettings(domain_id=int(os.environ["FLEXWING_DDS_DOMAIN"])))
    writer = part.writer("/clock", "rosgraph_msgs/msg/Clock", LOCKSTEP)
    child = subprocess.Popen([sys.executable, "-c", _READER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True)
    try:
        assert child.stdout.readline().strip() == "READY"
        deadline = time.monotonic() + 10.0  # s for discovery on loopback (well under 0.1 s when idle)
        while writer.get_publication_matched_status().current_count < 1:
            assert time.monotonic() < deadline, "the writer never matched the reader"
            time.sleep(0.01)
        child.stdin.write("close\n")
        child.stdin.flush()
        assert child.stdout.readline().strip() == "CLOSED"
        gone = time.monotonic() + 5.0  # half the lease: only the participant's own goodbye is that fast
        while writer.get_publication_matched_status().current_count > 0:
            assert time.monotonic() < gone, "the closed participant's reader is still matched"
            time.sleep(0.01)
    finally:
        child.kill()
        child.wait()
        part.close()
