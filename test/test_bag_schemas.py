"""The bag's MCAP schemas carry each flexwing_msgs type's .msg text, comments (units) included, as
``ros2 bag`` embeds them, and independent readers still decode every message from them."""

from __future__ import annotations

import numpy as np
import yaml

from flexwing_ros import msgs
from flexwing_ros.bag import BagRecorder, bag_info, read_topic

FBG = "flexwing_msgs/msg/FbgScan"
STATE = "flexwing_msgs/msg/BeamState"
IMU = "sensor_msgs/msg/Imu"


def _write(path):
    with BagRecorder(path) as bag:
        for i in range(3):
            t = 0.002 * i
            ns = round(t * 1e9)
            bag.write_msg("/sensors/fbg", FBG, ns, msgs.make(
                FBG, header=msgs.header(t), scan=i, grating_ids=["flap_0.10"], stations=[0.1], faces=["flap+"],
                nominal_wavelengths=[1530.0], wavelengths=[1530.0 + 0.01 * i], strains=[1e-6 * i], valid=[True]))
            bag.write_msg("/wing/state", STATE, ns, msgs.make(STATE, header=msgs.header(t), step=i, num_elements=1,
                                                               strains=np.arange(6.0) * i))
            bag.write_msg("/sensors/adxl345/imu", IMU, ns, msgs.make(IMU, header=msgs.header(t, "adxl345")))


def test_independent_reader_sees_the_units_in_every_own_schema(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = tmp_path / "b"
    _write(bag)
    with open(bag / "b.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        schemas = {s.name: s for s in reader.get_summary().schemas.values()}
        decoded = [(ch.topic, m) for _s, ch, _r, m in reader.iter_decoded_messages()]
    fbg = schemas[FBG]
    assert fbg.encoding == "ros2msg"
    text = fbg.data.decode()
    # the .msg file, first line and comments, then its dependencies as ros2 bag lists them
    own = (msgs.MSG_DIR / "FbgScan.msg").read_text()
    assert text.startswith(own.rstrip("\n") + "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n")
    assert "float64[] wavelengths           # nm, measured Bragg wavelength (quantized, with noise)" in text
    assert "# J" in schemas[STATE].data.decode() and "# m, undeformed spar length" in schemas[STATE].data.decode()
    assert "#" not in schemas[IMU].data.decode()  # standard types: as the typestore generates them
    # still decodable from the commented schemas, and the payloads are unchanged
    scans = [m for topic, m in decoded if topic == "/sensors/fbg"]
    assert [s.scan for s in scans] == [0, 1, 2]
    assert list(scans[2].wavelengths) == [1530.0 + 0.02]
    assert [list(s.strains) for s in read_topic(bag, "/wing/state")] == [list(np.arange(6.0) * i) for i in range(3)]


def test_rosbags_anyreader_parses_the_commented_schemas(tmp_path):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "b"
    _write(bag)
    with AnyReader([bag]) as reader:  # builds its types from the embedded schemas
        conns = [c for c in reader.connections if c.topic == "/sensors/fbg"]
        scans = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages(connections=conns)]
    assert [list(s.nominal_wavelengths) for s in scans] == [[1530.0]] * 3


def test_metadata_names_the_jazzy_distro_and_keep_all_publishers(tmp_path):
    from flexwing_ros.bag import qos_profile

    bag = tmp_path / "b"
    with BagRecorder(bag) as rec:
        rec.add_topic("/wing/state", STATE, qos_profile(depth=1000, keep_all=True))
        rec.write_msg("/wing/state", STATE, 0, msgs.make(STATE, header=msgs.header(0.0)))
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["ros_distro"] == "jazzy"
    qos = meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
    assert qos[0]["history"] == "keep_all"
    assert bag_info(bag).topics[0].qos == "reliable, volatile, keep all"
