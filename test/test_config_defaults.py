"""One definition per setting: a config section and the core settings it becomes agree.

The assembly layer builds each core settings object from the fields it shares with its config
section (same name, same meaning), so a setting the config names reaches the core, and the core's
own default for it equals the config's: a run and a direct use of the core mean the same rig.
The config takes those defaults from the core settings classes (``config.core_default``), which
live in light modules (``core/rig/settings.py``, ``core/aero/settings.py``) so that importing the
config, which every command does, does not load the numerics (scipy, numba).
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess

import pytest

from flexwing_ros import assembly, config
from flexwing_ros.config import config_from_dict, load_config, to_dict
from flexwing_ros.core.aero import UVLMConfig
from flexwing_ros.core.rig.adxl345 import Adxl345Settings
from flexwing_ros.core.rig.fbg import FbgSettings
from flexwing_ros.core.rig.gust_generator import GustSettings, ServoSettings
from flexwing_ros.core.rig.sdt import SdtSettings

PAIRS = [
    (config.ServoConfig, ServoSettings),
    (config.GustConfig, GustSettings),
    (config.FbgConfig, FbgSettings),
    (config.Adxl345Config, Adxl345Settings),
    (config.AeroConfig, UVLMConfig),
    (config.SdtConfig, SdtSettings),
]
#: shared fields whose defaults differ on purpose, with the reason.
DELIBERATE = {
    ("FbgConfig", "faces"): "'flap' is the config's spelling of the core's 'flap+' (an alias)",
}


def _default(f: dataclasses.Field) -> object:
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()  # type: ignore[misc]


@pytest.mark.parametrize(("section", "settings"), PAIRS, ids=[s.__name__ for s, _ in PAIRS])
def test_a_config_section_and_its_core_settings_share_their_defaults(section, settings):
    core = {f.name: f for f in dataclasses.fields(settings)}
    differ = []
    for f in dataclasses.fields(section):
        if f.name not in core or (section.__name__, f.name) in DELIBERATE:
            continue
        mine, theirs = _default(f), _default(core[f.name])
        if dataclasses.is_dataclass(mine):  # a nested section: compared on its own line of PAIRS
            continue
        if mine != theirs:
            differ.append(f"{section.__name__}.{f.name}: {mine!r} against {settings.__name__}.{f.name}: {theirs!r}")
    assert differ == []


def test_the_servo_bandwidth_is_the_configs():
    assert ServoSettings().bandwidth_hz == config.ServoConfig().bandwidth_hz == 12.0


def _cfg(**gust):
    data = to_dict(load_config(config.DEFAULT_CONFIG))
    data["gust"].update(gust)
    return config_from_dict(data)


def test_every_gust_setting_of_the_config_reaches_the_core():
    cfg = _cfg(blade_pivot=0.3, finite_span=False, ramp_cycles=2.0, model="theodorsen",
               servo={"bandwidth_hz": 9.0, "backlash_deg": 0.5})
    s = assembly.gust_settings(cfg)
    for f in dataclasses.fields(config.GustConfig):
        if f.name not in ("servo", "samples"):
            assert getattr(s, f.name) == getattr(cfg.gust, f.name), f.name
    for f in dataclasses.fields(config.ServoConfig):
        assert getattr(s.servo, f.name) == getattr(cfg.gust.servo, f.name), f.name


def test_the_gust_model_is_a_config_setting():
    """gust.model picks the blade model of the gust amplitude (theodorsen: about 12 % higher)."""
    vortex = assembly.gust_amplitude(_cfg(model="vortex"), 14.0, 4.0)
    theodorsen = assembly.gust_amplitude(_cfg(model="theodorsen"), 14.0, 4.0)
    assert vortex > 0 and theodorsen > 0
    assert not math.isclose(vortex, theodorsen, rel_tol=1e-3)  # two different models, not round-off
    assert load_config(config.DEFAULT_CONFIG).gust.model == GustSettings().model == "vortex"


#: what the config must not load: the numerics of the core (seconds of import, against a fraction
#: of a second for the config, which every command imports)
HEAVY = ("numba", "scipy")


def _loaded_by(module: str, python: str) -> list[str]:
    code = f"import sys, {module}\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    env = {k: v for k, v in os.environ.items() if k != "FLEXWING_NO_NUMBA"}  # numba loads when it may
    out = subprocess.run([python, "-c", code], check=True, capture_output=True, text=True, env=env).stdout
    return out.split()


def test_the_config_takes_its_defaults_from_the_core_without_loading_the_numerics(python):
    assert _loaded_by("flexwing_ros.config", python) == []


def test_the_numerics_guard_sees_a_heavy_core_module(python):
    """The guard above can fail: the solver (what the config must not import) loads both."""
    assert _loaded_by("flexwing_ros.core.aero.solver", python) == list(HEAVY)
