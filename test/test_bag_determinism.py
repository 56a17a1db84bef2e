"""Same messages, same bag: the MCAP depends only on the messages and their order, never on wall time."""

from __future__ import annotations

import time
from pathlib import Path

from flexwing_ros import msgs
from flexwing_ros.bag import BagRecorder

SMALL = Path(__file__).resolve().parent / "nodes" / "small.yaml"
STATE = "flexwing_msgs/msg/BeamState"


def _record(path: Path, pause_at: int | None) -> bytes:
    with BagRecorder(path, custom_data={"seed": "1"}) as bag:
        for i in range(400):
            if i == pause_at:
                time.sleep(0.7)  # a slow step (longer than any wall-clock flush interval would be)
            t = i * 0.002
            bag.write_msg("/clock", "rosgraph_msgs/msg/Clock", round(t * 1e9),
                          msgs.make("rosgraph_msgs/msg/Clock", clock=msgs.time_msg(t)))
            bag.write_msg("/wing/state", STATE, round(t * 1e9),
                          msgs.make(STATE, header=msgs.header(t), step=i, strains=[float(i)] * 48))
    return (path / f"{path.name}.mcap").read_bytes()


def test_wall_time_does_not_change_the_file(tmp_path):
    assert _record(tmp_path / "steady", None) == _record(tmp_path / "paused", 150)


def test_same_seed_runs_give_byte_identical_mcap_files(tmp_path):
    """Two inproc runs of the same config and seed, to bags of different names: the MCAP files are
    identical byte for byte, and metadata.yaml differs only in the file name it lists."""
    from flexwing_ros.config import load_config
    from flexwing_ros.tunnel_graph import run_tunnel, with_duration

    cfg = with_duration(load_config(SMALL), 0.1)  # 50 steps, 10 chunk periods
    a, b = tmp_path / "first", tmp_path / "second"
    run_tunnel(cfg, a, transport="inproc")
    run_tunnel(cfg, b, transport="inproc")
    data_a, data_b = (a / "first.mcap").read_bytes(), (b / "second.mcap").read_bytes()
    assert len(data_a) == len(data_b) and data_a == data_b
    meta_a = (a / "metadata.yaml").read_text().replace("first.mcap", "NAME.mcap")
    meta_b = (b / "metadata.yaml").read_text().replace("second.mcap", "NAME.mcap")
    assert meta_a == meta_b
