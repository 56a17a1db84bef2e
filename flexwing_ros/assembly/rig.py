"""Config -> core objects for the test rig (gust generator, FBG, ADXL345, SDT).

The nodes and the CLI analyses both build their instruments here, so a config means the same rig
everywhere. Each core settings object is built from the fields it shares with its config section
(:func:`flexwing_ros.assembly.fields.shared_fields`), and the two agree on every default
(``test/test_config_defaults.py``).
"""

from __future__ import annotations

import math

import numpy as np

from flexwing_ros.assembly.fields import shared_fields
from flexwing_ros.assembly.structure import root_rotation
from flexwing_ros.config import Config, tunnel_speed
from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Settings
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings, ServoSettings, gust_coefficient
from flexwing_ros.core.rig.sdt import SdtSettings, ShapeSensing
from flexwing_ros.errors import ConfigError, UsageError


def leading_edge_y(cfg: Config) -> float:
    """y in B of the wing's leading edge (the elastic axis is at y = 0)."""
    return -cfg.wing.elastic_axis * cfg.wing.chord


def gust_settings(cfg: Config) -> GustSettings:
    """The gust generator of ``cfg.gust`` (kind none when the config has no gust section)."""
    g = cfg.gust
    if g is None:
        return GustSettings(kind="none", reference_y=leading_edge_y(cfg))
    values = shared_fields(g, GustSettings)
    values.update(
        samples=tuple((float(row[0]), float(row[1])) for row in g.samples),
        servo=ServoSettings(**shared_fields(g.servo, ServoSettings)),
        start_time=cfg.tunnel.settle_time if cfg.tunnel is not None else 0.0,
        reference_y=leading_edge_y(cfg),
        profile_extent=1.5 * cfg.wing.chord,
    )
    return GustSettings(**values)


def gust_generator(cfg: Config) -> GustGenerator:
    """The gust generator at the config's initial tunnel speed."""
    speed = tunnel_speed(cfg.tunnel, 0.0) if cfg.tunnel is not None else 0.0
    try:
        return GustGenerator(gust_settings(cfg), speed)
    except ValueError as exc:
        raise ConfigError(str(exc), "gust") from None


def gust_amplitude(cfg: Config, speed: float, frequency_hz: float) -> float:
    """Gust velocity amplitude at the wing, m/s: ``A_g a_m`` (the paper's section 3.4).

    ``A_g`` is ``gust.coefficient`` (m/s per rad) when given, else the rig's blade model
    (:func:`flexwing_ros.core.rig.gust_generator.gust_coefficient` with ``gust.model``).

    Raises:
        UsageError: no gust section of kind sinusoidal.
    """
    g = cfg.gust
    if g is None or g.kind != "sinusoidal":
        raise UsageError("the gust analysis needs a `gust` section of kind sinusoidal")
    a_m = math.radians(g.blade_amplitude_deg)
    if g.coefficient is not None:
        return float(g.coefficient) * a_m
    A = gust_coefficient(speed, frequency_hz, distance=g.distance, chord=g.blade_chord, separation=g.blade_spacing,
                         pivot=g.blade_pivot, blade_span=g.blade_span, finite_span=g.finite_span, model=g.model)
    return abs(A) * a_m


def fbg_settings(cfg: Config) -> FbgSettings:
    """The FBG array of ``cfg.sensors.fbg`` on the config's spar; seeded from ``run.seed``."""
    if cfg.sensors is None or cfg.sensors.fbg is None:
        raise ConfigError("this command needs FBG gratings (sensors.fbg)", "sensors.fbg")
    f = cfg.sensors.fbg
    return FbgSettings(**shared_fields(f, FbgSettings), thickness=cfg.wing.spar.thickness,
                       width=cfg.wing.spar.width, seed=_stream_seed(cfg.run.seed, 1))


def fbg_interrogator(cfg: Config) -> FbgInterrogator:
    """The FBG interrogator of the config."""
    try:
        return FbgInterrogator(fbg_settings(cfg), cfg.wing.span)
    except ValueError as exc:
        raise ConfigError(str(exc), "sensors.fbg") from None


def adxl345_settings(cfg: Config) -> Adxl345Settings:
    """The accelerometer of ``cfg.sensors.adxl345``; seeded from ``run.seed``."""
    if cfg.sensors is None or cfg.sensors.adxl345 is None:
        raise ConfigError("this command needs the accelerometer (sensors.adxl345)", "sensors.adxl345")
    return Adxl345Settings(**shared_fields(cfg.sensors.adxl345, Adxl345Settings), seed=_stream_seed(cfg.run.seed, 2))


def adxl345(cfg: Config) -> Adxl345:
    """The ADXL345 of the config."""
    try:
        return Adxl345(adxl345_settings(cfg))
    except ValueError as exc:
        raise ConfigError(str(exc), "sensors.adxl345") from None


def shape_sensing(cfg: Config) -> ShapeSensing:
    """The SDT for the config's grating layout."""
    interrogator = fbg_interrogator(cfg)
    sdt = cfg.sdt
    settings = SdtSettings() if sdt is None else SdtSettings(**shared_fields(sdt, SdtSettings))
    lay = interrogator.layout
    try:
        return ShapeSensing(settings, cfg.wing.span, lay.stations, lay.y_face, lay.z_face,
                            root_rotation=root_rotation(cfg.wing.root_alpha_deg))
    except ValueError as exc:
        raise ConfigError(str(exc), "sdt") from None


def _stream_seed(seed: int, stream: int) -> int:
    """Independent, reproducible seeds per instrument from the one run seed."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


__all__ = [
    "adxl345",
    "adxl345_settings",
    "fbg_interrogator",
    "fbg_settings",
    "gust_amplitude",
    "gust_generator",
    "gust_settings",
    "leading_edge_y",
    "shape_sensing",
]
