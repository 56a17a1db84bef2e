"""Exact-time synchronization of topics (message_filters.TimeSynchronizer's role)."""

from __future__ import annotations

from typing import Any, Callable, Sequence

from flexwing_ros import msgs
from flexwing_ros.transport.api import LOCKSTEP, Node, QoSProfile, as_qos

#: Pending stamps kept on a pair that may drop samples (best effort or keep-last).
LOSSY_QUEUE = 100


class ExactTimeSynchronizer:
    """Call ``callback(msg_0, ..., msg_k)`` once every topic has a message with the same stamp.

    Each message must have ``header.stamp``. Stamps on each topic are assumed non-decreasing (the
    lock-step order), so once a stamp completes every older incomplete stamp can never complete
    and is dropped (counted in :attr:`dropped`).

    On reliable keep-all subscriptions (the lock-step QoS) the transport loses nothing, so every
    pending stamp completes once its last topic catches up, however far behind that topic is (an
    observer's topic on a busy host can lag the loop by hundreds of steps): by default no pending
    stamp is dropped for lack of room there. On a pair that may drop by design (best effort,
    keep-last) at most ``LOSSY_QUEUE`` pending stamps are kept, as message_filters does. A stamp
    dropped for lack of room is logged once per synchronizer.

    Args:
        node: the node that owns the subscriptions.
        topics: ``(msgtype, topic)`` pairs, in callback argument order.
        callback: called with one message per topic, all with the same stamp.
        qos: QoS of every subscription.
        queue_size: pending stamps kept before the oldest is dropped; None: unbounded on a
            reliable keep-all QoS, ``LOSSY_QUEUE`` otherwise.
    """

    def __init__(self, node: Node, topics: Sequence[tuple[type | str, str]],
                 callback: Callable[..., None], qos: QoSProfile | int = LOCKSTEP,
                 queue_size: int | None = None) -> None:
        if len(topics) < 2:
            raise ValueError("`topics` needs at least two (msgtype, topic) pairs")
        if queue_size is not None and queue_size < 1:
            raise ValueError(f"`queue_size` must be >= 1, got {queue_size}")
        if queue_size is None:
            queue_size = None if as_qos(qos).lossless else LOSSY_QUEUE
        self.node = node
        self.callback = callback
        self.queue_size = queue_size
        self.n = len(topics)
        self.pending: dict[int, list[Any]] = {}
        self.dropped = 0
        self.overflowed = False  # a stamp was dropped for lack of room (logged once)
        self.subscriptions = [
            node.create_subscription(msgtype, topic, self._receiver(i), qos)
            for i, (msgtype, topic) in enumerate(topics)
        ]

    def _receiver(self, index: int) -> Callable[[Any], None]:
        def receive(msg: Any) -> None:
            self._add(index, msg)

        return receive

    def _add(self, index: int, msg: Any) -> None:
        stamp = msgs.time_to_ns(msg.header.stamp)
        slots = self.pending.setdefault(stamp, [None] * self.n)
        slots[index] = msg
        if all(m is not None for m in slots):
            for old in [s for s in self.pending if s < stamp]:
                del self.pending[old]
                self.dropped += 1
            del self.pending[stamp]
            self.callback(*slots)
        elif self.queue_size is not None and len(self.pending) > self.queue_size:
            oldest = min(self.pending)
            del self.pending[oldest]
            if not self.overflowed:
                self.node.get_logger().warning(
                    f"exact-time synchronizer dropped stamp {oldest * 1e-9:.9f} s: more than "
                    f"{self.queue_size} stamps pending (a topic lags the others); later drops are only counted")
            self.overflowed = True
            self.dropped += 1
