"""ADXL345 3-axis digital accelerometer, as its datasheet (Analog Devices, Rev. G) describes it.

What is modelled, per the datasheet:

- ranges +-2, 4, 8, 16 g; full-resolution mode at 3.9 mg/LSB (256 LSB/g) at every range, with
  10, 11, 12, 13 bits; 10-bit mode at 3.9, 7.8, 15.6, 31.2 mg/LSB. Two's-complement counts
  saturate at the ends of the output word (``saturated`` flags per axis).
- output data rates 6.25 .. 3200 Hz (doubling steps; the datasheet's lower rates are accepted too),
  bandwidth ODR/2. The part's internal filter is not a brick wall: a first-order low-pass with its
  corner at ODR/2 stands for it, followed by sampling at the ODR, so content above ODR/2 is only
  mildly attenuated and folds into the band, as it does on the real part.
- noise: white, per axis, given as mg rms at 100 Hz ODR (datasheet Table 1 at 2 g, 10-bit:
  X/Y 0.75 LSB = 2.9 mg, Z 1.1 LSB = 4.3 mg) and scaled with sqrt(ODR / 100 Hz) because the
  noise density is constant; zero-g offset per axis; sensitivity error per axis.
- the specific force the sensor feels comes from the beam kinematics, see
  :func:`specific_force`.

Frames: B wing frame, G local section frame at the mounting station (columns of C_BG are G1, G2,
G3 in B), S sensor frame, ``C_GS`` giving the sensor axes in G (mounting orientation).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flexwing_ros.core import _backend
from flexwing_ros.core.beam import so3
from flexwing_ros.core.beam.kinematics import element_local_numpy
from flexwing_ros.core.rig._rng import IndexedRng, uint32_words, ziggurat_tables
from flexwing_ros.core.rig._rng import seeded_draws as _rng_draws
from flexwing_ros.core.rig.settings import Adxl345Settings

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

G0 = 9.80665  # m/s^2, standard gravity (counts are in units of g)
RANGES_G = (2, 4, 8, 16)
ODRS_HZ = (0.10, 0.20, 0.39, 0.78, 1.56, 3.13, 6.25, 12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0)
FULL_RES_LSB_PER_G = 256.0  # datasheet: 3.9 mg/LSB typical


@dataclass(frozen=True)
class Adxl345State:
    """Explicit state: internal filter output (3,) in m/s^2 (sensor frame), next sample index/time."""

    filtered: FloatArray
    index: int = 0
    next_time: float = 0.0
    last_time: float | None = None


@dataclass(frozen=True)
class Adxl345Sample:
    """One output sample."""

    stamp: float
    index: int
    counts: NDArray[np.int64]  # (3,) two's-complement counts
    accel: FloatArray  # (3,) m/s^2 = counts * scale
    true_specific_force: FloatArray  # (3,) m/s^2, unfiltered input at the sample time
    saturated: NDArray[np.bool_]  # (3,)
    scale: float  # m/s^2 per count
    range_g: int
    odr_hz: float
    full_resolution: bool


def specific_force(
    r_B: FloatArray,
    C_BG: FloatArray,
    a_B: FloatArray,
    omega_B: FloatArray,
    alpha_B: FloatArray,
    offset_G: FloatArray,
    g_B: FloatArray,
    C_GS: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Specific force at a point rigidly offset from a beam point, in the sensor frame.

    ``r = C_BG offset_G``; ``a_P = a + alpha x r + omega x (omega x r)``; ``f_B = a_P - g_B``;
    ``f_S = (C_BG C_GS)^T f_B``. An accelerometer at rest in gravity reads ``-g``.

    Args:
        r_B: (3,) position of the beam point in B, m.
        C_BG: (3, 3) rotation of the local frame at the point.
        a_B: (3,) acceleration of the beam point in B (inertial: B is fixed), m/s^2.
        omega_B, alpha_B: (3,) angular velocity (rad/s) and acceleration (rad/s^2) of G, in B.
        offset_G: (3,) sensor offset from the beam point in G, m.
        g_B: (3,) gravity in B, m/s^2 (the hanging wing: along +X).
        C_GS: (3, 3) sensor axes in G (identity when None).

    Returns:
        (position of the sensor point in B (3,), specific force in S (3,) m/s^2).
    """
    C_BG = np.asarray(C_BG, dtype=float)
    r = C_BG @ np.asarray(offset_G, dtype=float)
    omega = np.asarray(omega_B, dtype=float)
    a_p = np.asarray(a_B, dtype=float) + np.cross(alpha_B, r) + np.cross(omega, np.cross(omega, r))
    f_B = a_p - np.asarray(g_B, dtype=float)
    C_BS = C_BG if C_GS is None else C_BG @ np.asarray(C_GS, dtype=float)
    return np.asarray(r_B, dtype=float) + r, C_BS.T @ f_B


def beam_point(
    s: float, s_nodes: FloatArray, r_B: FloatArray, C_BG: FloatArray, a_B: FloatArray, omega_B: FloatArray, alpha_B: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Kinematics of the beam at arc length s, from nodal values (the sensor's mounting station).

    The rotation is interpolated along the geodesic between the bracketing nodes,
    ``C = C_i exp(w log(C_i^T C_{i+1}))``, exact inside a constant-curvature element; positions,
    accelerations and angular rates are interpolated linearly (error O(h^2 kappa / 8) for the
    position inside a curved element of length h; place the sensor at a node and use
    ``offset_G`` for exactness).

    Args:
        s: arc length of the point, m. s_nodes: (N+1,) nodal arc lengths, m.
        r_B, a_B, omega_B, alpha_B: (N+1, 3) nodal position, acceleration, angular velocity and
            angular acceleration in B. C_BG: (N+1, 3, 3) nodal rotations.

    Returns:
        (r (3,), C_BG (3, 3), a (3,), omega (3,), alpha (3,)) at s.
    """
    s_nodes = np.asarray(s_nodes, dtype=float)
    if not s_nodes[0] <= s <= s_nodes[-1]:
        raise ValueError("`s` must lie on the beam")
    i = int(np.clip(np.searchsorted(s_nodes, s, side="right") - 1, 0, s_nodes.size - 2))
    w = (s - s_nodes[i]) / (s_nodes[i + 1] - s_nodes[i])

    def lerp(x: FloatArray) -> FloatArray:
        x = np.asarray(x, dtype=float)
        return (1.0 - w) * x[i] + w * x[i + 1]

    C = np.asarray(C_BG, dtype=float)
    C_s = C[i] @ so3.expm(w * so3.rotation_vector(C[i].T @ C[i + 1]))
    return lerp(r_B), C_s, lerp(a_B), lerp(omega_B), lerp(alpha_B)


class StationForce:
    """Specific force at the sensor from a beam state's nodal kinematics, no beam recursion.

    A BeamState carries the nodes' positions, rotations, velocities and accelerations; the
    sensor sits at distance ``sigma`` past node ``element`` inside a constant-strain element, so
    its kinematics are the exact helix from that node (the beam's own element-local motion and
    composition, :func:`~flexwing_ros.core.beam.kinematics.element_local`), then
    :func:`specific_force`. The station, the element's initial curvature and the mounting are
    fixed at construction; :meth:`__call__` is one compiled kernel (``reference=True``: numpy).

    Args:
        element, sigma: the element holding the sensor and its distance past the element's start node, m.
        k0: (3,) initial curvature of that element, 1/m.
        offset_G, g_B, C_GS: as in :func:`specific_force`.
    """

    def __init__(self, element: int, sigma: float, k0: FloatArray, offset_G: FloatArray, g_B: FloatArray,
                 C_GS: FloatArray, reference: bool = False) -> None:
        self.element = int(element)
        self.sigma = np.array([float(sigma)])
        self.k0 = np.ascontiguousarray(np.asarray(k0, dtype=float).reshape(1, 3))
        self.offset_G = np.ascontiguousarray(offset_G, dtype=float)
        self.g_B = np.ascontiguousarray(g_B, dtype=float)
        self.C_GS = np.ascontiguousarray(C_GS, dtype=float)
        self.reference = reference or not _backend.HAVE_NUMBA
        self._f = np.empty(3)

    def __call__(self, strains: FloatArray, rates: FloatArray, accels: FloatArray, positions: FloatArray,
                 quaternions: FloatArray, angular_velocities: FloatArray, accelerations: FloatArray,
                 angular_accelerations: FloatArray) -> FloatArray:
        """(3,) specific force in S, m/s^2, from the flat arrays of a BeamState (6N strains and
        their rates and accelerations, 3(N+1) nodal vectors, 4(N+1) quaternions [x, y, z, w])."""
        if self.reference:
            return self.reference_force(strains, rates, accels, positions, quaternions, angular_velocities,
                                        accelerations, angular_accelerations)
        arrays = (strains, rates, accels, positions, quaternions, angular_velocities, accelerations, angular_accelerations)
        if not all(type(a) is np.ndarray and a.dtype == np.float64 for a in arrays):
            # e.g. rclpy's array.array fields: the kernel takes float64 arrays
            arrays = tuple(np.asarray(a, dtype=np.float64) for a in arrays)
        f = np.empty(3)
        _station_force_nb(self.element, self.sigma, self.k0, *arrays, self.offset_G, self.g_B, self.C_GS, f)
        return f

    def reference_force(self, strains: FloatArray, rates: FloatArray, accels: FloatArray, positions: FloatArray,
                        quaternions: FloatArray, angular_velocities: FloatArray, accelerations: FloatArray,
                        angular_accelerations: FloatArray) -> FloatArray:
        """:meth:`__call__` in numpy (the reference of the kernel)."""
        e = self.element
        s6, n3, n4 = slice(6 * e, 6 * e + 6), slice(3 * e, 3 * e + 3), slice(4 * e, 4 * e + 4)
        loc = element_local_numpy(np.asarray(strains, float)[s6][None], self.k0, self.sigma,
                                  np.asarray(rates, float)[s6][None], np.asarray(accels, float)[s6][None])
        C0 = so3.quaternion_to_matrix(np.asarray(quaternions, float)[n4])
        w0 = np.asarray(angular_velocities, float)[n3]
        al0 = np.asarray(angular_accelerations, float)[n3]
        r = C0 @ loc.p[0]
        cw, cpd = C0 @ loc.w[0], C0 @ loc.pd[0]
        alk = al0 + np.cross(w0, cw) + C0 @ loc.wd[0]
        ak = (np.asarray(accelerations, float)[n3] + np.cross(al0, r) + np.cross(w0, np.cross(w0, r))
              + 2.0 * np.cross(w0, cpd) + C0 @ loc.pdd[0])
        _, f_S = specific_force(np.asarray(positions, float)[n3] + r, C0 @ loc.E[0], ak, w0 + cw, alk,
                                self.offset_G, self.g_B, self.C_GS)
        return f_S


if _backend.HAVE_NUMBA:
    from flexwing_ros.core.beam import _kernels as _beam_kernels

    @_backend.njit(cache=True, nogil=True)
    def _station_force_nb(e, sigma, k0, strains, rates, accels, positions, quats, angvel, acc, angacc,  # type: ignore[no-untyped-def]
                          offset_G, g_B, C_GS, f_S):
        # the element's local motion (the beam's kernel), composed with its start node's state
        eps = strains[6 * e:6 * e + 6].reshape(1, 6)
        epsd = rates[6 * e:6 * e + 6].reshape(1, 6)
        epsdd = accels[6 * e:6 * e + 6].reshape(1, 6)
        E = np.empty((1, 3, 3))
        p, w, pd, wd, pdd = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3))
        jac = np.empty((0, 3, 6))
        _beam_kernels.element_local_kernel(eps, k0, sigma, epsd, epsdd, 2, False, E, p, jac, jac, w, pd, wd, pdd)
        # C0 from the quaternion [x, y, z, w] (normalized first), as so3.quaternion_to_matrix
        qx, qy, qz, qw = quats[4 * e], quats[4 * e + 1], quats[4 * e + 2], quats[4 * e + 3]
        nq = np.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        x, y, z, ww = qx / nq, qy / nq, qz / nq, qw / nq
        C0 = np.empty((1, 3, 3))
        C0[0, 0, 0], C0[0, 0, 1], C0[0, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * ww), 2 * (x * z + y * ww)
        C0[0, 1, 0], C0[0, 1, 1], C0[0, 1, 2] = 2 * (x * y + z * ww), 1 - 2 * (x * x + z * z), 2 * (y * z - x * ww)
        C0[0, 2, 0], C0[0, 2, 1], C0[0, 2, 2] = 2 * (x * z - y * ww), 2 * (y * z + x * ww), 1 - 2 * (x * x + y * y)
        R0 = positions[3 * e:3 * e + 3].reshape(1, 3)
        w0 = angvel[3 * e:3 * e + 3].reshape(1, 3)
        v0 = np.zeros((1, 3))  # velocities do not enter the specific force
        al0 = angacc[3 * e:3 * e + 3].reshape(1, 3)
        a0 = acc[3 * e:3 * e + 3].reshape(1, 3)
        Ck, Rk = np.empty((1, 3, 3)), np.empty((1, 3))
        wk, vk, alk, ak = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3))
        _beam_kernels.combine_kernel(C0, R0, w0, v0, al0, a0, E, p, w, pd, wd, pdd, 2, Ck, Rk, wk, vk, alk, ak)
        # specific force: a + alpha x r + omega x (omega x r) - g at r = C offset, in S
        r = np.empty(3)
        for i in range(3):
            r[i] = Ck[0, i, 0] * offset_G[0] + Ck[0, i, 1] * offset_G[1] + Ck[0, i, 2] * offset_G[2]
        om, al = wk[0], alk[0]
        wr0 = om[1] * r[2] - om[2] * r[1]
        wr1 = om[2] * r[0] - om[0] * r[2]
        wr2 = om[0] * r[1] - om[1] * r[0]
        fB = np.empty(3)
        fB[0] = ak[0, 0] + (al[1] * r[2] - al[2] * r[1]) + (om[1] * wr2 - om[2] * wr1) - g_B[0]
        fB[1] = ak[0, 1] + (al[2] * r[0] - al[0] * r[2]) + (om[2] * wr0 - om[0] * wr2) - g_B[1]
        fB[2] = ak[0, 2] + (al[0] * r[1] - al[1] * r[0]) + (om[0] * wr1 - om[1] * wr0) - g_B[2]
        for j in range(3):  # f_S = (C C_GS)^T f_B
            acc_j = 0.0
            for i in range(3):
                cij = Ck[0, i, 0] * C_GS[0, j] + Ck[0, i, 1] * C_GS[1, j] + Ck[0, i, 2] * C_GS[2, j]
                acc_j += cij * fB[i]
            f_S[j] = acc_j
    @_backend.njit(cache=True, nogil=True)
    def _quantize_nb(gain, f, offset, noise, draw, scale, lo, hi, counts, saturated, accel):  # type: ignore[no-untyped-def]
        # Adxl345.convert_reference's operations in its order (np.rint: np.round's half-to-even)
        for i in range(3):
            raw = np.rint((gain[i] * f[i] + offset[i] + noise[i] * draw[i]) / scale)
            saturated[i] = raw < lo or raw > hi
            c = min(max(raw, lo), hi)
            counts[i] = np.int64(c)
            accel[i] = counts[i] * scale

    @_backend.njit(cache=True, nogil=True)
    def _stream_nb(t, e, sigma, k0, strains, rates, accels, positions, quats, angvel, acc, angacc,  # type: ignore[no-untyped-def]
                   offset_G, g_B, C_GS, s, filt, f0, corner, period, anti_alias, gain, offset, noise, scale, lo, hi,
                   entropy, words, pcg, ki, wi, fi, r, inv_r, stamps, indices, counts, accel, saturated):
        # Adxl345Stream.feed: the station's specific force, then the node's sampling of it (the
        # force interpolated to each ODR instant, the filter, the draws, the quantization) with
        # Adxl345.step's operations in its order; s = [started, t0, last_time, next_time, index]
        f = np.empty(3)
        _station_force_nb(e, sigma, k0, strains, rates, accels, positions, quats, angvel, acc, angacc,
                          offset_G, g_B, C_GS, f)
        if s[0] == 0.0:  # the first state: filter settled at it, the first sample now
            s[0], s[1], s[2], s[3], s[4] = 1.0, t, t, t, 0.0
            for i in range(3):
                filt[i] = f[i]
                f0[i] = f[i]
        t0 = s[1]
        x, y, draw, no_uniform = np.empty(3), np.empty(3), np.empty(3), np.empty(0)
        n = 0
        final = False
        while True:
            if not final and s[3] <= t + 1e-12:  # the next ODR instant, inside this state step
                tk = s[3]
                w = 0.0 if t <= t0 else (tk - t0) / (t - t0)
                for i in range(3):
                    x[i] = f0[i] + w * (f[i] - f0[i])
            else:  # then the filter up to the state's time
                final = True
                tk = t
                for i in range(3):
                    x[i] = f[i]
            if anti_alias:
                c = 1.0 - np.exp(-corner * (tk - s[2]))
                for i in range(3):
                    y[i] = filt[i] + c * (x[i] - filt[i])
            else:
                for i in range(3):
                    y[i] = x[i]
            if tk >= s[3] - 1e-9 * period:  # a sample is due
                entropy[entropy.shape[0] - 1] = np.uint64(s[4])
                _rng_draws(entropy, words, pcg, ki, wi, fi, r, inv_r, draw, no_uniform)
                _quantize_nb(gain, y, offset, noise, draw, scale, lo, hi, counts[n], saturated[n], accel[n])
                stamps[n] = tk
                indices[n] = s[4]
                n += 1
                k = np.floor((tk - s[3]) / period + 1e-9) + 1.0
                s[4] += 1.0
                s[3] = s[3] + k * period
            s[2] = tk
            for i in range(3):
                filt[i] = y[i]
            if final:
                break
        s[1] = t
        for i in range(3):
            f0[i] = f[i]
        return n
else:  # pragma: no cover
    _station_force_nb = None
    _quantize_nb = None
    _stream_nb = None


def mount_rotation(rpy_deg: tuple[float, float, float]) -> FloatArray:
    """``C_GS = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed X-Y-Z axes), columns the sensor axes in G."""
    r, p, y = np.radians(np.asarray(rpy_deg, dtype=float))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ Ry @ Rx


def lsb_per_g(range_g: int, full_resolution: bool) -> float:
    """Sensitivity, LSB/g: 256 in full resolution; 10-bit mode 512/range_g (datasheet Table 1)."""
    return FULL_RES_LSB_PER_G if full_resolution else 1024.0 / (2.0 * range_g)


def count_limits(range_g: int, full_resolution: bool) -> tuple[int, int]:
    """Smallest and largest output count (two's complement of the output word)."""
    bits = {2: 10, 4: 11, 8: 12, 16: 13}[range_g] if full_resolution else 10
    return -(2 ** (bits - 1)), 2 ** (bits - 1) - 1


class Adxl345:
    """The accelerometer: ``step(state, t, f_S) -> (state, Adxl345Sample | None)``.

    The caller feeds the specific force in the sensor frame at its own (finer) time steps; the
    internal low-pass runs on that stream and an output sample is taken every 1/ODR.
    """

    def __init__(self, settings: Adxl345Settings, reference: bool = False) -> None:
        if settings.range_g not in RANGES_G:
            raise ValueError(f"`range_g` must be one of {RANGES_G}, got {settings.range_g}")
        if not any(abs(settings.odr_hz - o) < 1e-9 for o in ODRS_HZ):
            raise ValueError(f"`odr_hz` must be one of the datasheet rates {ODRS_HZ}, got {settings.odr_hz}")
        if not 0.0 <= settings.station <= 1.0:
            raise ValueError("`station` must be a span fraction in [0, 1]")
        if len(settings.mount_rpy_deg) != 3 or len(settings.offset_G) != 3:
            raise ValueError("`mount_rpy_deg` and `offset_G` need 3 values")
        self.settings = settings
        self.C_GS = mount_rotation(settings.mount_rpy_deg)
        #: (3,) proof-mass offset from the elastic axis in G, m: the ``offset_G`` of specific_force.
        self.offset_G = np.asarray(settings.offset_G, dtype=float) + np.array([0.0, settings.chord_offset, 0.0])
        self.period = 1.0 / settings.odr_hz
        self.scale = G0 / lsb_per_g(settings.range_g, settings.full_resolution)  # m/s^2 per count
        self.limits = count_limits(settings.range_g, settings.full_resolution)
        # Constant noise density: sigma grows with sqrt(bandwidth) = sqrt(odr / 100 Hz).
        self.noise = 1e-3 * G0 * np.asarray(settings.noise_mg, dtype=float) * np.sqrt(settings.odr_hz / 100.0)
        self.offset = 1e-3 * G0 * np.asarray(settings.offset_mg, dtype=float)
        self.gain = 1.0 + np.asarray(settings.sensitivity_error, dtype=float)
        self.corner = 2.0 * np.pi * 0.5 * settings.odr_hz  # rad/s, -3 dB at ODR/2
        #: numpy reference of every step (a fresh default_rng per sample) instead of the kernels
        self.reference = reference or not _backend.HAVE_NUMBA
        self._rng = IndexedRng(settings.seed, numpy=reference)

    def initial_state(self, t0: float = 0.0, f0_S: FloatArray | None = None) -> Adxl345State:
        """State whose first sample is at t0; the filter starts settled at ``f0_S`` at t0, or (None)
        settled at whatever the first ``step`` feeds it (a sensor powered up in steady state)."""
        if f0_S is None:
            return Adxl345State(filtered=np.zeros(3), index=0, next_time=t0, last_time=None)
        return Adxl345State(filtered=np.asarray(f0_S, dtype=float).copy(), index=0, next_time=t0, last_time=t0)

    def convert(self, index: int, t: float, f_filtered: FloatArray, f_true: FloatArray) -> Adxl345Sample:
        """Quantize one filtered specific force (m/s^2, S) into counts, with noise from ``default_rng([seed, index])``."""
        if self.reference:
            return self.convert_reference(index, t, f_filtered, f_true)
        draw = self._rng(index).standard_normal(3)
        counts = np.empty(3, dtype=np.int64)
        saturated = np.empty(3, dtype=np.bool_)
        accel = np.empty(3)
        lo, hi = self.limits
        _quantize_nb(self.gain, np.asarray(f_filtered, dtype=float), self.offset, self.noise, draw, self.scale,
                     float(lo), float(hi), counts, saturated, accel)
        return Adxl345Sample(
            stamp=t, index=index, counts=counts, accel=accel, true_specific_force=np.array(f_true, dtype=float),
            saturated=saturated, scale=self.scale, range_g=self.settings.range_g, odr_hz=self.settings.odr_hz,
            full_resolution=self.settings.full_resolution,
        )

    def convert_reference(self, index: int, t: float, f_filtered: FloatArray, f_true: FloatArray) -> Adxl345Sample:
        """:meth:`convert` in numpy with a fresh ``default_rng([seed, index])`` (the reference)."""
        rng = np.random.default_rng([self.settings.seed, index])
        value = self.gain * f_filtered + self.offset + self.noise * rng.standard_normal(3)
        raw = np.round(value / self.scale)
        lo, hi = self.limits
        saturated = (raw < lo) | (raw > hi)
        counts = np.clip(raw, lo, hi).astype(np.int64)
        return Adxl345Sample(
            stamp=t,
            index=index,
            counts=counts,
            accel=counts * self.scale,
            true_specific_force=np.asarray(f_true, dtype=float).copy(),
            saturated=saturated,
            scale=self.scale,
            range_g=self.settings.range_g,
            odr_hz=self.settings.odr_hz,
            full_resolution=self.settings.full_resolution,
        )

    def step(self, state: Adxl345State, t: float, f_S: FloatArray) -> tuple[Adxl345State, Adxl345Sample | None]:
        """Advance the internal filter to ``t`` with input ``f_S`` (3,) m/s^2 and sample if due."""
        f_S = np.asarray(f_S, dtype=float)
        if not self.settings.anti_alias:
            y = f_S.copy()
        elif state.last_time is None:
            y = f_S.copy()
        else:
            # Exact discretization of dy/dt = wc (x - y) for x held over the step.
            h = t - state.last_time
            y = state.filtered + (1.0 - np.exp(-self.corner * h)) * (f_S - state.filtered)
        sample = None
        index, next_time = state.index, state.next_time
        if t >= next_time - 1e-9 * self.period:
            sample = self.convert(index, t, y, f_S)
            k = np.floor((t - next_time) / self.period + 1e-9) + 1.0
            index, next_time = index + 1, next_time + k * self.period
        return Adxl345State(filtered=y, index=index, next_time=next_time, last_time=t), sample


class Adxl345Stream:
    """The sensor sampling a stream of structural states: ``feed`` takes one state's arrays and
    gives every sample it produces, in one compiled call.

    What a caller of :meth:`StationForce.__call__` and :meth:`Adxl345.step` does per state (the
    ADXL345 node's reference): the specific force at the station, interpolated linearly from
    the previous state to each ODR instant inside the step, the filter run on that stream and up
    to the state's time, a sample (draws of ``default_rng([seed, index])``, quantization) at each
    instant due; the first state settles the filter and is sampled. Same numbers as that path
    (test/rig/test_node_fast_paths.py holds the published bytes equal).

    Args:
        sensor: the accelerometer (its settings, scale and limits). station: the mounting.
    """

    def __init__(self, sensor: Adxl345, station: StationForce) -> None:
        self.sensor, self.station = sensor, station
        self._tables = ziggurat_tables() if (_stream_nb is not None and not sensor.reference) else None
        #: True when :meth:`feed` runs (numba and its tables); else use the two objects.
        self.available = self._tables is not None and not station.reference
        self._s = np.zeros(5)  # started, previous state's time, filter time, next sample time, index
        self._filtered, self._f0 = np.zeros(3), np.zeros(3)
        self._entropy = np.array(uint32_words(int(sensor.settings.seed)) + [0], dtype=np.uint64)
        self._words, self._pcg = np.empty(4, dtype=np.uint64), np.empty(4, dtype=np.uint64)
        self._rate = float(sensor.settings.odr_hz)
        lo, hi = sensor.limits
        self._limits = float(lo), float(hi)

    def state(self) -> tuple[Adxl345State, tuple[float, FloatArray]] | None:
        """(sensor state, (previous time, previous specific force)) as the step path holds them,
        or None before the first state."""
        s = self._s
        if s[0] == 0.0:
            return None
        return (Adxl345State(filtered=self._filtered.copy(), index=int(s[4]), next_time=float(s[3]),
                             last_time=float(s[2])), (float(s[1]), self._f0.copy()))

    def feed(self, t: float, *arrays: FloatArray) -> tuple[int, FloatArray, FloatArray, NDArray[np.int64],
                                                           FloatArray, NDArray[np.bool_]] | None:
        """The samples of the state at ``t`` (s) whose flat BeamState arrays are ``arrays`` (as
        :meth:`StationForce.__call__` takes them).

        Returns:
            (n, stamps (K,), indices (K,), counts (K, 3), accel (K, 3) m/s^2, saturated (K, 3)):
            the first n rows are the samples, fresh arrays; None when the sample indices would
            pass 2^32 - 1 (the step path draws those) or :attr:`available` is False.
        """
        s, tab, sen, sta = self._s, self._tables, self.sensor, self.station
        if tab is None:
            return None
        cap = 3 if s[0] == 0.0 else int(max(t - s[3], 0.0) * self._rate) + 3
        if s[4] + cap > 0xFFFFFFFF:
            return None
        if not all(type(a) is np.ndarray and a.dtype == np.float64 for a in arrays):
            arrays = tuple(np.asarray(a, dtype=np.float64) for a in arrays)  # e.g. rclpy's array.array
        stamps, indices = np.empty(cap), np.empty(cap)
        counts, accel, saturated = np.empty((cap, 3), dtype=np.int64), np.empty((cap, 3)), np.empty((cap, 3), dtype=np.bool_)
        n = _stream_nb(float(t), sta.element, sta.sigma, sta.k0, *arrays, sta.offset_G, sta.g_B, sta.C_GS, s,
                       self._filtered, self._f0, sen.corner, sen.period, bool(sen.settings.anti_alias), sen.gain,
                       sen.offset, sen.noise, sen.scale, self._limits[0], self._limits[1], self._entropy, self._words,
                       self._pcg, tab[0], tab[1], tab[2], tab[3], tab[4], stamps, indices, counts, accel, saturated)
        return n, stamps, indices, counts, accel, saturated


__all__ = [
    "G0",
    "Adxl345Stream",
    "ODRS_HZ",
    "RANGES_G",
    "Adxl345",
    "Adxl345Sample",
    "Adxl345Settings",
    "Adxl345State",
    "beam_point",
    "count_limits",
    "lsb_per_g",
    "mount_rotation",
    "specific_force",
]
