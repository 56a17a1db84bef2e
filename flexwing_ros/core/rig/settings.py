"""The settings of the rig's instruments: plain dataclasses, the one place their defaults live.

:class:`ServoSettings` and :class:`GustSettings` (gust generator), :class:`FbgSettings` (FBG
interrogator), :class:`Adxl345Settings` (accelerometer) and :class:`SdtSettings` (shape sensing).
The models that use them (:mod:`.gust_generator`, :mod:`.fbg`, :mod:`.adxl345`, :mod:`.sdt`) import
them from here and re-export them. This module imports nothing but the standard library, so the
config (:mod:`flexwing_ros.config`) can take its defaults from these classes without loading the
numerics (scipy, numba): ``test/test_config_defaults.py`` checks the import stays light.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class ServoSettings:
    """Servo + linkage (config key ``gust.servo``).

    Attributes:
        bandwidth_hz: natural frequency of the second-order position loop, Hz.
        damping_ratio: damping ratio of the position loop, -.
        rate_limit_deg_s: largest blade rate, deg/s.
        travel_deg: blade travel limit, +-deg (paper: 7).
        linkage_gain: blade angle per servo angle, -.
        backlash_deg: total free play of the linkage, deg (0 = none).
    """

    bandwidth_hz: float = 12.0
    damping_ratio: float = 0.7
    rate_limit_deg_s: float = 400.0
    travel_deg: float = 7.0
    linkage_gain: float = 1.0
    backlash_deg: float = 0.0


@dataclass(frozen=True)
class GustSettings:
    """Gust generator (config key ``gust``). Lengths m, speeds m/s.

    Attributes:
        kind: ``sinusoidal`` (the blades), ``one_minus_cosine``, ``sampled`` or ``none``.
        frequency_hz: blade oscillation frequency f, Hz.
        blade_amplitude_deg: a_m, deg (commanded).
        coefficient: calibrated |A_g| in m/s per rad of blade angle, or None to use the model.
        distance: blade pivots to the wing's leading edge, m (paper: 2.0).
        blade_chord, blade_span, blade_spacing: blade chord, span and lateral spacing, m (paper: 0.3, 2.0, 0.6).
        blade_pivot: blade pivot, chord fraction from the leading edge.
        model: ``vortex`` (2-D discrete-vortex simulation of both blades, interference included;
            computed once per speed and frequency, about 0.3 s) or ``theodorsen`` (the closed form,
            one blade doubled, interference neglected: about 12 % high at the paper's spacing).
        finite_span: apply the lifting-line factor AR/(AR+2).
        start_time: the command (or the 1-cos gust) starts at this time, s (config: tunnel.settle_time).
        ramp_cycles: the command amplitude ramps up over this many cycles (0 = a step).
        amplitude: 1-cos peak velocity, m/s.
        length: 1-cos gust length, m (its duration is length / U).
        samples: a sampled gust at the leading edge, ((t s, w m/s), ...) (linear interpolation, 0 outside).
        reference_y: y in B of the wing's leading edge (the field's reference point), m.
        profile_extent: stream-wise length downstream of the reference over which ``field_at``
            must work (the history kept covers it), m.
        servo: servo and linkage.
    """

    kind: str = "sinusoidal"
    frequency_hz: float = 2.0
    blade_amplitude_deg: float = 5.0
    coefficient: float | None = None
    distance: float = 2.0
    blade_chord: float = 0.3
    blade_span: float = 2.0
    blade_spacing: float = 0.6
    blade_pivot: float = 0.25
    model: str = "vortex"
    finite_span: bool = True
    start_time: float = 0.0
    ramp_cycles: float = 0.0
    amplitude: float = 0.5
    length: float = 1.0
    samples: tuple[tuple[float, float], ...] = ()
    reference_y: float = -0.05
    profile_extent: float = 0.5
    servo: ServoSettings = field(default_factory=ServoSettings)


@dataclass(frozen=True)
class FbgSettings:
    """Configuration of the FBG array and its interrogator (config key ``sensors.fbg``).

    Attributes:
        stations: grating centres, fraction of span (0 root .. 1 tip). Paper: 0.1, 0.3, 0.5, 0.7, 0.9.
        faces: faces carrying a grating at every station: any of ``flap+``, ``flap-``, ``edge+``,
            ``edge-`` (``flap`` = ``flap+``, ``edge`` = ``edge+``). One grating per (station, face).
        rate_hz: interrogator scan rate, Hz.
        thickness: spar thickness h, m (flap faces at z = +-h/2). Paper section 3.1: 1.5 mm.
        width: spar width b, m (edge faces at y = +-b/2). Paper section 3.1: 35 mm.
        grating_length: gauge length of one grating, m; strain is averaged over it.
        photoelastic: effective photo-elastic constant p_e, -.
        thermal_sensitivity: xi_T in Eq. (2), 1/K (6.7e-6 thermo-optic + 0.78 * 12e-6 steel).
        temperature_offset: actual minus reference temperature, K (interrogator assumes 0).
        reference_temperature_c: the temperature the interrogator's compensation assumes, degC.
        noise_pm: standard deviation of the wavelength noise per scan, pm.
        resolution_pm: wavelength quantization step, pm (0 = none).
        dropout_probability: probability that a grating's peak is lost in a scan.
        strain_range: largest |strain| the layout must accommodate without spectra overlapping, -.
        spectral_width_nm: full width of a grating's reflection peak, nm.
        strain_field: ``linear`` (the default: the element strains taken as samples at element
            midpoints and interpolated linearly, as the real spar's strain is continuous; it
            removes the O(h dkappa/ds) bias of a grating sitting off an element centre: an 8 %
            tip bias through the SDT on an 8-element wing, 1.9 % with ``linear``) or ``element``
            (a grating reads the constant strain of the element under it, gauge-averaged across
            element edges).
        channels: fibres (interrogator channels); gratings are dealt round-robin over them and
            each fibre has the whole C-band.
        nominal_wavelengths_nm: lambda_0 per grating, nm; empty = evenly spaced across the C-band
            on each channel.
        seed: noise seed.
    """

    stations: tuple[float, ...] = (0.1, 0.3, 0.5, 0.7, 0.9)
    faces: tuple[str, ...] = ("flap+",)
    rate_hz: float = 500.0
    thickness: float = 1.5e-3
    width: float = 35e-3
    grating_length: float = 10e-3
    photoelastic: float = 0.22
    thermal_sensitivity: float = 6.7e-6 + 0.78 * 12e-6
    temperature_offset: float = 0.0
    reference_temperature_c: float = 20.0
    noise_pm: float = 1.0
    resolution_pm: float = 1.0
    dropout_probability: float = 0.0
    strain_range: float = 2000e-6
    spectral_width_nm: float = 0.3
    strain_field: str = "linear"
    channels: int = 1
    nominal_wavelengths_nm: tuple[float, ...] = ()
    seed: int = 0


@dataclass(frozen=True)
class Adxl345Settings:
    """Configuration of the accelerometer (config key ``sensors.adxl345``).

    Attributes:
        station: mounting station, fraction of span (paper: about two thirds).
        range_g: full scale, one of 2, 4, 8, 16 g.
        odr_hz: output data rate, Hz (6.25 .. 3200; bandwidth odr/2).
        full_resolution: True for 3.9 mg/LSB at every range, False for 10-bit mode.
        chord_offset: sensor offset along +G2 (chordwise) from the elastic axis, m.
        mount_rpy_deg: sensor axes relative to G as roll, pitch, yaw about fixed X-Y-Z axes,
            deg: ``C_GS = Rz(yaw) Ry(pitch) Rx(roll)``; zeros = X_S spanwise, Y_S chordwise, Z_S out of plane.
        offset_G: any further offset of the proof mass in G, m (added to chord_offset along G2).
        noise_mg: rms noise per axis at 100 Hz ODR, mg.
        offset_mg: zero-g offset per axis, mg.
        sensitivity_error: relative scale-factor error per axis, -.
        anti_alias: model the internal low-pass at ODR/2 (False = ideal sampling, pure aliasing).
        seed: noise seed.
    """

    station: float = 0.667
    range_g: int = 4
    odr_hz: float = 400.0
    full_resolution: bool = True
    chord_offset: float = 0.0
    mount_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_G: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise_mg: tuple[float, float, float] = (2.9, 2.9, 4.3)
    offset_mg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sensitivity_error: tuple[float, float, float] = (0.0, 0.0, 0.0)
    anti_alias: bool = True
    seed: int = 0


@dataclass(frozen=True)
class SdtSettings:
    """Configuration of the shape reconstruction (config key ``sdt``).

    Attributes:
        method: ``curvature`` (cubic curvature spline, exact nonlinear integration),
            ``curvature_linear`` (piecewise-linear curvature, exact nonlinear integration) or
            ``ko`` (Ko's linear displacement transfer functions).
        output_stations: an int n (n stations evenly spaced from span/n to the tip) or a tuple of
            span fractions where the shape is reported.
        tip_moment_free: add a zero-curvature knot at the tip (free end).
        segments: constant-curvature segments of the nonlinear integration (a circle is exact at
            any number; 200 puts the discretization error below 1e-6 of the deflection).
    """

    method: str = "curvature"
    output_stations: int | tuple[float, ...] = 20
    tip_moment_free: bool = True
    segments: int = 200


__all__ = ["Adxl345Settings", "FbgSettings", "GustSettings", "SdtSettings", "ServoSettings"]
