"""Messages the nodes publish from prepared CDR layouts (msgs.CdrLayout) carry their own bytes:
over a whole run of the default and the small config, every one must be what the generated
serializer makes of the message's fields, byte for byte (so the bag is the one field-by-field
serialization gives), and the prepared path must be taken."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexwing_ros import msgs
from flexwing_ros.config import load_config
from flexwing_ros.tunnel_graph import run_tunnel

ROOT = Path(__file__).resolve().parents[2]
#: the types the default config's nodes publish prepared
PREPARED = (msgs.T_FBG, msgs.T_FIELD, msgs.T_SERVO, msgs.T_ADXL, msgs.T_IMU, msgs.T_SHAPE, msgs.T_POINT)


@pytest.mark.parametrize("config", ["small", "default"])
def test_every_prepared_message_is_its_fields_serialization(config, small_cfg, tmp_path, monkeypatch):
    cfg = small_cfg if config == "small" else load_config(ROOT / "config" / "meng2021.yaml")
    prepared: dict[str, int] = {}
    serialize = msgs.serialize

    def checked(msg, typename):
        data = serialize(msg, typename)
        if getattr(msg, msgs.PREPARED_ATTR, None) is not None:
            prepared[typename] = prepared.get(typename, 0) + 1
            assert data == msgs.serialize_generated(msg, typename), typename
        return data

    monkeypatch.setattr(msgs, "serialize", checked)
    run_tunnel(cfg, tmp_path / "run", duration=min(cfg.run.duration, 0.03))
    from flexwing_ros.core import _backend

    if _backend.HAVE_NUMBA:  # the references (FLEXWING_NO_NUMBA) publish through the builders
        want = {msgs.T_FBG} if config == "small" else set(PREPARED)
        assert {t for t, n in prepared.items() if n > 5} >= want, prepared
