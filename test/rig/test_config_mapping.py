"""The rig's settings dataclasses take the config's sections name for name (docs/architecture.md).

The builder below is the whole mapping the node layer needs: every key of the config sections has
a field of the same name and unit in the settings; the extras come from wing.spar, tunnel and run.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from flexwing_ros.config import load_config
from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Settings
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings, ServoSettings
from flexwing_ros.core.rig.sdt import SdtSettings, ShapeSensing

CONFIG = Path(__file__).resolve().parents[2] / "config" / "meng2021.yaml"


def same_names(cls: type, section: Any, **extra: Any) -> Any:
    """cls built from the config section's fields (all of which cls must have) plus extras."""
    values = {f.name: getattr(section, f.name) for f in dataclasses.fields(section)}
    missing = set(values) - {f.name for f in dataclasses.fields(cls)}
    assert not missing, f"{cls.__name__} lacks config keys {missing}"
    values.update(extra)
    return cls(**values)


@pytest.mark.skipif(not CONFIG.exists(), reason="config/meng2021.yaml not on this branch")
def test_settings_build_from_the_default_config_and_run() -> None:
    cfg = load_config(CONFIG)
    servo = same_names(ServoSettings, cfg.gust.servo)
    gust = same_names(GustSettings, cfg.gust, servo=servo, start_time=cfg.tunnel.settle_time)
    gen = GustGenerator(gust, cfg.tunnel.speed)
    state, smp = gen.step(gen.initial_state(), cfg.run.dt)
    assert np.isfinite(smp.w_ref)
    spar = cfg.wing.spar
    fbg = FbgInterrogator(same_names(FbgSettings, cfg.sensors.fbg, thickness=spar.thickness, width=spar.width, seed=cfg.run.seed), cfg.wing.span)
    edges = np.linspace(0.0, cfg.wing.span, cfg.wing.elements + 1)
    _, scan = fbg.step(fbg.initial_state(), 0.0, np.zeros((cfg.wing.elements, 6)), edges)
    assert scan is not None and scan.strains.shape == (5,)
    adxl = Adxl345(same_names(Adxl345Settings, cfg.sensors.adxl345, seed=cfg.run.seed))
    _, a = adxl.step(adxl.initial_state(), 0.0, np.array([-9.81, 0.0, 0.0]))
    assert a is not None and a.counts[0] == round(-9.81 / a.scale)
    sdt = same_names(SdtSettings, cfg.sdt)
    lay = fbg.layout
    shape = ShapeSensing(sdt, cfg.wing.span, lay.stations, lay.y_face, lay.z_face).reconstruct(scan.strains)
    assert shape.displacements.shape == (cfg.sdt.output_stations, 3)
