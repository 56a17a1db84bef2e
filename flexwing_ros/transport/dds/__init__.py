"""The dds transport: every node in its own OS process on Eclipse Cyclone DDS.

Naming follows ROS 2 (rmw_cyclonedds): topic ``/wing/state`` is the DDS topic ``rt/wing/state``,
type ``flexwing_msgs/msg/BeamState`` the DDS type ``flexwing_msgs::msg::dds_::BeamState_``
(:mod:`flexwing_ros.transport.dds_types` builds the types from the typestore). Payloads are the
rosbags CDR bytes of :func:`flexwing_ros.msgs.serialize`, written as they are (plus XTypes
padding to 4 bytes, counted in the encapsulation options), and stamped with the publisher's
sim time as the DDS source timestamp.

Discovery is loopback-only unless :class:`DdsSettings` names peers: the Cyclone configuration
built by :func:`cyclonedds_xml` selects the 127.0.0.1 interface only, disables multicast and
lists 127.0.0.1 as the only peer. It is passed to every participant in code (``Domain(id, xml)``),
so an inherited ``CYCLONEDDS_URI`` can never widen it.

The launcher (:func:`run_dds`) runs in the calling process:

1. starts one process per node factory (forked from a ``multiprocessing`` forkserver that
   preloads the transport and the factories' modules: factories must pickle);
2. each child builds its node and reports its endpoints; the launcher tells every child how
   many readers each of its topics has (other nodes plus the launcher's own recording
   readers) and the child waits until its writers have matched them all;
3. once all are ready, it starts every child (each calls ``node.start()`` and spins);
4. it records every topic through its own readers, watches the children (a dead process is
   noticed within ``poll`` seconds, 0.05 s by default, well inside the 2 s the issue asks) and
   stops the graph when it is quiescent (every child idle and every published sample taken
   by every reader), when the stop predicate fires, on a node failure or on SIGINT;
5. it fails the run, rather than wait for ever, on a stall (every child idle, nothing changing
   for ``stall_timeout`` s, counts disagreeing; pairs whose QoS may drop samples, best effort or
   keep-last history, may fall short after 1 s of calm) and on a node that has work and says
   nothing for ``node_timeout`` s (one callback that long, a stopped process). A callback
   shorter than that is not a stall: the child said it was busy.

One graph per domain. Before any node may publish, the launcher listens on the domain for
``DISCOVERY_WINDOW`` s (while the nodes build): another flexwing graph there (its participants
carry a claim in their USER_DATA, the older claim wins) or another process publishing a topic
this graph publishes refuses the run (:class:`~flexwing_ros.errors.DomainInUseError`, exit 2)
with a domain to choose instead. A running graph never stops for a newcomer: samples from
writers outside it are dropped by its nodes and its recorder (logged once per writer).

The package, one job per module: :mod:`~flexwing_ros.transport.dds.settings` (settings, the
Cyclone XML, QoS, payload padding, the participant), :mod:`~flexwing_ros.transport.dds.node` (a
node process and its spin loop), :mod:`~flexwing_ros.transport.dds.launcher` (the
:class:`Launcher`), :mod:`~flexwing_ros.transport.dds.accounting` (quiescence, stall and
``node_timeout`` tests on the children's reports), :mod:`~flexwing_ros.transport.dds.domain`
(the domain claim, foreign writers), :mod:`~flexwing_ros.transport.dds.protocol` (the typed
pipe messages) and :mod:`~flexwing_ros.transport.dds.cyclone_adapter` (the only use of
cyclonedds internals). Everything is logged on the ``flexwing_ros.transport.dds`` logger.
"""

from __future__ import annotations

from flexwing_ros.transport.dds.settings import (
    CLAIM_PREFIX,
    DOMAIN_ENV,
    DdsSettings,
    Participant,
    cyclonedds_xml,
    dds_qos,
    pad_payload,
    unpad_payload,
)
from flexwing_ros.transport.dds import cyclone_adapter, protocol  # noqa: E402 - after settings
from flexwing_ros.transport.dds.domain import DISCOVERY_WINDOW, _DomainWatch, _WriterFilter
from flexwing_ros.transport.dds.accounting import (
    OVERWRITE_SETTLE,
    _check_answering,
    _Child,
    _may_drop,
    _owes_work,
    _published,
    _quiescent,
    _stall_report,
    _StallWatch,
)
from flexwing_ros.transport.dds.node import PROCESS_PREFIX, REPORT_AFTER_NS, DdsContext, _child_main
from flexwing_ros.transport.dds.launcher import Launcher, run_dds

__all__ = [
    "CLAIM_PREFIX", "DISCOVERY_WINDOW", "DOMAIN_ENV", "OVERWRITE_SETTLE", "PROCESS_PREFIX", "REPORT_AFTER_NS",
    "DdsContext", "DdsSettings", "Launcher", "Participant", "cyclone_adapter", "cyclonedds_xml", "dds_qos",
    "pad_payload", "protocol", "run_dds", "unpad_payload",
]
