"""``flexwing run --live``: a WebSocket client (the Foxglove protocol, spoken here by hand with the
``websockets`` package) sees every topic advertised with its ros2msg schema and receives
/wing/state messages whose payloads are the bag's, byte for byte. Loopback only."""

from __future__ import annotations

import json
import socket
import struct
import threading

import pytest

from flexwing_ros.config import config_from_dict, to_dict

SUBPROTOCOL = "foxglove.sdk.v1"  # foxglove-sdk 0.30 (the Foxglove app offers it)
MESSAGE_DATA = 0x01  # binary opcode of a server message: sub id u32, log time u64, payload


class Viewer(threading.Thread):
    """A Foxglove client: subscribes to every channel as it is advertised, keeps what it gets."""

    def __init__(self, port: int, stall: bool = False) -> None:
        super().__init__(daemon=True)
        self.port, self.stall = port, stall
        self.channels: dict[int, dict] = {}
        self.received: dict[str, list[tuple[int, bytes]]] = {}
        self.connected = threading.Event()
        self.stop = threading.Event()
        self.got = threading.Condition()  # notified on every message and subscription
        self.subscribed: set[str] = set()
        self.error: BaseException | None = None

    def wait_subscribed(self, topics: set[str], timeout: float) -> bool:
        """Wait until the viewer has subscribed to every one of ``topics`` (or an error)."""
        with self.got:
            return self.got.wait_for(lambda: self.error is not None or topics <= self.subscribed, timeout)

    def wait_for(self, topic: str, log_time: int, timeout: float) -> bool:
        """Wait until a message of ``topic`` stamped ``log_time`` has arrived (or an error)."""
        with self.got:
            return self.got.wait_for(lambda: self.error is not None or any(
                t == log_time for t, _ in self.received.get(topic, ())), timeout)

    def run(self) -> None:
        from websockets.exceptions import ConnectionClosed
        from websockets.sync.client import connect

        try:
            with connect(f"ws://127.0.0.1:{self.port}", subprotocols=[SUBPROTOCOL], open_timeout=10,
                         max_size=None) as ws:
                self.connected.set()
                subs: dict[int, str] = {}
                while not self.stop.is_set():
                    if self.stall and subs:  # subscribed, then never reads again
                        self.stop.wait(0.05)
                        continue
                    try:
                        frame = ws.recv(timeout=0.2)
                    except TimeoutError:
                        continue
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        if msg.get("op") == "advertise":
                            new = []
                            for ch in msg["channels"]:
                                self.channels[ch["id"]] = ch
                                subs[ch["id"]] = ch["topic"]
                                new.append({"id": ch["id"], "channelId": ch["id"]})
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                            with self.got:
                                self.subscribed.update(ch["topic"] for ch in msg["channels"])
                                self.got.notify_all()
                    elif frame[0] == MESSAGE_DATA:
                        sub, log_time = struct.unpack_from("<IQ", frame, 1)
                        with self.got:
                            self.received.setdefault(subs[sub], []).append((log_time, bytes(frame[13:])))
                            self.got.notify_all()
        except ConnectionClosed:
            return  # the server stopped after the run
        except BaseException as exc:  # noqa: BLE001 - reported by the test
            with self.got:
                self.error = exc
                self.got.notify_all()
            self.connected.set()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cfg(small_cfg, duration: float = 0.02):
    data = to_dict(small_cfg)
    data["run"]["duration"] = duration
    return config_from_dict(data)


@pytest.mark.parametrize("transport", ["inproc", "dds"])
def test_a_viewer_gets_every_topic_with_its_schema_and_the_bag_payloads(small_cfg, tmp_path, transport):
    from flexwing_ros import msgs
    from flexwing_ros.bag import read_messages
    from flexwing_ros.transport.live import LiveServer
    from flexwing_ros.tunnel_graph import run_tunnel

    live = LiveServer(0)
    assert live.host == "127.0.0.1"
    viewer = Viewer(live.port)
    viewer.start()
    assert viewer.connected.wait(10) and viewer.error is None, viewer.error
    bag: dict[str, list[tuple[int, bytes]]] = {}
    # A viewer receives what is published after it has subscribed, and it subscribes to what is
    # advertised: /wing/state is offered before the run, so the viewer gets the whole stream
    # however fast the run is (the other topics are advertised by their first message).
    live.advertise("/wing/state", "flexwing_msgs/msg/BeamState")
    assert viewer.wait_subscribed({"/wing/state"}, timeout=30.0) and viewer.error is None, viewer.error
    try:
        summary = run_tunnel(_cfg(small_cfg), tmp_path / "bag", transport=transport, live=live)
        for m in read_messages(tmp_path / "bag"):
            bag.setdefault(m.topic, []).append((m.timestamp_ns, bytes(m.data)))
        # The viewer reads on its own thread, which a loaded machine may starve for seconds: wait
        # for the run's last state to arrive (the server sends everything it was given) rather
        # than for a fixed time, so that the test sees the whole stream, not a timing-dependent
        # prefix of it.
        assert viewer.wait_for("/wing/state", bag["/wing/state"][-1][0], timeout=60.0), \
            "the viewer never received the run's last /wing/state"
    finally:
        live.close()
        viewer.stop.set()
        viewer.join(10)
    assert viewer.error is None, viewer.error
    advertised = {ch["topic"]: ch for ch in viewer.channels.values()}
    assert set(advertised) == set(bag) == set(summary.topics)
    for topic, ch in advertised.items():
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
        typename = ch["schemaName"]
        assert ch["schema"] == msgs.msgdef_text(typename)
    assert advertised["/wing/state"]["schemaName"] == "flexwing_msgs/msg/BeamState"
    assert advertised["/wing/markers"]["schemaName"] == "visualization_msgs/msg/MarkerArray"
    # Subscribed before step 0: every state at its stamp, the very bytes of the bag.
    states = viewer.received["/wing/state"]
    recorded = bag["/wing/state"]
    assert states == recorded
    decoded = msgs.deserialize(states[-1][1], "flexwing_msgs/msg/BeamState")
    assert decoded.step == 10
    in_bag = msgs.deserialize(recorded[-1][1], "flexwing_msgs/msg/BeamState")
    assert list(decoded.positions) == list(in_bag.positions) and decoded.header == in_bag.header
    assert summary.live_sent == summary.messages and summary.live_dropped == 0


def test_a_stalled_viewer_never_slows_or_stops_the_run(small_cfg, tmp_path):
    from flexwing_ros.transport.live import LiveServer
    from flexwing_ros.tunnel_graph import run_tunnel

    live = LiveServer(0)
    viewer = Viewer(live.port, stall=True)
    viewer.start()
    assert viewer.connected.wait(10)
    try:
        summary = run_tunnel(_cfg(small_cfg, 0.04), tmp_path / "bag", transport="inproc", live=live)
    finally:
        live.close()
        viewer.stop.set()
        viewer.join(5)
    assert summary.stopped_by != "error" and summary.steps == 20
    assert summary.live_sent + summary.live_dropped == summary.messages


def test_a_full_queue_drops_and_counts(monkeypatch):
    from flexwing_ros.transport import live as live_mod

    server = live_mod.LiveServer(0)
    monkeypatch.setattr(live_mod, "QUEUE_SIZE", 0)  # the sender can never keep up
    try:
        for i in range(5):
            server.tap("/x", "std_msgs/msg/String", i, b"\x00\x01\x00\x00\x01\x00\x00\x00\x00")
    finally:
        server.close()
    assert (server.sent, server.dropped) == (0, 5)


def test_a_port_in_use_is_a_one_line_error_before_the_run(run_cli, tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        code, out, err = run_cli("run", "test/nodes/small.yaml", "--live", str(port), "--out", str(tmp_path / "bag"),
                                 "--quiet")
    assert code == 2
    assert err.strip().count("\n") == 0 and f"127.0.0.1:{port}" in err and "in use" in err
    assert "Traceback" not in err
    assert not (tmp_path / "bag").exists()  # nothing ran


def test_a_closed_server_has_released_its_port() -> None:
    """close() returns only once nothing listens on the port (foxglove-sdk's stop returns about
    1 ms before its socket is dropped: an immediate bind failed 187 times in 200 without the
    wait), so a run that follows in the same process can serve on the same port."""
    from flexwing_ros.transport.live import LiveServer

    for _ in range(20):
        live = LiveServer(0)
        live.close()
        with socket.socket() as s:
            s.bind(("127.0.0.1", live.port))


def test_the_cli_serves_and_reports(run_cli, tmp_path):
    port = _free_port()
    out = tmp_path / "bag"
    code, text, err = run_cli("run", "test/nodes/small.yaml", "--duration", "0.004", "--live", str(port),
                              "--out", str(out), "--quiet", "--json", str(tmp_path / "run.json"))
    assert code == 0, err
    assert f"ws://localhost:{port}" in text and "dropped" in text
    data = json.loads((tmp_path / "run.json").read_text())
    assert data["live_dropped"] == 0 and data["live_sent"] == data["messages"]
    # the server is stopped and its socket released before the run returns: the port is free
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))
