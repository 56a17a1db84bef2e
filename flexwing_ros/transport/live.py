"""The live view: every message of a run served over the Foxglove WebSocket protocol while it runs.

``flexwing run --live [PORT]`` opens a :class:`LiveServer` before the run starts and hands
:meth:`LiveServer.tap` to the run beside the bag recorder (the transport's recording hook sees
every message on every transport, as CDR bytes). Each topic becomes a channel with its ``ros2msg``
schema, the same text the bag embeds, and message encoding ``cdr``; a message is logged with its
record stamp (simulated time), so a viewer's clock and the headers agree.

The run never waits for a viewer: :meth:`tap` only appends to a bounded queue, and a sender thread
hands the queue to foxglove-sdk, whose server keeps a bounded backlog per client (the oldest
message is dropped when a client reads too slowly). Messages the queue had no room for are dropped
and counted (:attr:`LiveServer.dropped`, the run summary's ``live_dropped``).
"""

from __future__ import annotations

import collections
import socket
import threading
import time
from typing import Any

from flexwing_ros import msgs
from flexwing_ros.errors import UsageError

#: messages waiting for the sender thread before the newest are dropped (about 2 s of a default run)
QUEUE_SIZE = 8192
#: messages foxglove-sdk buffers per client before it drops that client's oldest
CLIENT_BACKLOG = 4096
#: s between two hand-overs of the queue to the server (a viewer's latency, 50 per second)
SEND_PERIOD = 0.02
DEFAULT_PORT = 8765
DEFAULT_HOST = "127.0.0.1"
#: s that close() waits for the server's listening socket to be released (foxglove-sdk's stop
#: returns before its runtime drops the socket: about 1 ms later on an idle host)
RELEASE_TIMEOUT = 5.0


class LiveServer:
    """A Foxglove WebSocket server fed by a run's recorder hook.

    Raises:
        UsageError: the port cannot be bound (in use, or not permitted), before any run starts.
    """

    def __init__(self, port: int = DEFAULT_PORT, host: str = DEFAULT_HOST, name: str = "flexwing_ros") -> None:
        import foxglove

        self._fox = foxglove
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=name, host=host, port=port, context=self.context,
                                                message_backlog_size=CLIENT_BACKLOG)
        except RuntimeError as exc:  # foxglove raises FoxgloveError (a RuntimeError) for a failed bind
            reason = str(exc).split("Failed to bind port: ", 1)[-1]
            raise UsageError(f"--live: cannot serve on {host}:{port}: {reason}") from None
        self.host, self.port = host, int(self.server.port)
        self.channels: dict[str, Any] = {}
        self.queue: collections.deque[tuple[str, str, int, bytes]] = collections.deque()
        self.sent = 0  # messages accepted (queued for the server)
        self.dropped = 0  # messages the queue had no room for
        self._wake = threading.Event()
        self._lock = threading.Lock()
        self._closing = False
        self._thread = threading.Thread(target=self._send_loop, name="flexwing-live", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"ws://{'localhost' if self.host in ('127.0.0.1', '::1') else self.host}:{self.port}"

    def tap(self, topic: str, typename: str, stamp_ns: int, data: bytes) -> None:
        """The recorder hook: queue one message, or drop and count it when the queue is full."""
        if len(self.queue) >= QUEUE_SIZE:
            self.dropped += 1
            return
        self.queue.append((topic, typename, stamp_ns, data))  # the sender polls: no wake-up per message
        self.sent += 1

    def advertise(self, topic: str, typename: str) -> None:
        """Offer ``topic`` to viewers now, before its first message (a viewer can only receive
        what is published after it has subscribed, and it subscribes to what is advertised)."""
        self._channel(topic, typename)

    def _channel(self, topic: str, typename: str) -> Any:
        channel = self.channels.get(topic)
        if channel is None:
            with self._lock:  # advertise() and the sender thread may both create channels
                channel = self.channels.get(topic)
                if channel is None:
                    schema = self._fox.Schema(name=typename, encoding="ros2msg",
                                              data=msgs.msgdef_text(typename).encode())
                    channel = self._fox.Channel(topic, schema=schema, message_encoding="cdr", context=self.context)
                    self.channels[topic] = channel
        return channel

    def _send_loop(self) -> None:
        queue = self.queue
        while True:
            # every SEND_PERIOD (or at close): a thread woken per message would take the GIL from
            # the run thousands of times a second
            self._wake.wait(SEND_PERIOD)
            self._wake.clear()
            while queue:
                topic, typename, stamp, data = queue.popleft()
                self._channel(topic, typename).log(data, log_time=stamp)
            if self._closing:
                return

    def close(self, linger: float = 0.0) -> None:
        """Send what is queued, wait ``linger`` s (so a viewer gets the last messages), stop."""
        self._closing = True
        self._wake.set()
        self._thread.join(10.0)
        if linger > 0:
            threading.Event().wait(linger)
        self.server.stop()
        _wait_released(self.host, self.port, RELEASE_TIMEOUT)


def _wait_released(host: str, port: int, timeout: float) -> bool:
    """Wait until nothing listens on ``host:port`` any more (so the next run may serve there),
    at most ``timeout`` s; whether it was released. The probe sets SO_REUSEADDR, as a server
    does, so a viewer's connection in TIME_WAIT does not count as a listener."""
    family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    deadline = time.monotonic() + timeout
    while True:
        with socket.socket(family, kind, proto) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(address)
                return True
            except OSError:
                if time.monotonic() > deadline:
                    return False
        time.sleep(0.001)


__all__ = ["CLIENT_BACKLOG", "DEFAULT_HOST", "DEFAULT_PORT", "LiveServer", "QUEUE_SIZE", "RELEASE_TIMEOUT"]
