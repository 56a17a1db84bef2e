"""Configuration: the config schema as frozen, documented dataclasses.

A config is YAML 1.2 (the YAML of ROS 2 parameter files: ``1e7`` is a number), read from a
regular file of bounded size and node count (:func:`read_config_text`, :func:`parse_yaml`).
:func:`load_config` reads a file, :func:`config_from_dict` a mapping; both return
a :class:`Config` or raise :class:`~flexwing_ros.errors.ConfigError` whose message names the key
path (``wing.section.EI_flap``) and what was expected. Unknown keys are errors with a did-you-mean;
values are type- and range-checked. Each field's documentation (with its unit) sits beside its
default in ``field(metadata={"doc": ...})``, and :func:`schema_lines` prints them. Size-like keys
have upper limits with their reasons, and :func:`estimate_run` bounds a run's memory and message
rate as a whole, so that a config which passes validation does not exhaust the machine.

SI units throughout; only keys ending ``_deg`` are in degrees.
"""

from __future__ import annotations

import contextvars
import dataclasses
import difflib
import math
import os
import re
import stat
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import yaml

from flexwing_ros.core.aero.settings import UVLMConfig
from flexwing_ros.core.rig.settings import Adxl345Settings, FbgSettings, GustSettings, SdtSettings, ServoSettings
from flexwing_ros.errors import ConfigError
from flexwing_ros.names import DDS_CONTAINERS, TRANSPORTS, TUNNEL_NODES

Check = Callable[[Any], "str | None"]


# --------------------------------------------------------------------------------------------
# Field checks: each returns None when the value is fine, else what was expected. A check may
# carry ``json`` (JSON Schema keywords for the value), ``json_items`` (for each list item) and
# ``limit`` (a bound with its reason, listed by ``flexwing config schema``).


def _meta(check: Check, json: dict[str, Any] | None = None, items: dict[str, Any] | None = None,
          limit: str | None = None) -> Check:
    check.json = json or {}  # type: ignore[attr-defined]
    check.json_items = items or {}  # type: ignore[attr-defined]
    check.limit = limit  # type: ignore[attr-defined]
    return check


def positive(v: Any) -> str | None:
    return None if v > 0 else "a positive number"


def non_negative(v: Any) -> str | None:
    return None if v >= 0 else "a number >= 0"


def fraction(v: Any) -> str | None:
    return None if 0.0 <= v <= 1.0 else "a fraction in [0, 1]"


def open_fraction(v: Any) -> str | None:
    return None if 0.0 < v <= 1.0 else "a fraction in (0, 1]"


def fractions(v: Any) -> str | None:
    return None if all(0.0 <= x <= 1.0 for x in v) else "fractions of span in [0, 1]"


def non_empty(v: Any) -> str | None:
    return None if len(v) > 0 else "a non-empty list"


_meta(positive, {"exclusiveMinimum": 0})
_meta(non_negative, {"minimum": 0})
_meta(fraction, {"minimum": 0, "maximum": 1})
_meta(open_fraction, {"exclusiveMinimum": 0, "maximum": 1})
_meta(fractions, items={"minimum": 0, "maximum": 1})
_meta(non_empty, {"minItems": 1})


def one_of(*choices: Any) -> Check:
    def check(v: Any) -> str | None:
        return None if v in choices else "one of " + ", ".join(repr(c) for c in choices)

    return _meta(check, {"enum": list(choices)})


def items_one_of(*choices: Any) -> Check:
    """The allowed values of a list's items, for the JSON Schema (``items.enum``) and the schema
    text only: the section's ``_validate`` checks them, naming the item (``faces[1]``)."""
    def described(v: Any) -> str | None:
        return None

    return _meta(described, items={"enum": list(choices)})


#: The spar faces an FBG grating can be bonded on, and the names that mean the same face.
_FACES = ("flap", "flap+", "flap-", "edge", "edge+", "edge-")
_FACE_ALIASES = {"flap": "flap+", "edge": "edge+"}


def at_least(lo: float) -> Check:
    def check(v: Any) -> str | None:
        return None if v >= lo else f"a number >= {lo}"

    return _meta(check, {"minimum": lo})


def between(lo: float, hi: float) -> Check:
    def check(v: Any) -> str | None:
        return None if lo <= v <= hi else f"a number in [{lo}, {hi}]"

    return _meta(check, {"minimum": lo, "maximum": hi})


def length(n: int) -> Check:
    def check(v: Any) -> str | None:
        return None if len(v) == n else f"a list of {n} numbers"

    return _meta(check, {"minItems": n, "maxItems": n})


def at_most(hi: float, reason: str) -> Check:
    """An upper bound on a size-like number, with the reason for it (what the solvers or the
    bag can hold)."""

    def check(v: Any) -> str | None:
        return None if v <= hi else f"a number <= {hi:g} ({reason})"

    return _meta(check, {"maximum": hi}, limit=f"at most {hi:g}: {reason}")


def no_less_than(lo: float, reason: str) -> Check:
    """A lower bound with its reason (a step too small to resolve)."""

    def check(v: Any) -> str | None:
        return None if v >= lo else f"a number >= {lo:g} ({reason})"

    return _meta(check, {"minimum": lo}, limit=f"at least {lo:g}: {reason}")


def at_most_items(n: int, reason: str) -> Check:
    """An upper bound on the length of a list, with its reason."""

    def check(v: Any) -> str | None:
        return None if len(v) <= n else f"at most {n} entries ({reason})"

    return _meta(check, {"maxItems": n}, limit=f"at most {n} entries: {reason}")


#: What a config ``name`` may hold: it becomes the bag directory ``bags/<name>-<time>``.
NAME_PATTERN = r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}"
_NAME_RE = re.compile(NAME_PATTERN)


def safe_name(v: Any) -> str | None:
    ok = _NAME_RE.fullmatch(v) is not None
    return None if ok else ("letters, digits, '-', '_' or '.', not starting with '.' or '-', "
                            "at most 100 characters (the name becomes the bag directory)")


_meta(safe_name, {"pattern": f"^{NAME_PATTERN}$", "maxLength": 100},
      limit="letters, digits and -_. (no leading dot or dash), 1 to 100 characters: it becomes the bag directory bags/<name>-<time>")


# Limits of the size-like keys, each with what it protects. The run's total (memory of the main
# arrays, messages and bytes per simulated second) is bounded again by :func:`estimate_run`.
_BEAM = "the structure solver holds about 22 dense n_dof x n_dof float64 arrays (up to 6 DOF per element): 1000 elements of 4 DOF are 2.9 GB"
_UVLM = "the UVLM holds about 23 dense P x P float64 arrays for its P = chordwise x spanwise rings (influence matrix, its LU, segment influences)"
_WAKE = "the fixed wake has wake_length_chords x chord / (speed x dt) rows of rings, all convected and summed every step"
_SCAN = "each FBG scan is a bag message and an SDT reconstruction"
_ROWS = "every row is validated and evaluated by the solvers; a longer table belongs in a data file"
ELEMENTS_MAX = 1000
CHORDWISE_MAX = 64
WAKE_CHORDS_MAX = 1000.0
WAKE_ROWS_MAX = 50_000
FBG_STATIONS_MAX = 1000
FBG_RATE_MAX = 20_000.0
FBG_CHANNELS_MAX = 64
SDT_STATIONS_MAX = 1000
GUST_SAMPLES_MAX = 20_000
SCHEDULE_ROWS_MAX = 10_000
SECTION_ROWS_MAX = 1000
POINT_MASSES_MAX = 1000
DURATION_MAX = 1e6
DT_MIN = 1e-6
STEPS_MAX = 10_000_000
BLAS_THREADS_MAX = 256
PEERS_MAX = 64
VIZ_RATE_MAX = 1000.0
_VIZ = "each frame is a MarkerArray of the whole lifting surface in the bag"


def opt(default: Any, doc: str, *checks: Check, many: bool = False) -> Any:
    """A config field with a default, its documentation and value checks.

    ``many=True`` lets YAML give one mapping where a list of rows is expected (uniform section).
    """
    meta = {"doc": doc, "checks": checks, "many": many}
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples or default_factory for mutable defaults")
    return field(default=default, metadata=meta)


def core_default(settings: type, name: str) -> Any:
    """The default of field ``name`` of the core settings class ``settings``.

    A config field that the core settings share takes its default from there, so the number is
    written once, in the core (the light modules ``core/rig/settings.py`` and
    ``core/aero/settings.py``: importing them loads neither scipy nor numba).
    """
    f = {f.name: f for f in dataclasses.fields(settings)}[name]
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise TypeError(f"{settings.__name__}.{name} has no default")


def req(doc: str, *checks: Check, many: bool = False) -> Any:
    """A required config field."""
    return field(metadata={"doc": doc, "checks": checks, "many": many, "required": True})


# --------------------------------------------------------------------------------------------
# The schema.


@dataclass(frozen=True)
class SectionConfig:
    """Sectional properties of the wing (uniform, or one row of a spanwise table)."""

    EI_flap: float = req("N m^2, bending stiffness about the chord line (deflection along Z; kappa2)", positive)
    EI_chord: float = req("N m^2, in-plane bending stiffness (deflection along Y; kappa3)", positive)
    GJ: float = req("N m^2, torsional stiffness (kappa1)", positive)
    mass: float = req("kg/m, mass per unit span (spar, ribs, film)", positive)
    EA: float | None = opt(None, "N, axial stiffness; null = inextensible (gamma1 not a DOF)", positive)
    GA_chord: float | None = opt(None, "N, chordwise shear stiffness; null = rigid in shear", positive)
    GA_flap: float | None = opt(None, "N, flapwise shear stiffness; null = rigid in shear", positive)
    cg: float | None = opt(None, "chord fraction of the section mass centre from the leading edge; null = on the elastic axis", fraction)
    inertia: float = opt(0.0, "kg m, torsional mass moment of inertia per span about the mass centre", non_negative)
    s: float = opt(0.0, "fraction of span where this row starts (tables only; first row 0)", fraction)


@dataclass(frozen=True)
class SparConfig:
    """The metal spar carrying the stiffness (where the FBG gratings are bonded)."""

    width: float = opt(0.035, "m, spar width (chordwise)", positive)
    thickness: float = opt(0.0015, "m, spar thickness (out of plane)", positive)
    youngs_modulus: float = opt(210e9, "Pa, Young's modulus", positive)
    density: float = opt(7750.0, "kg/m^3, material density", positive)


@dataclass(frozen=True)
class PointMassConfig:
    """A concentrated mass on the spar, e.g. the tip bar."""

    s: float = req("fraction of span of the attachment", fraction)
    mass: float = req("kg", positive)
    chord_offset: float = opt(0.0, "m, offset of its mass centre along +Y (downstream) from the elastic axis")
    span_offset: float = opt(0.0, "m, offset of its mass centre along +X from the attachment")
    inertia: tuple[float, ...] = opt((0.0, 0.0, 0.0), "kg m^2, principal inertias [Ixx, Iyy, Izz] about its mass centre (local frame)", length(3))


@dataclass(frozen=True)
class DampingConfig:
    """Structural damping: a modal ratio for every mode, or Rayleigh coefficients."""

    modal_ratio: float | None = opt(None, "damping ratio applied to every mode (e.g. 0.01)", between(0.0, 1.0))
    rayleigh: tuple[float, ...] | None = opt(None, "[alpha (1/s), beta (s)]: C = alpha M + beta K", length(2))

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        if self.modal_ratio is not None and self.rayleigh is not None:
            raise ConfigError("give modal_ratio or rayleigh, not both", path)
        if self.rayleigh is not None and any(c < 0 for c in self.rayleigh):
            raise ConfigError(f"expected non-negative coefficients, got {_shown(self.rayleigh)}", _at(path, "rayleigh"))


@dataclass(frozen=True)
class WingConfig:
    """The flexible wing: geometry, spar, sections, attached masses."""

    span: float = req("m, spar length root to tip", positive)
    chord: float = req("m, wing chord", positive)
    elements: int = req("number of constant-strain beam elements", at_least(1), at_most(ELEMENTS_MAX, _BEAM))
    section: tuple[SectionConfig, ...] = req("sectional properties: one mapping (uniform) or a list of rows with s", non_empty, at_most_items(SECTION_ROWS_MAX, _ROWS), many=True)
    elastic_axis: float = opt(0.5, "chord fraction of the elastic axis (spar) from the leading edge", fraction)
    spar: SparConfig = opt(SparConfig(), "the spar's geometry and material (for the strain gauges)")
    point_masses: tuple[PointMassConfig, ...] = opt((), "concentrated masses", at_most_items(POINT_MASSES_MAX, _ROWS))
    root_alpha_deg: float = opt(0.0, "deg, root angle of attack (positive raises the leading edge toward +Z)", between(-90.0, 90.0))
    gravity: tuple[float, ...] = opt((0.0, 0.0, 0.0), "m/s^2, gravity in frame B (the tunnel wing hangs along +X)", length(3))
    damping: DampingConfig = opt(DampingConfig(), "structural damping")
    rigid: bool = opt(False, "true: the wing does not deform (aerodynamics-only case)")

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        rows = self.section
        if len(rows) > 1 or rows[0].s != 0.0:
            if rows[0].s != 0.0:
                raise ConfigError("the first section row must start at s: 0", _at(path, "section[0].s"))
            for i in range(1, len(rows)):
                if rows[i].s <= rows[i - 1].s:
                    raise ConfigError("section rows must have strictly increasing s", _at(path, f"section[{i}].s"))


@dataclass(frozen=True)
class AeroConfig:
    """Unsteady vortex lattice settings and the air."""

    density: float = opt(core_default(UVLMConfig, "density"), "kg/m^3, air density", positive)
    chordwise_panels: int = opt(4, "vortex rings along the chord", at_least(1), at_most(CHORDWISE_MAX, _UVLM))
    spanwise_panels: int | None = opt(None, "vortex rings along the span; null = one strip per beam element", at_least(1), at_most(ELEMENTS_MAX, _UVLM))
    wake_length_chords: float = opt(core_default(UVLMConfig, "wake_length_chords"), "length of the fixed wake in chords", positive, at_most(WAKE_CHORDS_MAX, _WAKE))
    mirror_root: bool = opt(core_default(UVLMConfig, "mirror_root"), "add the image wing about the root plane (half model on a wall)")
    core_radius: float = opt(core_default(UVLMConfig, "core_radius"), "vortex core cut-off as a fraction of the chord", non_negative)
    far_wake: str = opt(core_default(UVLMConfig, "far_wake"), "behind the fixed wake's last row: a horseshoe carrying the shed circulation on, or none (it leaves)", one_of("horseshoe", "none"))
    wake_merge_ratio: float = opt(core_default(UVLMConfig, "wake_merge_ratio"), "far-wake rows merged for the velocity evaluation (0 = every row; docs/uvlm.md: < 0.1 % on Theodorsen lift)", between(0.0, 1.0))


@dataclass(frozen=True)
class ScheduleRow:
    """One step of a tunnel speed schedule."""

    t: float = req("s, time the speed takes effect", non_negative)
    speed: float = req("m/s, free-stream speed (the UVLM needs a stream)", positive)


@dataclass(frozen=True)
class TunnelConfig:
    """The tunnel: a constant speed, or a schedule of speeds."""

    speed: float | None = opt(None, "m/s, constant free-stream speed (the UVLM needs a stream)", positive)
    schedule: tuple[ScheduleRow, ...] | None = opt(None, "list of {t, speed} rows, t increasing from 0", at_most_items(SCHEDULE_ROWS_MAX, _ROWS))
    settle_time: float = opt(0.0, "s, time before the gust generator starts (the test phase)", non_negative)

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        if (self.speed is None) == (self.schedule is None):
            raise ConfigError("give exactly one of 'speed' or 'schedule'", path)
        if self.schedule is not None:
            if not self.schedule:
                raise ConfigError("expected a non-empty list of {t, speed} rows", _at(path, "schedule"))
            if self.schedule[0].t != 0.0:
                raise ConfigError("the first schedule row must have t: 0", _at(path, "schedule[0].t"))
            for i in range(1, len(self.schedule)):
                if self.schedule[i].t <= self.schedule[i - 1].t:
                    raise ConfigError("schedule times must increase strictly", _at(path, f"schedule[{i}].t"))


@dataclass(frozen=True)
class ServoConfig:
    """The gust generator's servo and linkage."""

    bandwidth_hz: float = opt(core_default(ServoSettings, "bandwidth_hz"), "Hz, natural frequency of the second-order servo response (first estimate)", positive)
    damping_ratio: float = opt(core_default(ServoSettings, "damping_ratio"), "damping ratio of the servo response", positive)
    rate_limit_deg_s: float = opt(core_default(ServoSettings, "rate_limit_deg_s"), "deg/s, blade rate limit (first estimate)", positive)
    travel_deg: float = opt(core_default(ServoSettings, "travel_deg"), "deg, blade travel limit (+-)", positive)
    linkage_gain: float = opt(core_default(ServoSettings, "linkage_gain"), "blade angle per servo angle of the planar linkage", positive)
    backlash_deg: float = opt(core_default(ServoSettings, "backlash_deg"), "deg, total free play of the linkage", non_negative)


@dataclass(frozen=True)
class GustConfig:
    """The gust generator (two NACA0015 blades) and the gust it sends to the wing."""

    kind: str = opt(core_default(GustSettings, "kind"), "gust shape", one_of("sinusoidal", "one_minus_cosine", "sampled", "none"))
    frequency_hz: float = opt(core_default(GustSettings, "frequency_hz"), "Hz, blade oscillation frequency", positive)
    blade_amplitude_deg: float = opt(core_default(GustSettings, "blade_amplitude_deg"), "deg, blade deflection amplitude a_m", non_negative)
    coefficient: float | None = opt(core_default(GustSettings, "coefficient"), "A_g in w_g = A_g a_m sin(2 pi f t), m/s per rad; null = the rig's blade model", non_negative)
    distance: float = opt(core_default(GustSettings, "distance"), "m, gust generator to wing", positive)
    blade_chord: float = opt(core_default(GustSettings, "blade_chord"), "m, chord of each blade", positive)
    blade_span: float = opt(core_default(GustSettings, "blade_span"), "m, span of each blade", positive)
    blade_spacing: float = opt(core_default(GustSettings, "blade_spacing"), "m, distance between the two blades", positive)
    blade_pivot: float = opt(core_default(GustSettings, "blade_pivot"), "chord fraction of the blade pivot from its leading edge", fraction)
    finite_span: bool = opt(core_default(GustSettings, "finite_span"), "apply the blades' lifting-line factor AR / (AR + 2) in the gust model")
    model: str = opt(core_default(GustSettings, "model"), "the rig's blade model when coefficient is null: vortex (2-D discrete-vortex simulation of both blades, interference included) or theodorsen (closed form, one blade doubled, interference neglected: about 12 % high at the paper's spacing)", one_of("vortex", "theodorsen"))
    ramp_cycles: float = opt(core_default(GustSettings, "ramp_cycles"), "cycles over which the blade amplitude ramps up (0 = a step)", non_negative)
    length: float = opt(core_default(GustSettings, "length"), "m, gust length of a one_minus_cosine gust", positive)
    amplitude: float = opt(core_default(GustSettings, "amplitude"), "m/s, peak of a one_minus_cosine gust", non_negative)
    samples: tuple[tuple[float, ...], ...] = opt(core_default(GustSettings, "samples"), "[[t, w], ...] for a sampled gust (m/s at the wing)", at_most_items(GUST_SAMPLES_MAX, _ROWS))
    servo: ServoConfig = opt(ServoConfig(), "servo model")

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        for i, row in enumerate(self.samples):  # every kind: rows that are not pairs are a mistake, not data
            if len(row) != 2:
                raise ConfigError("expected a [t, w] pair", _at(path, f"samples[{i}]"))
        if self.kind == "sampled":
            if len(self.samples) < 2:
                raise ConfigError("a sampled gust needs at least two [t, w] rows", _at(path, "samples"))
            ts = [row[0] for row in self.samples]
            if any(b <= a for a, b in zip(ts, ts[1:])):
                raise ConfigError("sample times must increase strictly", _at(path, "samples"))


@dataclass(frozen=True)
class FbgConfig:
    """The FBG interrogator and its gratings on the spar."""

    stations: tuple[float, ...] = opt(core_default(FbgSettings, "stations"), "fractions of span of the gratings", non_empty, fractions, at_most_items(FBG_STATIONS_MAX, _SCAN))
    # faces is the one shared field with a default of the config's own (on purpose,
    # test/test_config_defaults.py): "flap" is the config's spelling of the core's "flap+" (the core
    # accepts both)
    faces: tuple[str, ...] = opt(("flap",), "spar faces carrying a grating at every station: flap (= flap+), flap-, edge (= edge+), edge-", non_empty, items_one_of(*_FACES))
    rate_hz: float = opt(core_default(FbgSettings, "rate_hz"), "Hz, interrogator scan rate", positive, at_most(FBG_RATE_MAX, _SCAN + "; interrogators scan at up to a few tens of kHz"))
    noise_pm: float = opt(core_default(FbgSettings, "noise_pm"), "pm, wavelength noise (1 sigma)", non_negative)
    resolution_pm: float = opt(core_default(FbgSettings, "resolution_pm"), "pm, wavelength resolution (quantization step)", non_negative)
    photoelastic: float = opt(core_default(FbgSettings, "photoelastic"), "effective photo-elastic coefficient p_e", between(0.0, 0.99))
    grating_length: float = opt(core_default(FbgSettings, "grating_length"), "m, gauge length of a grating (strain averaged over it)", positive)
    temperature_offset: float = opt(core_default(FbgSettings, "temperature_offset"), "K, actual minus reference temperature (uncompensated thermal shift)")
    strain_range: float = opt(core_default(FbgSettings, "strain_range"), "largest |strain| the wavelength plan must fit without spectra overlapping", positive)
    channels: int = opt(core_default(FbgSettings, "channels"), "interrogator channels (fibres); gratings are dealt round-robin", at_least(1), at_most(FBG_CHANNELS_MAX, "one fibre per channel"))
    strain_field: str = opt(core_default(FbgSettings, "strain_field"), "what a grating reads: strains interpolated linearly between element centres (the continuous spar), or the constant strain of its element", one_of("linear", "element"))
    dropout_probability: float = opt(core_default(FbgSettings, "dropout_probability"), "probability that a grating drops out of a scan", fraction)

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        for i, face in enumerate(self.faces):
            if face not in _FACES:
                raise ConfigError(f"expected one of {', '.join(_FACES)}, got {_describe(face)}", _at(path, f"faces[{i}]"))
        if len({_FACE_ALIASES.get(f, f) for f in self.faces}) != len(self.faces):
            raise ConfigError("faces must not repeat", _at(path, "faces"))
        if len(set(self.stations)) != len(self.stations):
            raise ConfigError("stations must not repeat", _at(path, "stations"))


@dataclass(frozen=True)
class Adxl345Config:
    """The ADXL345 accelerometer on the wing."""

    station: float = opt(core_default(Adxl345Settings, "station"), "fraction of span of the sensor", fraction)
    chord_offset: float = opt(core_default(Adxl345Settings, "chord_offset"), "m, sensor offset along +Y from the elastic axis")
    range_g: int = opt(core_default(Adxl345Settings, "range_g"), "g, full-scale range", one_of(2, 4, 8, 16))
    odr_hz: float = opt(core_default(Adxl345Settings, "odr_hz"), "Hz, output data rate", one_of(6.25, 12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0))
    full_resolution: bool = opt(core_default(Adxl345Settings, "full_resolution"), "true: 3.9 mg/LSB at every range; false: 10-bit")
    noise_mg: tuple[float, ...] = opt(core_default(Adxl345Settings, "noise_mg"), "mg rms noise per axis [X, Y, Z] at 100 Hz ODR (datasheet: 0.75, 0.75, 1.1 LSB)", length(3))
    mount_rpy_deg: tuple[float, ...] = opt(core_default(Adxl345Settings, "mount_rpy_deg"), "deg, sensor axes relative to the section frame G as roll, pitch, yaw (X-Y-Z fixed axes)", length(3))
    offset_mg: tuple[float, ...] = opt(core_default(Adxl345Settings, "offset_mg"), "mg zero-g offset per axis", length(3))


@dataclass(frozen=True)
class SensorsConfig:
    """Instruments on the wing."""

    fbg: FbgConfig | None = opt(FbgConfig(), "FBG interrogator; null = none")
    adxl345: Adxl345Config | None = opt(Adxl345Config(), "accelerometer; null = none")


@dataclass(frozen=True)
class SdtConfig:
    """Strain-displacement transformation."""

    method: str = opt(core_default(SdtSettings, "method"), "reconstruction method: cubic curvature spline with nonlinear integration, its piecewise-linear variant, or Ko's displacement transfer functions", one_of("curvature", "curvature_linear", "ko"))
    output_stations: int = opt(core_default(SdtSettings, "output_stations"), "number of equally spaced output stations root to tip", at_least(2), at_most(SDT_STATIONS_MAX, "every /sdt/shape message (one per FBG scan) carries 8 float64 per station"))


def node_groups(v: Any) -> str | None:
    """Groups of tunnel node names, each name in one group at most."""
    names = [n for group in v for n in group]
    unknown = [n for n in names if n not in TUNNEL_NODES]
    if unknown:
        return f"groups of the tunnel's node names ({', '.join(TUNNEL_NODES)}), not {unknown[0]!r}"
    twice = sorted({n for n in names if names.count(n) > 1})
    return f"each node in one group at most ({twice[0]!r} is in two)" if twice else None


_meta(node_groups, items={"type": "array", "items": {"enum": list(TUNNEL_NODES)}})


@dataclass(frozen=True)
class DdsConfig:
    """The dds transport (Cyclone DDS). Discovery stays on loopback unless ``peers`` are named."""

    domain_id: int | None = opt(None, "DDS domain (ROS_DOMAIN_ID); null = derived per run so parallel runs do not cross-talk", between(0, 232))
    peers: tuple[str, ...] = opt((), "addresses of other hosts to discover (unicast); empty = loopback only", at_most_items(PEERS_MAX, "each peer is polled by discovery"))
    interface: str | None = opt(None, "network interface (name or address) to use with peers")
    node_timeout: float = opt(30.0, "s of wall time a node may stay busy on one step (since its last report) before the run fails, naming it", positive)
    containers: tuple[tuple[str, ...], ...] = opt(DDS_CONTAINERS, "groups of nodes composed in one process each (a ROS 2 component container: same names, topics and bag); a node in no group runs alone; [] = a process per node. Default: the coupled loop in one process, the instruments and the view in another (docs/transports.md)", node_groups)


#: how a paced run waits between steps (run.pacing)
PACINGS = ("spin", "sleep")

#: what state a tunnel run starts from (run.initial_state)
INITIAL_STATES = ("equilibrium", "undeformed")


@dataclass(frozen=True)
class RunConfig:
    """How a run is executed."""

    duration: float = opt(10.0, "s, simulated time", positive, at_most(DURATION_MAX, "11.6 simulated days; the run is also bounded to %d steps" % STEPS_MAX))
    dt: float = opt(0.002, "s, coupled time step", positive, no_less_than(DT_MIN, "bag stamps are integer nanoseconds"))
    seed: int = opt(0, "seed of every random number stream (sensor noise, dropouts)", non_negative)
    initial_state: str = opt("equilibrium", "what the run starts from at t = 0: equilibrium = the static aeroelastic equilibrium at the starting speed, gravity included (the wing at rest in its steady state, the wake holding the steady solution; without aero, the static sag under gravity), undeformed = the undeformed wing at rest with an empty wake, the flow and gravity applied at t = 0 (an impulsive start: no air load at t = 0, then the UVLM's response from rest; the wing swings to its equilibrium, shifted a little by the fixed wake, which stays behind the undeformed wing: docs/graph.md)", one_of(*INITIAL_STATES))
    transport: str = opt("inproc", "node transport", one_of(*TRANSPORTS))
    realtime_factor: float = opt(0.0, "pace the run at this real-time factor; 0 = as fast as possible", non_negative)
    pacing: str = opt("spin", "how a paced run (realtime_factor > 0) waits for each step's due time: spin = poll the clock (holds one core; the processor stays warm, so steps stay on time), sleep = sleep until 0.2 ms before it (frees the core; a woken processor runs the next step up to 2x slower, and steps with a 3-D frame can fall late: docs/graph.md)", one_of(*PACINGS))
    blas_threads: int = opt(1, "BLAS/OpenMP threads per solver process (1: small dense solves thrash with more on a shared machine)", at_least(1), at_most(BLAS_THREADS_MAX, "threads per process"))
    inproc_threads: int | None = opt(None, "threads of the inproc executor: 1, or 2 to run the instruments (FBG, ADXL345, SDT) on a second thread beside the coupled step (the same bag); null = 1 (on the default tunnel test a second thread costs more than it saves: docs/transports.md)", between(1, 2))
    dds: DdsConfig = opt(DdsConfig(), "dds transport settings")


@dataclass(frozen=True)
class VizConfig:
    """The 3-D view of the wing: /tf, /tf_static and /wing/markers, recorded and served live."""

    enabled: bool = opt(True, "publish and record the wing's frames and markers")
    rate_hz: float = opt(30.0, "Hz of simulated time, frames drawn (every round(1 / (rate_hz dt)) steps, at least every step)", positive, at_most(VIZ_RATE_MAX, _VIZ))


def viz_interval(viz: VizConfig, dt: float) -> int:
    """Coupled steps between two drawn frames: round(1 / (rate_hz dt)), at least 1. Frames are
    drawn at steps n with n % interval == 0, on simulated time, so bags stay deterministic."""
    return max(1, int(round(1.0 / (viz.rate_hz * dt))))


@dataclass(frozen=True)
class Config:
    """A whole rig/campaign config."""

    name: str = req("name of the case", safe_name)
    wing: WingConfig = req("the wing")
    aero: AeroConfig | None = opt(None, "aerodynamics; absent = structural-only case")
    tunnel: TunnelConfig | None = opt(None, "tunnel speed")
    gust: GustConfig | None = opt(None, "gust generator")
    sensors: SensorsConfig | None = opt(None, "instruments")
    sdt: SdtConfig | None = opt(None, "shape reconstruction")
    run: RunConfig = opt(RunConfig(), "run settings")
    viz: VizConfig = opt(VizConfig(), "the wing in 3-D (frames and markers)")

    @property
    def structural_only(self) -> bool:
        """True when the config has no aerodynamics."""
        return self.aero is None

    def _validate(self, path: str) -> None:
        """Checks that involve several fields of this section (``path``: where it sits in the file)."""
        wing = self.wing
        if self.run.dt >= self.run.duration:
            raise ConfigError(f"expected dt smaller than run.duration ({self.run.duration} s)", "run.dt")
        steps = self.run.duration / self.run.dt
        if steps > STEPS_MAX:  # before rounding: a huge ratio must not overflow
            raise ConfigError(f"expected at most {STEPS_MAX} steps of run.dt = {self.run.dt} s, got {steps:.3g} steps",
                              "run.duration")
        if abs(steps - round(steps)) > 1e-6 * steps:  # a run is a whole number of coupled steps
            raise ConfigError(f"expected a whole number of run.dt = {self.run.dt} s steps, got {steps:.6g} steps",
                              "run.duration")
        if wing.rigid and self.aero is None:
            raise ConfigError("a rigid wing needs an 'aero' section (aerodynamics-only case)", "wing.rigid")
        spar = wing.spar
        if spar.width > wing.chord:
            raise ConfigError(f"the spar ({spar.width} m wide) does not fit in the chord ({wing.chord} m)", "wing.spar.width")
        if self.aero is not None and self.tunnel is None:
            raise ConfigError("an aerodynamic case needs a 'tunnel' section (speed)", "tunnel")
        _check_estimate(self)


# --------------------------------------------------------------------------------------------
# Loading.

_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _type_name(tp: Any) -> str:
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _type_name(args[0]) + " or null"
    if origin is tuple:
        return "a list"
    return {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(tp, str(tp))


def _convert(value: Any, tp: Any, path: str, many: bool = False) -> Any:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _convert(value, args[0], path, many)
    if value is None:
        raise ConfigError(f"expected {_type_name(tp)}, got null", path)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"expected a mapping, got {_describe(value)}", path)
        return _build(tp, value, path)
    if origin is tuple:
        (item, *_rest) = typing.get_args(tp)
        if many and isinstance(value, Mapping):
            return (_convert(value, item, path),)  # one mapping: errors name the key as written
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"expected a list, got {_describe(value)}", path)
        items, bad = [], False
        for i, v in enumerate(value):  # every item's errors
            try:
                items.append(_convert(v, item, f"{path}[{i}]"))
            except ConfigError as exc:
                _report(exc)
                bad = True
            except _Invalid:
                bad = True
        if bad:
            raise _Invalid
        return tuple(items)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"expected true or false, got {_describe(value)}", path)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"expected an integer, got {_describe(value)}", path)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"expected a number, got {_describe(value)}", path)
        if not math.isfinite(value):
            raise ConfigError(f"expected a finite number, got {value}", path)
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"expected a string, got {_describe(value)}", path)
        return value
    raise TypeError(f"unsupported schema type {tp!r} at {path}")  # a schema bug, not a user error


_SHOWN_CHARS = 60  # a message shows at most this much of a string the user gave
_SHOWN_ITEMS = 10  # and at most this many items of a list


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        if len(value) > _SHOWN_CHARS:
            return f"a string of {len(value)} characters starting {value[:_SHOWN_CHARS]!r}"
        return f"the string {value!r}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return repr(value)


# Every error of a config, not only the first: while config_from_dict validates, each error is
# collected here and validation goes on with the next key; a section with an error is not built
# (_Invalid goes up instead), so no check runs on a value that stands in for a wrong one.
_ERRORS: contextvars.ContextVar[list[ConfigError] | None] = contextvars.ContextVar("config_errors", default=None)


class _Invalid(Exception):
    """A section held an error (already collected)."""


def _report(exc: ConfigError) -> None:
    errors = _ERRORS.get()
    if errors is None:
        raise exc
    errors.append(exc)


def _build(cls: type, data: Mapping[str, Any], path: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    failed = False
    for key in data:
        if key not in fields:
            where = f"{path}.{key}" if path else str(key)
            close = difflib.get_close_matches(str(key), fields, n=1, cutoff=0.6)
            hint = f"; did you mean '{close[0]}'?" if close else f"; expected one of: {', '.join(fields)}"
            _report(ConfigError(f"unknown key{hint}", where))
            failed = True
    hints = _hints(cls)
    values: dict[str, Any] = {}
    for name, f in fields.items():
        where = f"{path}.{name}" if path else name
        try:
            if name not in data:
                if f.metadata.get("required"):
                    raise ConfigError(f"required key missing ({f.metadata['doc']})", where)
                continue
            value = _convert(data[name], hints[name], where, f.metadata.get("many", False))
            if value is not None:
                for check in f.metadata.get("checks", ()):
                    problem = check(value)
                    if problem:
                        raise ConfigError(f"expected {problem}, got {_shown(value)}", where)
        except ConfigError as exc:
            _report(exc)
            failed = True
            continue
        except _Invalid:
            failed = True
            continue
        values[name] = value
    if failed:
        raise _Invalid
    obj = cls(**values)
    _cross_check(obj, path)
    return obj


def _shown(value: Any) -> str:
    if isinstance(value, tuple) and len(value) > _SHOWN_ITEMS:
        return f"a list of {len(value)} entries"
    if isinstance(value, tuple):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return _describe(value)


def _at(path: str, key: str) -> str:
    """The dotted path of ``key`` inside the section at ``path``."""
    return f"{path}.{key}" if path else key


def _cross_check(obj: Any, path: str) -> None:
    """Checks that involve several fields of one section: the section's own ``_validate``."""
    validate = getattr(obj, "_validate", None)
    if validate is not None:
        validate(path)


# --------------------------------------------------------------------------------------------
# What a run needs: memory of the main arrays and the message rate to the bag.

#: Bounds on a run's estimate (:func:`estimate_run`); a config past one is refused.
MEMORY_BOUND = 4e9  # bytes of main arrays, beside the ~0.25 GB of interpreter and libraries per process
MESSAGE_RATE_BOUND = 100_000  # messages per simulated second: every one is serialized, written and indexed
BYTE_RATE_BOUND = 250e6  # bytes per simulated second written to the bag

# Peak resident memory of a 2-step `flexwing run`, less the interpreter's, per dense matrix
# entry (measured): structural-only 256 elements of 4 DOF, +178 MB = 170 B x 1024^2; UVLM 16 x
# 128 rings, +768 MB = 183 B x 2048^2. About 22 float64 arrays of n_dof^2, 23 of P^2.
_BEAM_BYTES_PER_DOF2 = 180
_UVLM_BYTES_PER_PANEL2 = 180
_WAKE_BYTES_PER_RING = 100  # the wake grid, its circulations and their per-step copies
_RECORD_BYTES = 50  # MCAP message record header and chunk index entry, per message
_HEADER = 24  # CDR encapsulation, std_msgs/Header stamp and frame_id


@dataclass(frozen=True)
class RunEstimate:
    """Sizes of a run, from its config alone (``flexwing config check`` prints them).

    Attributes:
        steps: coupled steps (run.duration / run.dt).
        beam_dof: the structure's degrees of freedom.
        panels: vortex rings of the lattice (0 without aero).
        wake_rows: rows of the fixed wake at the lowest tunnel speed (0 without aero).
        memory: bytes of the main arrays, by part ("beam", "uvlm", "wake").
        topics: topic -> (messages per simulated second, bytes per message in the bag).
    """

    steps: int
    beam_dof: int
    panels: int
    wake_rows: int
    memory: dict[str, float]
    topics: dict[str, tuple[float, float]]
    duration: float

    @property
    def memory_bytes(self) -> float:
        return sum(self.memory.values())

    @property
    def messages_per_s(self) -> float:
        return sum(rate for rate, _ in self.topics.values())

    @property
    def bytes_per_s(self) -> float:
        return sum(rate * size for rate, size in self.topics.values())

    def lines(self) -> list[str]:
        """The estimate as comment lines for ``config check``."""
        parts = ", ".join(f"{k} {_bytes(v)}" for k, v in self.memory.items() if v)
        return [
            f"# estimate: {self.steps} steps; beam {self.beam_dof} DOF, {self.panels} vortex rings, {self.wake_rows} wake rows",
            f"# estimate: main arrays {_bytes(self.memory_bytes)} ({parts}; bound {_bytes(MEMORY_BOUND)})",
            f"# estimate: to the bag {self.messages_per_s:,.0f} messages/s and {_bytes(self.bytes_per_s)}/s of simulated time "
            f"(bounds {MESSAGE_RATE_BOUND:,} and {_bytes(BYTE_RATE_BOUND)}/s); about {_bytes(self.bytes_per_s * self.duration)} for the run",
        ]


def _bytes(n: float) -> str:
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _wake_rows(cfg: Config) -> tuple[int, int]:
    """(rows of the fixed wake at the lowest speed, rows its velocity evaluation sees)."""
    aero, tunnel = cfg.aero, cfg.tunnel
    if aero is None or tunnel is None:
        return 0, 0
    speeds = [tunnel.speed] if tunnel.schedule is None else [r.speed for r in tunnel.schedule]
    slowest = min(s for s in speeds if s is not None)
    rows = max(1, math.ceil(aero.wake_length_chords * cfg.wing.chord / (slowest * cfg.run.dt) - 1e-9))
    if rows > WAKE_ROWS_MAX or aero.wake_merge_ratio <= 0.0:
        groups = rows
    else:  # merged groups of max(1, floor(ratio k)) rows (core.aero.solver.merge_starts)
        groups, k = 0, 0
        while k < rows:
            groups += 1
            k += max(1, int(aero.wake_merge_ratio * k))
    far = 1 if aero.far_wake == "horseshoe" else 0
    return rows + far, groups + far


def estimate_run(cfg: Config) -> RunEstimate:
    """Estimate the memory of a run's main arrays and its message rate to the bag."""
    wing, run = cfg.wing, cfg.run
    n = wing.elements
    per_element = max(3 + sum(x is not None for x in (r.EA, r.GA_chord, r.GA_flap)) for r in wing.section)
    dof = n * per_element
    memory = {"beam": float(_BEAM_BYTES_PER_DOF2 * dof**2), "uvlm": 0.0, "wake": 0.0}
    step_rate = 1.0 / run.dt
    topics: dict[str, tuple[float, float]] = {
        "/clock": (step_rate, 12),
        "/wing/state": (step_rate, _HEADER + 84 + 8 * (18 * n + 19 * (n + 1))),
    }
    panels = rows = 0
    if cfg.aero is not None:
        strips = cfg.aero.spanwise_panels or n
        panels = cfg.aero.chordwise_panels * strips
        rows, seen = _wake_rows(cfg)
        memory["uvlm"] = float(_UVLM_BYTES_PER_PANEL2 * panels**2)
        memory["wake"] = float(_WAKE_BYTES_PER_RING * rows * (strips + 1))
        if wing.rigid:  # a held geometry keeps the wake's (3P, rows x strips) influence matrix
            memory["wake"] += 24.0 * panels * seen * strips
        topics["/aero/loads"] = (step_rate, _HEADER + 72 + 8 * (6 * (n + 1) + strips))
        topics["/gust/field"] = (step_rate, _HEADER + 130 + 16 * 13)
        topics["/gust/servo"] = (step_rate, _HEADER + 26)
    if cfg.tunnel is not None:
        changes = 3 + (len(cfg.tunnel.schedule) if cfg.tunnel.schedule else 1)
        topics["/tunnel/condition"] = (changes / run.duration, _HEADER + 56)
    sensors = cfg.sensors
    if sensors is not None and sensors.fbg is not None:
        fbg = sensors.fbg
        gratings = len(fbg.stations) * len(fbg.faces)
        k = cfg.sdt.output_stations if cfg.sdt is not None else SdtConfig().output_stations
        topics["/sensors/fbg"] = (fbg.rate_hz, _HEADER + 40 + 60 * gratings)
        topics["/sdt/shape"] = (fbg.rate_hz, _HEADER + 32 + 64 * k)
        topics["/sdt/tip"] = (fbg.rate_hz, _HEADER + 24)
    if sensors is not None and sensors.adxl345 is not None:
        topics["/sensors/adxl345/raw"] = (sensors.adxl345.odr_hz, _HEADER + 27)
        topics["/sensors/adxl345/imu"] = (sensors.adxl345.odr_hz, _HEADER + 296)
    topics = {t: (rate, size + _RECORD_BYTES) for t, (rate, size) in topics.items()}
    steps = round(run.duration / run.dt)
    return RunEstimate(steps, dof, panels, rows, memory, topics, run.duration)


#: The key that sets the rate of each topic (named when a rate bound is passed).
_RATE_KEY = {"/sensors/fbg": "sensors.fbg.rate_hz", "/sdt/shape": "sensors.fbg.rate_hz", "/sdt/tip": "sensors.fbg.rate_hz",
             "/sensors/adxl345/raw": "sensors.adxl345.odr_hz", "/sensors/adxl345/imu": "sensors.adxl345.odr_hz"}
_MEMORY_KEY = {"beam": "wing.elements", "uvlm": "aero.chordwise_panels", "wake": "aero.wake_length_chords"}


def _check_estimate(cfg: Config) -> None:
    """Refuse a run whose estimate passes a bound, naming the key that drives it."""
    rows, _ = _wake_rows(cfg)
    if rows > WAKE_ROWS_MAX:
        raise ConfigError(f"the fixed wake would have {rows} rows (wake_length_chords x chord / (lowest speed x run.dt)), "
                          f"more than {WAKE_ROWS_MAX}: {_WAKE}", "aero.wake_length_chords")
    est = estimate_run(cfg)
    if est.memory_bytes > MEMORY_BOUND:
        part = max(est.memory, key=lambda k: est.memory[k])
        parts = ", ".join(f"{k} {_bytes(v)}" for k, v in est.memory.items() if v)
        raise ConfigError(f"the run's main arrays would need about {_bytes(est.memory_bytes)} ({parts}), "
                          f"more than the {_bytes(MEMORY_BOUND)} bound", _MEMORY_KEY[part])
    if est.messages_per_s > MESSAGE_RATE_BOUND:
        topic = max(est.topics, key=lambda t: est.topics[t][0])
        raise ConfigError(f"the run would record about {est.messages_per_s:,.0f} messages per simulated second, "
                          f"more than the {MESSAGE_RATE_BOUND:,} bound", _RATE_KEY.get(topic, "run.dt"))
    if est.bytes_per_s > BYTE_RATE_BOUND:
        topic = max(est.topics, key=lambda t: est.topics[t][0] * est.topics[t][1])
        raise ConfigError(f"the run would record about {_bytes(est.bytes_per_s)} per simulated second ({topic} the most), "
                          f"more than the {_bytes(BYTE_RATE_BOUND)} bound", _RATE_KEY.get(topic, "run.dt"))


def config_from_dict(data: Any, source: str = "config") -> Config:
    """Validate a parsed YAML document and build the :class:`Config`.

    Raises:
        ConfigError: naming the key path and what was expected: the first error found, with
            every error found (one a key, in the order of the schema) in its ``errors``.
    """
    if data is None:
        raise ConfigError(f"{source} is empty")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping at the top level, got {_describe(data)}")
    errors: list[ConfigError] = []
    token = _ERRORS.set(errors)
    try:
        return _build(Config, data, "")
    except ConfigError as exc:  # a check of the whole config (no section had an error)
        errors.append(exc)
    except _Invalid:
        pass
    finally:
        _ERRORS.reset(token)
    first = errors[0]
    first.errors = [str(e) for e in errors]  # type: ignore[attr-defined]
    raise first


#: A config file may hold at most this many bytes (a config is a page of YAML; a longer gust
#: record belongs in a bag or a data file).
MAX_FILE_BYTES = 10_000_000
#: A config may expand to at most this many YAML nodes, every alias counted as the nodes it
#: stands for (anchors and aliases stay usable; an alias bomb is refused while it is parsed).
MAX_YAML_NODES = 100_000


class _TooManyNodes(Exception):
    pass


class _TooDeep(Exception):
    pass


# The YAML 1.2 core schema (yaml.org/spec/1.2.2, section 10.3.2): what a plain scalar resolves to.
# Anchored at both ends: PyYAML's resolver matches from the start only.
_INT_12 = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_12 = re.compile(r"^(?:[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN))$")
_BOOL_12 = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL_12 = re.compile(r"^(?:~|null|Null|NULL|)$")

# libyaml's parser when PyYAML has it (fast), else the pure-Python reader, scanner and parser
try:
    from yaml.cyaml import CParser as _CParser
except ImportError:  # PyYAML built without libyaml
    _CParser = None
_PARSER: tuple[type, ...] = ((_CParser,) if _CParser is not None
                             else (yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser))
_MAX_YAML_DEPTH = 100  # the schema is 6 levels deep


class _Loader12(yaml.composer.Composer, *_PARSER, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):  # type: ignore[misc]
    """PyYAML's safe loader resolving plain scalars by the YAML 1.2 core schema (as ROS 2
    parameter files do: ``1e7`` is a float, ``yes`` a string, ``017`` the integer 17), refusing
    a key given twice in one mapping. Its composer counts the nodes with every alias expanded
    (an alias is its anchor's node again, whose size is known) and stops at
    :data:`MAX_YAML_NODES`, before the rest of the text is even parsed."""

    yaml_implicit_resolvers: dict[Any, Any] = {}

    def __init__(self, stream: str) -> None:
        if _CParser is not None:
            _CParser.__init__(self, stream)
        else:
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        self.expanded = 0
        self.depth = 0
        self.sizes: dict[int, int] = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        alias = self.check_event(yaml.AliasEvent)
        before = self.expanded
        self.depth += 1
        if self.depth > _MAX_YAML_DEPTH:
            raise _TooDeep(self.peek_event().start_mark.line + 1)
        node = super().compose_node(parent, index)
        self.depth -= 1
        if alias:
            self.expanded += self.sizes.get(id(node), MAX_YAML_NODES + 1)  # unknown: an alias of its own ancestor
        else:
            self.expanded += 1
            self.sizes[id(node)] = self.expanded - before
        if self.expanded > MAX_YAML_NODES:
            raise _TooManyNodes(node.start_mark.line + 1)
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key, _ in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if key.value in seen:
                        raise yaml.constructor.ConstructorError(
                            "while constructing a mapping", node.start_mark,
                            f"found duplicate key {key.value!r}", key.start_mark)
                    seen[key.value] = key
        return super().construct_mapping(node, deep=deep)


def _construct_int(loader: Any, node: Any) -> int:
    text = loader.construct_scalar(node)
    if _INT_12.fullmatch(text) is None:
        raise yaml.constructor.ConstructorError(None, None, f"expected an integer, found {text!r}", node.start_mark)
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


def _construct_float(loader: Any, node: Any) -> float:
    text = loader.construct_scalar(node)
    if _FLOAT_12.fullmatch(text) is None and _INT_12.fullmatch(text) is None:
        raise yaml.constructor.ConstructorError(None, None, f"expected a number, found {text!r}", node.start_mark)
    lowered = text.lower()
    if lowered.endswith("inf"):
        return -math.inf if text.startswith("-") else math.inf
    if lowered.endswith("nan"):
        return math.nan
    return float(text) if not text.startswith(("0o", "0x")) else float(_construct_int(loader, node))


def _construct_bool(loader: Any, node: Any) -> bool:
    return loader.construct_scalar(node).lower() == "true"


for _tag, _regex, _first in (
    ("tag:yaml.org,2002:bool", _BOOL_12, list("tTfF")),
    ("tag:yaml.org,2002:int", _INT_12, list("-+0123456789")),
    ("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789.")),
    ("tag:yaml.org,2002:null", _NULL_12, ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:merge", re.compile(r"^<<$"), ["<"]),
):
    _Loader12.add_implicit_resolver(_tag, _regex, _first)
_Loader12.add_constructor("tag:yaml.org,2002:int", _construct_int)
_Loader12.add_constructor("tag:yaml.org,2002:float", _construct_float)
_Loader12.add_constructor("tag:yaml.org,2002:bool", _construct_bool)


def parse_yaml(text: str, source: str) -> Any:
    """Parse config text as YAML 1.2 (the YAML of ROS 2 parameter files: ``1e7`` is a number).

    Composition stops at :data:`MAX_YAML_NODES` nodes (aliases counted expanded), before the
    rest is parsed or anything is constructed.

    Raises:
        ConfigError: malformed YAML, a key given twice, or more than :data:`MAX_YAML_NODES` nodes.
    """
    loader = _Loader12(text)
    try:
        return loader.get_single_data()
    except _TooDeep as exc:
        raise ConfigError(f"{source}: nested deeper than {_MAX_YAML_DEPTH} levels at line {exc.args[0]}") from None
    except _TooManyNodes as exc:
        raise ConfigError(f"{source}: more than {MAX_YAML_NODES:,} YAML nodes (aliases counted expanded) by line {exc.args[0]}; "
                          "a config is a page of settings") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).strip().splitlines()[0]
        raise ConfigError(f"{source}: malformed YAML{where}: {problem}") from None
    finally:
        loader.dispose()


def read_config_text(path: str | Path) -> str:
    """The text of a config file: a regular file of at most :data:`MAX_FILE_BYTES`.

    A FIFO, a device (``/dev/zero``) or a directory is refused before it is opened for reading,
    so nothing blocks or reads without end.
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        raise ConfigError(f"cannot read config {path}: {exc}") from None
    if not stat.S_ISREG(info.st_mode):
        kind = ("a directory" if stat.S_ISDIR(info.st_mode) else "a FIFO" if stat.S_ISFIFO(info.st_mode)
                else "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode)
                else "a socket" if stat.S_ISSOCK(info.st_mode) else "not a file")
        raise ConfigError(f"{path}: is {kind}, not a regular file; a config must be a YAML file")
    if info.st_size > MAX_FILE_BYTES:
        raise ConfigError(f"{path}: {info.st_size:,} bytes, more than the {_bytes(MAX_FILE_BYTES)} a config may hold")
    try:
        # O_NONBLOCK: should the path have become a FIFO since the stat, opening it does not wait
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise ConfigError(f"{path}: not a regular file; a config must be a YAML file")
            raw = f.read(MAX_FILE_BYTES + 1)  # a file growing under us (or /proc) stays bounded
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{path}: more than the {_bytes(MAX_FILE_BYTES)} a config may hold")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"cannot read config {path}: {exc}") from None


def load_config(path: str | Path) -> Config:
    """Read and validate a YAML config file.

    Raises:
        ConfigError: unreadable file (not a regular file, too large), malformed YAML, too many
            nodes, or an invalid value (with its key path).
    """
    path = Path(path)
    text = read_config_text(path)
    data = parse_yaml(text, str(path))
    try:
        return config_from_dict(data, source=str(path))
    except ConfigError as exc:
        err = ConfigError(f"{path}: {exc}")
        err.errors = [f"{path}: {e}" for e in getattr(exc, "errors", [str(exc)])]  # type: ignore[attr-defined]
        raise err from None


def to_dict(obj: Any) -> Any:
    """The resolved config as plain data (lists, dicts), for printing and JSON."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_dict(v) for v in obj]
    return obj


def non_default(obj: Any) -> dict[str, Any]:
    """The resolved config's values that differ from the schema's defaults, as plain data: what
    identifies a config however it was written, and unchanged when a later version adds a key
    whose default keeps the old behaviour (a campaign's case ids hash this). A section present
    where its default is absent (``sensors.fbg``, null by default) is kept even when every value
    in it is a default; a list of rows differs or not as a whole."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        default = f.default  # MISSING for a required field
        if dataclasses.is_dataclass(value):
            inner = non_default(value)
            if inner or not dataclasses.is_dataclass(default):  # required, or absent by default
                out[f.name] = inner
        elif default is dataclasses.MISSING or value != default:
            out[f.name] = to_dict(value)
    return out


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper, quoting every string that YAML 1.2 would read as something else
    (``1e7``, ``0o17``): its output reads back the same under YAML 1.1 and 1.2."""


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
    if _12_plain_is_not(value):
        return dumper.represent_scalar("tag:yaml.org,2002:str", value, style="'")
    return dumper.represent_str(value)


def _12_plain_is_not(value: str) -> bool:
    """True when ``value`` written plain would be a number, a boolean or null in YAML 1.2."""
    return any(r.match(value) for r in (_INT_12, _FLOAT_12, _BOOL_12, _NULL_12))


_Dumper.add_representer(str, _represent_str)


def dump_yaml(cfg: Config) -> str:
    """The resolved config as YAML, every default filled in; it reads back the same config."""
    return yaml.dump(to_dict(cfg), Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100)


#: metadata.yaml custom_data key holding the resolved config of a run (replay and compare read it).
CONFIG_KEY = "flexwing_config"


def bag_config(bag: str | Path) -> Config:
    """The resolved config a bag was recorded with (``flexwing run`` keeps it in the bag's metadata)."""
    from flexwing_ros.bag import bag_info
    from flexwing_ros.errors import BagError

    info = bag_info(bag)
    text = info.custom_data.get(CONFIG_KEY)
    if not text:
        raise BagError(f"{bag} was not recorded by flexwing run (no {CONFIG_KEY} in its metadata)")
    return config_from_dict(parse_yaml(text, f"{bag} metadata"), source=f"{bag} metadata")


def schema_lines(cls: type = Config, prefix: str = "") -> list[str]:
    """One line per key of the schema: path, default and documentation."""
    lines = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        tp = hints[f.name]
        sub = _dataclass_in(tp)
        default = "required" if f.metadata.get("required") else f"default {_yaml_value(to_dict(f.default))}"
        limits = [c.limit for c in f.metadata.get("checks", ()) if getattr(c, "limit", None)]
        bound = f" [limit: {'; '.join(limits)}]" if limits else ""
        allowed = [c.json["enum"] for c in f.metadata.get("checks", ()) if "enum" in (getattr(c, "json", None) or {})]
        if allowed:
            bound = f" [one of: {', '.join(_yaml_value(v) for v in allowed[0])}]" + bound
        each = [_items_enum(c.json_items) for c in f.metadata.get("checks", ()) if getattr(c, "json_items", None)]
        each = [e for e in each if e]
        if each:
            bound = f" [items each one of: {', '.join(_yaml_value(v) for v in each[0])}]" + bound
        if sub is not None:
            lines.append(f"{key}: {f.metadata.get('doc', '')}{bound}")
            lines.extend(schema_lines(sub, f"{key}{'[]' if typing.get_origin(_strip_none(tp)) is tuple else ''}."))
        else:
            lines.append(f"{key} ({default}): {f.metadata.get('doc', '')}{bound}")
    return lines


def _items_enum(items: dict[str, Any]) -> list[Any] | None:
    """The allowed values of a list's items (or of its lists' items), from a check's JSON keywords."""
    while items:
        if "enum" in items:
            return list(items["enum"])
        items = items.get("items") or {}
    return None


def _yaml_value(value: Any) -> str:
    """``value`` as it is written in a config (YAML flow style: null, false, [1, 2])."""
    text = yaml.dump(value, Dumper=_Dumper, default_flow_style=True, width=1_000_000)
    return text.removesuffix("\n").removesuffix("\n...").strip()


def run_bound_lines() -> list[str]:
    """The bounds on a whole run and on the config file, for ``flexwing config schema``."""
    return [
        f"config file: a regular file of at most {_bytes(MAX_FILE_BYTES)} and {MAX_YAML_NODES:,} YAML nodes "
        "(every alias counted as the nodes it stands for)",
        f"run.duration / run.dt: at most {STEPS_MAX:,} steps",
        f"fixed wake: at most {WAKE_ROWS_MAX:,} rows (wake_length_chords x chord / (lowest tunnel speed x run.dt))",
        f"main arrays of a run (estimated by config check): at most {_bytes(MEMORY_BOUND)}",
        f"messages to the bag (estimated by config check): at most {MESSAGE_RATE_BOUND:,} and "
        f"{_bytes(BYTE_RATE_BOUND)} per simulated second",
    ]


def json_schema(cls: type = Config) -> dict[str, Any]:
    """The schema as JSON Schema (draft 2020-12), with every limit as minimum/maximum/maxItems."""
    hints = _hints(cls)
    props: dict[str, Any] = {}
    required = []
    for f in dataclasses.fields(cls):
        prop = _json_type(hints[f.name], f.metadata.get("many", False))
        doc = f.metadata.get("doc", "")
        limits = [c.limit for c in f.metadata.get("checks", ()) if getattr(c, "limit", None)]
        prop["description"] = doc + (f" (limit: {'; '.join(limits)})" if limits else "")
        for check in f.metadata.get("checks", ()):
            target = _json_value(prop)
            target.update(getattr(check, "json", {}))
            if getattr(check, "json_items", None):
                target.setdefault("items", {}).update(check.json_items)
        if f.metadata.get("required"):
            required.append(f.name)
        elif f.default is not None and not dataclasses.is_dataclass(f.default):
            prop["default"] = to_dict(f.default)
        props[f.name] = prop
    out: dict[str, Any] = {"type": "object", "description": (cls.__doc__ or "").strip().splitlines()[0],
                           "properties": props, "additionalProperties": False}
    if required:
        out["required"] = required
    if cls is Config:
        out = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "flexwing_ros config", **out}
    return out


def _json_value(prop: dict[str, Any]) -> dict[str, Any]:
    """The non-null branch of a nullable property (where value keywords go)."""
    if "anyOf" in prop:
        return next(p for p in prop["anyOf"] if p.get("type") != "null")
    return prop


def _json_type(tp: Any, many: bool = False) -> dict[str, Any]:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        return {"anyOf": [_json_type(_strip_none(tp), many), {"type": "null"}]}
    if dataclasses.is_dataclass(tp):
        return json_schema(tp)  # type: ignore[arg-type]
    if origin is tuple:
        item = _json_type(typing.get_args(tp)[0])
        array = {"type": "array", "items": item}
        return {"anyOf": [array, item]} if many else array
    return {"type": {float: "number", int: "integer", bool: "boolean", str: "string"}[tp]}


def _strip_none(tp: Any) -> Any:
    if typing.get_origin(tp) in (Union, types.UnionType):
        return next(a for a in typing.get_args(tp) if a is not type(None))
    return tp


def _dataclass_in(tp: Any) -> type | None:
    tp = _strip_none(tp)
    if dataclasses.is_dataclass(tp):
        return tp  # type: ignore[return-value]
    if typing.get_origin(tp) is tuple:
        item = typing.get_args(tp)[0]
        return item if dataclasses.is_dataclass(item) else None
    return None


def section_at(wing: WingConfig, s: float) -> SectionConfig:
    """The section row in force at span fraction ``s`` (piecewise constant table)."""
    row = wing.section[0]
    for candidate in wing.section:
        if candidate.s <= s:
            row = candidate
    return row


def tunnel_speed(tunnel: TunnelConfig, t: float) -> float:
    """The scheduled free-stream speed at time ``t`` (piecewise constant)."""
    if tunnel.schedule is None:
        return float(tunnel.speed)  # type: ignore[arg-type]
    speed = tunnel.schedule[0].speed
    for row in tunnel.schedule:
        if row.t <= t:
            speed = row.speed
    return speed


DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config" / "meng2021.yaml"

__all__ = [
    "CONFIG_KEY",
    "DEFAULT_CONFIG",
    "Adxl345Config",
    "AeroConfig",
    "Config",
    "DampingConfig",
    "DdsConfig",
    "FbgConfig",
    "GustConfig",
    "PointMassConfig",
    "RunConfig",
    "VizConfig",
    "viz_interval",
    "RunEstimate",
    "ScheduleRow",
    "SdtConfig",
    "SectionConfig",
    "SensorsConfig",
    "ServoConfig",
    "SparConfig",
    "TunnelConfig",
    "WingConfig",
    "bag_config",
    "config_from_dict",
    "dump_yaml",
    "estimate_run",
    "json_schema",
    "load_config",
    "parse_yaml",
    "read_config_text",
    "run_bound_lines",
    "schema_lines",
    "section_at",
    "to_dict",
    "tunnel_speed",
]
