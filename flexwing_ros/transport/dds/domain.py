"""What the launcher hears on its domain: another graph's claim (refused before this graph
publishes), and samples from writers outside the graph (dropped, logged once per writer)."""

from __future__ import annotations

import logging
import os
import time
from typing import Any

from flexwing_ros.transport.dds.settings import CLAIM_PREFIX, DOMAIN_ENV, DdsSettings, Participant

# The transport's one logger name (the package's), whichever of its modules logs.
_log = logging.getLogger("flexwing_ros.transport.dds")

#: s the launcher listens on the domain (from its participant's creation, while the nodes
#: build) before it lets any node publish: discovery on loopback takes well under 0.1 s.
DISCOVERY_WINDOW = 1.0


class _WriterFilter:
    """Tells this graph's samples from those of writers outside it, by the writer's GUID (one C
    call per writer, then a dict look-up per sample). Only topics the graph publishes are
    checked: a topic only read by the graph is an input from outside (a ROS 2 node's)."""

    def __init__(self, ours: set[str], topics: set[str], log_foreign: bool) -> None:
        self.ours, self.topics, self.log_foreign = ours, topics, log_foreign
        self.known: dict[int, str | None] = {}  # publication handle -> GUID if foreign

    def foreign(self, topic: str, reader: Any, handle: int) -> bool:
        try:
            return self.known[handle] is not None
        except KeyError:
            pass
        key: str | None = None
        if topic in self.topics:
            try:
                guid = str(reader.get_matched_publication_data(handle).key)
            except Exception as exc:  # noqa: BLE001 - e.g. the writer is already gone
                # cannot tell: take it as ours, once (no C call per sample), and say so
                if self.log_foreign:
                    _log.warning("cannot identify the writer of a %s sample (%s); not checked", topic, exc)
            else:
                key = None if guid in self.ours else guid
        self.known[handle] = key
        if key is not None and self.log_foreign:
            _log.warning("another process publishes %s on this graph's DDS domain (writer %s): its samples "
                         "are ignored; give it a domain of its own", topic, key)
        return key is not None


class _DomainWatch:
    """What the launcher hears on its domain: other participants (with their USER_DATA claims)
    and their writers, from the moment its participant exists."""

    def __init__(self, part: Participant) -> None:
        from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsParticipant, BuiltinTopicDcpsPublication

        self.since = time.monotonic()
        self.participants = BuiltinDataReader(part.dp, BuiltinTopicDcpsParticipant)
        self.publications = BuiltinDataReader(part.dp, BuiltinTopicDcpsPublication)

    def _alive(self, reader: Any) -> list:
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState

        cond = ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Alive)
        return list(reader.read(N=100_000, condition=cond))

    def check(self, settings: DdsSettings, token: str, topics: set[str]) -> None:
        """Refuse the run (DomainInUseError) when an older flexwing graph is on the domain, or
        another process publishes a topic of ``topics`` there; a newer graph refuses itself."""
        from cyclonedds.qos import Policy

        from flexwing_ros.errors import DomainInUseError
        from flexwing_ros.transport.dds_types import dds_topic_name

        wait = DISCOVERY_WINDOW - (time.monotonic() - self.since)
        if wait > 0:
            time.sleep(wait)
        mine = _claim_order(token)
        graph_of: dict[str, str] = {}  # participant key -> its graph's token (flexwing ones)
        for sample in self._alive(self.participants):
            data = sample.qos[Policy.Userdata].data if Policy.Userdata in sample.qos else b""
            text = bytes(data).decode("utf-8", "replace")
            if text.startswith(CLAIM_PREFIX) and " " in text:
                graph_of[str(sample.key)] = text.split(" ", 1)[1]
        domain = settings.domain_id
        choose = (f"so this run stops before publishing anything; give it a domain of its own "
                  f"(run.dds.domain_id in the config, or ${DOMAIN_ENV}), e.g. {_another_domain(domain)}")
        older = sorted({t for t in graph_of.values() if t != token and _claim_order(t) < mine}, key=_claim_order)
        if older:
            pid = older[0].split(":")[1] if older[0].count(":") >= 2 else "?"
            raise DomainInUseError(f"DDS domain {domain} is in use by another flexwing graph (launcher pid {pid}), "
                                   f"{choose}")
        names = {dds_topic_name(t): t for t in topics}
        for pub in self._alive(self.publications):
            topic = names.get(pub.topic_name)
            if topic is None:
                continue
            owner = graph_of.get(str(pub.participant_key))
            if owner is not None and (owner == token or _claim_order(owner) > mine):
                continue  # ours, or a newer graph's (which refuses itself)
            raise DomainInUseError(f"another process publishes {topic} on DDS domain {domain} (writer {pub.key}): "
                                   f"two graphs on one domain take each other's messages, {choose}")


def _claim_order(token: str) -> tuple[int, str]:
    """Older claims first: by the launcher's start time, then the token."""
    head = token.split(":", 1)[0]
    return (int(head) if head.isdigit() else 0, token)


def _another_domain(domain: int | None) -> int:
    """A domain to suggest instead of ``domain`` (the pid-derived default's rule, 1..200)."""
    other = 1 + os.getpid() % 200
    return other if other != domain else 1 + (other % 200)


def run_domain(transport: str, settings: DdsSettings | None) -> int | None:
    """The DDS domain a run of ``transport`` uses, so a user can find its topics
    (``ROS_DOMAIN_ID=<id> ros2 topic list``): dds resolves ``settings`` (given, or derived from this
    process's pid: resolve once, in the launcher's process); ros is rclpy's $ROS_DOMAIN_ID (0 when
    unset); inproc has none."""
    if transport == "dds":
        return (settings or DdsSettings()).resolved_domain()
    if transport == "ros":
        value = os.environ.get("ROS_DOMAIN_ID", "").strip()
        return int(value) if value.isdigit() else 0
    return None
