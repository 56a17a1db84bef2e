"""config/foxglove/tunnel.json against what Foxglove reads, and against a recorded bag.

The keys allowed here are the ones Foxglove Studio's own source reads (foxglove/studio, the open
source releases up to v1.87, packages/studio-base/src/):

- the layout file: ``LayoutData`` in context/CurrentLayoutContext/actions.ts (``configById``,
  ``layout``, ``globalVariables``, ``userNodes``, ``version``; earlier releases also kept
  ``playbackConfig`` and ``linkedGlobalVariables``); a panel id is ``<type>!<anything>``
  (util/layout.ts ``getPanelTypeFromId``) with the types of panels/index.ts (``3D``, ``Plot``), and
  a panel's own title is the config key ``foxglovePanelTitle`` (util/layout.ts
  ``PANEL_TITLE_CONFIG_KEY``);
- the Plot panel: ``PlotConfig`` and ``PlotPath`` in panels/Plot/config.ts, ``TimestampMethod``
  in util/time.ts;
- the 3D panel: ``RendererConfig`` in panels/ThreeDeeRender/config.ts and IRenderer.ts (the
  config ThreeDeeRender.tsx loads: cameraState, followTf, followMode, scene, publish, transforms,
  topics, layers, imageMode), the camera fields of renderables/CameraStateSettings.ts, the grid
  layer's ``LayerSettingsGrid`` in renderables/Grids.ts.

Then every topic the layout names is in a bag the default config records, under the schema the
panel expects, the frame the 3D panel follows is in its TF tree, and every plot's message path
(``/topic.field.field[i]``) resolves, in messages decoded by the independent mcap reader from the
bag's embedded schemas, to a number.
"""

from __future__ import annotations

import json
import math
import re
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "config" / "foxglove" / "tunnel.json"

LAYOUT_KEYS = {"configById", "layout", "globalVariables", "userNodes", "version", "playbackConfig",
               "linkedGlobalVariables"}
PANEL_TYPES = {"3D", "Plot"}
TITLE = "foxglovePanelTitle"
PLOT_KEYS = {"paths", "minXValue", "maxXValue", "minYValue", "maxYValue", "showLegend", "legendDisplay",
             "showPlotValuesInLegend", "showXAxisLabels", "showYAxisLabels", "isSynced", "xAxisVal", "xAxisPath",
             "followingViewWidth", "sidebarDimension", "showSidebar", "sidebarWidth", TITLE}
PLOT_PATH_KEYS = {"value", "enabled", "color", "label", "timestampMethod", "showLine", "lineSize"}
TIMESTAMP_METHODS = {"receiveTime", "headerStamp"}
X_AXIS = {"timestamp", "index", "custom", "currentCustom"}
LEGEND = {"floating", "top", "left", "none"}
RENDERER_KEYS = {"cameraState", "followTf", "followMode", "scene", "publish", "transforms", "topics", "layers",
                 "imageMode", "version", "namespacedTopics", TITLE}
FOLLOW_MODES = {"follow-pose", "follow-position", "follow-none"}
SCENE_KEYS = {"enableStats", "backgroundColor", "labelScaleFactor", "ignoreColladaUpAxis", "meshUpAxis",
              "transforms", "syncCamera", "topicsVisible"}
SCENE_TF_KEYS = {"editable", "showLabel", "labelSize", "axisScale", "lineWidth", "lineColor", "enablePreloading"}
CAMERA_KEYS = {"distance", "perspective", "phi", "thetaOffset", "target", "targetOffset", "targetOrientation",
               "fovy", "near", "far"}
TOPIC_KEYS = {"visible", "frameLocked"}
GRID_KEYS = {"visible", "frameLocked", "label", "instanceId", "layerId", "frameId", "size", "divisions",
             "lineWidth", "color", "position", "rotation", "order"}
PUBLISH_TYPES = {"pose", "point", "pose_estimate"}
#: schemas the 3D panel draws, per topic the layout shows in it
THREE_D_SCHEMAS = {"visualization_msgs/msg/MarkerArray", "tf2_msgs/msg/TFMessage"}


def _layout() -> dict:
    return json.loads(LAYOUT.read_text())


def _leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert set(node) <= {"first", "second", "direction", "splitPercentage"}, node
    assert node["direction"] in ("row", "column") and 0 < node.get("splitPercentage", 50) < 100
    return _leaves(node["first"]) + _leaves(node["second"])


def _panels(kind: str) -> list[dict]:
    return [p for k, p in _layout()["configById"].items() if k.split("!", 1)[0] == kind]


def test_the_layout_uses_only_what_foxglove_reads():
    layout = _layout()
    assert set(layout) <= LAYOUT_KEYS
    panels = layout["configById"]
    assert sorted(_leaves(layout["layout"])) == sorted(panels)  # every panel placed, once
    for pid in panels:
        assert "!" in pid and pid.split("!", 1)[0] in PANEL_TYPES, pid
    (three_d,) = _panels("3D")
    assert set(three_d) <= RENDERER_KEYS
    assert three_d["followMode"] in FOLLOW_MODES
    assert set(three_d["scene"]) <= SCENE_KEYS and set(three_d["scene"].get("transforms", {})) <= SCENE_TF_KEYS
    assert set(three_d["cameraState"]) <= CAMERA_KEYS
    assert three_d["publish"]["type"] in PUBLISH_TYPES
    for settings in three_d["topics"].values():
        assert set(settings) <= TOPIC_KEYS
    for instance, layer in three_d["layers"].items():
        assert layer["layerId"] == "foxglove.Grid" and layer["instanceId"] == instance
        assert set(layer) <= GRID_KEYS
    plots = _panels("Plot")
    assert len(plots) == 4
    for plot in plots:
        assert set(plot) <= PLOT_KEYS, set(plot) - PLOT_KEYS
        assert plot["xAxisVal"] in X_AXIS and plot["legendDisplay"] in LEGEND
        assert isinstance(plot.get(TITLE), str)
        for path in plot["paths"]:
            assert set(path) <= PLOT_PATH_KEYS, set(path) - PLOT_PATH_KEYS
            assert path["timestampMethod"] in TIMESTAMP_METHODS and path["enabled"] is True


@pytest.fixture(scope="module")
def default_bag(tmp_path_factory):
    """A few steps of the default config (whose grid and gratings the layout's indices assume),
    read by mcap + mcap-ros2-support from the bag's embedded schemas."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from flexwing_ros.config import load_config
    from flexwing_ros.tunnel_graph import run_tunnel

    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    out = tmp_path_factory.mktemp("layout") / "bag"
    run_tunnel(cfg, out, duration=40 * cfg.run.dt, transport="inproc")  # two drawn frames at 30 Hz
    schemas: dict[str, str] = {}
    messages: dict[str, list] = defaultdict(list)
    with next(out.glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, decoded in reader.iter_decoded_messages():
            schemas[channel.topic] = schema.name
            messages[channel.topic].append(decoded)
    return schemas, messages


_PART = re.compile(r"([A-Za-z_]\w*)(?:\[(\d+)\])?")


def _resolve(path: str, topics) -> tuple[str, list[tuple[str, int | None]]]:
    """Split a message path ``/topic.a.b[i]`` into its topic (the longest recorded topic it starts
    with) and its field accesses."""
    topic = max((t for t in topics if path.startswith(t + ".")), key=len, default=None)
    assert topic is not None, f"{path}: no recorded topic"
    parts = []
    for part in path[len(topic) + 1:].split("."):
        m = _PART.fullmatch(part)
        assert m, f"{path}: {part!r} is not a field or field[index]"
        parts.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return topic, parts


def test_every_topic_and_message_path_of_the_layout_resolves_in_a_recorded_bag(default_bag):
    schemas, messages = default_bag
    (three_d,) = _panels("3D")
    for topic in three_d["topics"]:
        assert schemas.get(topic) in THREE_D_SCHEMAS, topic
    frames = {tf.child_frame_id for t in ("/tf", "/tf_static") for m in messages[t] for tf in m.transforms}
    frames |= {tf.header.frame_id for t in ("/tf", "/tf_static") for m in messages[t] for tf in m.transforms}
    assert three_d["followTf"] in frames
    assert {layer["frameId"] for layer in three_d["layers"].values()} <= frames
    paths = [s["value"] for plot in _panels("Plot") for s in plot["paths"]]
    assert len(paths) >= 10
    for path in paths:
        topic, parts = _resolve(path, schemas)
        for msg in messages[topic]:
            value = msg
            for name, index in parts:
                assert hasattr(value, name), f"{path}: {schemas[topic]} has no field {name}"
                value = getattr(value, name)
                if index is not None:
                    assert index < len(value), f"{path}: {name} holds {len(value)} values"
                    value = value[index]
            assert isinstance(value, (int, float)) and not isinstance(value, bool), f"{path}: not a number"
            assert math.isfinite(value), path


def test_the_tip_plot_compares_the_tip_node_z_with_the_sdt_tip(default_bag):
    """/wing/state.positions[i] is the tip node's z: the flat positions hold x, y, z per node."""
    from flexwing_ros.config import load_config

    cfg = load_config(ROOT / "config" / "meng2021.yaml")
    (tip,) = [p for p in _panels("Plot") if any(s["value"].startswith("/sdt/tip.") for s in p["paths"])]
    values = [s["value"] for s in tip["paths"]]
    assert f"/wing/state.positions[{3 * cfg.wing.elements + 2}]" in values
    assert "/sdt/tip.point.z" in values
