"""The dds transport's settings and what they make: the Cyclone XML, the QoS, the payload
padding, and the participant every process of the graph opens (see :mod:`flexwing_ros.transport.dds`)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from flexwing_ros.transport.api import Durability, History, QoSProfile, Reliability

#: USER_DATA of a flexwing participant: ``flexwing-graph <token>`` (the launcher) or
#: ``flexwing-node <token>``; the token is ``<start ns>:<pid>:<random>`` and orders claims.
CLAIM_PREFIX = "flexwing-"

#: Environment variable that overrides the derived domain id.
DOMAIN_ENV = "FLEXWING_DDS_DOMAIN"


@dataclass(frozen=True)
class DdsSettings:
    """How the dds transport connects.

    Attributes:
        domain_id: DDS domain (= ROS_DOMAIN_ID); None derives one from $FLEXWING_DDS_DOMAIN or
            the launcher's pid, so parallel runs rarely share one (if they do, the one started
            later is refused before it publishes, see the module docstring).
        peers: addresses of other hosts to discover; empty keeps everything on loopback.
        interface: network interface (name or address) to use when ``peers`` are given.
        start_timeout: s, for every child to build its node and match its readers.
        stop_timeout: s, for a child to exit after being told to stop before it is killed.
        poll: s, the launcher's watch period (bounds how late a dead node is noticed).
        stall_timeout: s that every node may sit idle with the message counts disagreeing
            before the run fails with a report of what disagrees (instead of waiting for ever).
        node_timeout: s of wall time a node may work without a word to the launcher (one
            callback that long, or a process stopped by SIGSTOP or a debugger) before the run
            fails naming it (``run.dds.node_timeout``). A node at work between callbacks says
            so at least every ``min(1, node_timeout / 4)`` s, so only a single callback counts.
        external_readers: ``(topic, count)`` pairs: readers outside the graph (a ROS 2 tool,
            a probe) that every writer of ``topic`` must match before the graph starts.
        trace_file: write Cyclone's config and discovery trace here (debugging, and the test
            that proves discovery stays on loopback); "{pid}" in it is replaced per process.
        blas_threads: BLAS/OpenMP threads of each node process (``run.blas_threads``).
        observer_nice: how much lower the CPU priority of the node processes off the lock-step
            loop is (the rig's: they only observe it). On a busy host the loop's next hop then
            gets a core before them; they catch up in the loop's waits, and the transport loses
            nothing (their topics are keep-all). Off (0) by default: on a host loaded far beyond
            its cores they fall behind the loop without bound (a node that joins an
            observer's topic with a loop topic in an ExactTimeSynchronizer still loses nothing:
            on keep-all topics it keeps every pending stamp).
        containers: groups of node names, each group composed in one process (a ROS 2
            component container): its nodes keep their names and endpoints and talk over the
            same DDS topics (every sample is still written to DDS, so the recorder and a ROS 2
            tool see them all), and a sample one of them publishes reaches the others of the
            process as the message itself, in inproc's order, without a DDS round trip.
            A node is found by its factory's ``node_name`` (an attribute of the factory, or of
            the class a ``functools.partial`` wraps); names no factory declares are ignored,
            and every node in no group runs in a process of its own (the default: all).
    """

    domain_id: int | None = None
    peers: tuple[str, ...] = ()
    interface: str | None = None
    start_timeout: float = 60.0
    stop_timeout: float = 5.0
    poll: float = 0.05
    stall_timeout: float = 30.0
    node_timeout: float = 30.0
    #: set by the launcher: its graph's claim, carried in every participant's USER_DATA
    graph_token: str | None = None
    external_readers: tuple[tuple[str, int], ...] = ()
    trace_file: str | None = None
    blas_threads: int = 1
    observer_nice: int = 0
    containers: tuple[tuple[str, ...], ...] = ()

    def resolved_domain(self) -> int:
        if self.domain_id is not None:
            domain = self.domain_id
        elif os.environ.get(DOMAIN_ENV):
            domain = int(os.environ[DOMAIN_ENV])
        else:
            # 1..200: avoids ROS's default domain 0 and stays below 232 (the RTPS port limit).
            domain = 1 + os.getpid() % 200
        if not 0 <= domain <= 232:
            raise ValueError(f"`domain_id` must be in 0..232, got {domain}")
        return domain


def cyclonedds_xml(settings: DdsSettings) -> str:
    """Cyclone DDS configuration: loopback only, no multicast, unless peers are configured."""
    if settings.peers:
        iface = settings.interface
        if not iface:
            raise ValueError("`interface` is required when `peers` are configured")
        attr = "address" if iface[0].isdigit() else "name"
        iface_xml = f'<NetworkInterface {attr}="{iface}"/>'
        peers = "".join(f'<Peer address="{p}"/>' for p in settings.peers)
    else:
        iface_xml = '<NetworkInterface address="127.0.0.1"/>'
        peers = '<Peer address="127.0.0.1"/>'
    tracing = ""
    if settings.trace_file:
        path = settings.trace_file.replace("{pid}", str(os.getpid()))
        tracing = (f"<Tracing><Category>config,discovery</Category>"
                   f"<OutputFile>{path}</OutputFile></Tracing>")
    return (
        '<CycloneDDS><Domain Id="any">'
        f"<General><Interfaces>{iface_xml}</Interfaces><AllowMulticast>false</AllowMulticast></General>"
        # A participant that says nothing for its lease is forgotten, and the samples its readers
        # had not acknowledged are dropped for them: a node stopped (SIGSTOP, a debugger) longer
        # than Cyclone's 10 s default would resume to a graph that never settles. The lease
        # outlasts node_timeout, after which the launcher fails the run anyway; a dead node
        # process is noticed through its process, not its lease.
        f"<Discovery><LeaseDuration>{max(10.0, 2 * settings.node_timeout):g} s</LeaseDuration>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
        f"<Peers>{peers}</Peers></Discovery>"
        # Fast DDS (vendor 1.15, rclpy's default RMW) sends XTypes type objects Cyclone rejects
        # as invalid, which leaves its endpoints unmatched; match those on the type name alone.
        "<Compatibility><IgnoreTypeInformation>1.15</IgnoreTypeInformation></Compatibility>"
        f"{tracing}</Domain></CycloneDDS>"
    )


def dds_qos(qos: QoSProfile, ignore_local: bool = False) -> Any:
    from cyclonedds.qos import Policy, Qos
    from cyclonedds.util import duration

    policies = [
        Policy.Reliability.Reliable(duration(seconds=10))
        if qos.reliability is Reliability.RELIABLE else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal
        if qos.durability is Durability.TRANSIENT_LOCAL else Policy.Durability.Volatile,
        Policy.History.KeepAll if qos.history is History.KEEP_ALL else Policy.History.KeepLast(qos.depth),
        # As rmw_cyclonedds: XCDR1 only, so ROS 2 peers on any DDS accept the samples.
        Policy.DataRepresentation(use_cdrv0_representation=True),
    ]
    if ignore_local:
        policies.append(Policy.IgnoreLocal.Process)
    return Qos(*policies)


def pad_payload(data: bytes) -> bytes:
    """XTypes padding to a multiple of 4 bytes, its count in the encapsulation options (7.6.3.1.2)."""
    pad = -len(data) % 4
    if not pad:
        return data
    return data[:3] + bytes([data[3] | pad]) + data[4:] + b"\0" * pad


def unpad_payload(data: bytes) -> bytes:
    """Inverse of :func:`pad_payload`: exactly the CDR bytes :func:`msgs.serialize` made."""
    pad = data[3] & 3
    if not pad:
        return data
    return data[:3] + bytes([data[3] & ~3]) + data[4 : len(data) - pad]


class Participant:
    """A Cyclone participant on the configured domain, with topic and endpoint helpers."""

    def __init__(self, settings: DdsSettings, role: str = "node") -> None:
        from cyclonedds.domain import Domain, DomainParticipant
        from cyclonedds.qos import Policy, Qos

        self.domain_id = settings.resolved_domain()
        self._domain = Domain(self.domain_id, cyclonedds_xml(settings))
        qos = None
        if settings.graph_token:  # which graph this participant belongs to (see _DomainWatch)
            qos = Qos(Policy.Userdata(f"{CLAIM_PREFIX}{role} {settings.graph_token}".encode()))
        self.dp = DomainParticipant(self.domain_id, qos=qos)
        self._topics: dict[str, Any] = {}

    def close(self) -> None:
        """Delete the participant with every topic, reader and writer in it, now: the other
        participants on the domain drop them at once. A node process ends with ``os._exit``,
        which deletes nothing: its readers stayed matched in other graphs' writers until the
        lease ran out (at least 10 s, 60 s at the default node_timeout), and a reliable writer with a full history waits on a reader that
        never acknowledges (a write failing with DDS_RETCODE_TIMEOUT). Idempotent."""
        dp, self.dp = self.dp, None
        domain, self._domain = self._domain, None
        self._topics.clear()
        if dp is not None:
            dp.__del__()  # cyclonedds' Entity deletes itself (dds_delete) only there; once
        if domain is not None:
            # and the domain with its configuration, so that this process can make a participant
            # again (one domain at a time) while something still refers to this object
            domain.__del__()

    def topic(self, topic: str, typename: str) -> Any:
        from cyclonedds.topic import Topic

        from flexwing_ros.transport.dds_types import dds_topic_name, idl_struct

        if topic not in self._topics:
            self._topics[topic] = Topic(self.dp, dds_topic_name(topic), idl_struct(typename))
        return self._topics[topic]

    def writer(self, topic: str, typename: str, qos: QoSProfile) -> Any:
        from cyclonedds.pub import DataWriter

        return DataWriter(self.dp, self.topic(topic, typename), dds_qos(qos))

    def reader(self, topic: str, typename: str, qos: QoSProfile, ignore_local: bool = False) -> Any:
        """``ignore_local``: the reader does not match this process's writers (their samples
        are delivered in the process: see :mod:`flexwing_ros.transport.dds.node`)."""
        from cyclonedds.sub import DataReader

        return DataReader(self.dp, self.topic(topic, typename), dds_qos(qos, ignore_local))
