"""Converters between core objects and messages, one per message, used by every node.

Kept in one place so that a field means the same thing in every node; ``test/nodes/test_convert.py``
round-trips each of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from flexwing_ros import msgs
from flexwing_ros.core.beam import _kernels
from flexwing_ros.msgs import T_LOADS, T_STATE


def quaternions(rotations: np.ndarray) -> np.ndarray:
    """(K, 4) unit quaternions [x, y, z, w] of (K, 3, 3) rotation matrices.

    scipy's ``Rotation.from_matrix(...).as_quat()`` (the same branch per matrix, so the same sign;
    equal to round-off, test/nodes/test_convert.py) in a few vectorized operations: scipy's costs
    ~100 us a call in array-API dispatch, once per step for /wing/state. A matrix that is not
    orthogonal to 1e-12 (which scipy first projects with an SVD) goes to scipy.
    """
    C = np.asarray(rotations, dtype=float)
    if _kernels.AVAILABLE and C.ndim == 3 and C.shape[0]:
        out = np.empty((C.shape[0], 4))
        if _kernels.quaternions_kernel(np.ascontiguousarray(C), out):
            return out
    return quaternions_numpy(C)


def quaternions_numpy(rotations: np.ndarray) -> np.ndarray:
    """The numpy reference of :func:`quaternions` (the compiled kernel is held equal to it)."""
    C = np.asarray(rotations, dtype=float)
    off = C @ C.transpose(0, 2, 1) - _EYE  # scipy's own test: within 1e-12 of orthogonal (stricter here)
    if C.shape[0] == 0 or np.abs(off).max() > 1e-12 or np.linalg.det(C).min() <= 0:
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(C).as_quat()
    diag = C[:, _AXES, _AXES]
    trace = diag.sum(axis=1)
    choice = np.argmax(np.column_stack((diag, trace)), axis=1)
    # branch 3 (the trace largest: every small rotation) for all rows, then the others
    q = np.empty((C.shape[0], 4))
    q[:, 0] = C[:, 2, 1] - C[:, 1, 2]
    q[:, 1] = C[:, 0, 2] - C[:, 2, 0]
    q[:, 2] = C[:, 1, 0] - C[:, 0, 1]
    q[:, 3] = 1.0 + trace
    for row in np.flatnonzero(choice != 3):  # rotations past ~90 deg: rare, row by row as scipy
        i = int(choice[row])
        j, k = (i + 1) % 3, (i + 2) % 3
        m = C[row]
        q[row, i] = 1.0 - trace[row] + 2.0 * m[i, i]
        q[row, j] = m[j, i] + m[i, j]
        q[row, k] = m[k, i] + m[i, k]
        q[row, 3] = m[k, j] - m[j, k]
    q /= np.sqrt(np.einsum("ki,ki->k", q, q))[:, None]
    return q


_EYE = np.eye(3)
_AXES = np.arange(3)


def beam_state_msg(beam: Any, state: Any, step: int, *, iterations: int = 0, residual: float = 0.0,
                   kinematics: Any = None, strains: Any = None, energies: Any = None) -> Any:
    """flexwing_msgs/BeamState (the truth) of a core :class:`~flexwing_ros.core.beam.BeamState`.

    What the caller has already for the state, from the step that reached it (StepResult), is
    used as is: ``kinematics`` (its nodal kinematics), ``strains`` ((3, N, 6) full strains, rates,
    accelerations) and ``energies`` ((kinetic, strain), J); the rest is computed from the state."""
    kin = beam.kinematics(state.q, state.qd, state.qdd) if kinematics is None else kinematics
    quat = quaternions(kin.rotations)  # [x, y, z, w], the ROS order
    if strains is None:
        strains = (beam.full_strains(state.q), beam.full_strains(state.qd), beam.full_strains(state.qdd))
    if energies is None:
        energies = (beam.kinetic_energy(state.q, state.qd), beam.strain_energy(state.q))
    arrays = (strains[0], strains[1], strains[2], kin.positions, quat, kin.velocities, kin.angular_velocities,
              kin.accelerations, kin.angular_accelerations)
    nd, f8 = np.ndarray, np.float64
    if all(type(a) is nd and a.dtype == f8 and a.flags.c_contiguous for a in arrays):
        # what the builder makes of them (flat float64 views), built directly
        a = [x.reshape(-1) for x in arrays]
        ns = round(state.t * 1e9)  # msgs.header's rounding
        return _STATE_CLS(
            header=_HEADER(_TIME(ns // 1_000_000_000, ns % 1_000_000_000), "wing"), step=int(step),
            num_elements=int(beam.n_elements), span=_span(beam), strains=a[0], strain_rates=a[1],
            strain_accelerations=a[2], positions=a[3], orientations=a[4], velocities=a[5], angular_velocities=a[6],
            accelerations=a[7], angular_accelerations=a[8], kinetic_energy=float(energies[0]),
            strain_energy=float(energies[1]), newton_iterations=int(iterations), residual=float(residual),
        )
    return beam_state_msg_reference(beam, state, step, iterations=iterations, residual=residual, kinematics=kin,
                                    strains=strains, energies=energies)


def beam_state_msg_reference(beam: Any, state: Any, step: int, *, iterations: int = 0, residual: float = 0.0,
                             kinematics: Any = None, strains: Any = None, energies: Any = None) -> Any:
    """:func:`beam_state_msg` through ``msgs.builder`` (its conversions of every field), the
    message the direct construction is held equal to (test/nodes/test_convert.py)."""
    kin = beam.kinematics(state.q, state.qd, state.qdd) if kinematics is None else kinematics
    quat = quaternions(kin.rotations)
    if strains is None:
        strains = (beam.full_strains(state.q), beam.full_strains(state.qd), beam.full_strains(state.qdd))
    if energies is None:
        energies = (beam.kinetic_energy(state.q, state.qd), beam.strain_energy(state.q))
    return _STATE(
        header=msgs.header(state.t, "wing"), step=step, num_elements=beam.n_elements,
        span=_span(beam), strains=strains[0], strain_rates=strains[1], strain_accelerations=strains[2],
        positions=kin.positions, orientations=quat, velocities=kin.velocities,
        angular_velocities=kin.angular_velocities, accelerations=kin.accelerations,
        angular_accelerations=kin.angular_accelerations,
        kinetic_energy=energies[0], strain_energy=energies[1],
        newton_iterations=iterations, residual=residual,
    )


def _span(beam: Any) -> float:
    """The beam's length, memoized on it (a sum over the elements, once per message otherwise)."""
    span = beam.__dict__.get("_span_m")
    if span is None:
        span = beam.__dict__["_span_m"] = float(beam.sections.length)
    return span


def rotation_matrices(quat: Any) -> np.ndarray:
    """(K, 3, 3) rotation matrices of flat unit quaternions [x, y, z, w] (4K,), the inverse of
    :func:`quaternions` to round-off (normalized first)."""
    q = np.ascontiguousarray(np.asarray(quat, dtype=float).reshape(-1, 4))
    if _kernels.AVAILABLE:
        out = np.empty((q.shape[0], 3, 3))
        _kernels.rotations_kernel(q, out)
        return out
    return rotation_matrices_numpy(q)


def rotation_matrices_numpy(quat: Any) -> np.ndarray:
    """The numpy reference of :func:`rotation_matrices`."""
    q = np.asarray(quat, dtype=float).reshape(-1, 4)
    q = q / np.sqrt(np.einsum("ki,ki->k", q, q))[:, None]
    x, y, z, w = q.T
    out = np.empty((q.shape[0], 3, 3))
    out[:, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[:, 0, 1] = 2.0 * (x * y - z * w)
    out[:, 0, 2] = 2.0 * (x * z + y * w)
    out[:, 1, 0] = 2.0 * (x * y + z * w)
    out[:, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[:, 1, 2] = 2.0 * (y * z - x * w)
    out[:, 2, 0] = 2.0 * (x * z - y * w)
    out[:, 2, 1] = 2.0 * (y * z + x * w)
    out[:, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def wing_kinematics_of(msg: Any) -> Any:
    """The nodal kinematics a BeamState message carries (positions, C_BG, velocities, angular
    velocities, frame B) as the aerodynamics' :class:`WingKinematics`: what the structure computed
    for the state, so a reader need not run the beam recursion again."""
    global _WingKinematics
    if _WingKinematics is None:  # imported on first use (convert is imported before the core is needed)
        from flexwing_ros.core.aeroelastic.coupling import WingKinematics as _WingKinematics
    stamp = msg.header.stamp
    pos, quat, vel, om = msg.positions, msg.orientations, msg.velocities, msg.angular_velocities
    if _kernels.AVAILABLE and type(quat) is np.ndarray and quat.dtype == np.float64 and quat.flags.c_contiguous:
        rot = np.empty((quat.size // 4, 3, 3))
        _kernels.rotations_kernel(quat.reshape(-1, 4), rot)  # rotation_matrices, without its conversions
    else:
        rot = rotation_matrices(quat)
    return _WingKinematics(
        (int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)) / 1e9,  # msgs.stamp_seconds
        np.asarray(pos, dtype=float).reshape(-1, 3), rot, np.asarray(vel, dtype=float).reshape(-1, 3),
        np.asarray(om, dtype=float).reshape(-1, 3),
    )


_WingKinematics: Any = None


def beam_state_of(beam: Any, msg: Any) -> Any:
    """The core BeamState carried by a BeamState message (rigid strains dropped)."""
    from flexwing_ros.core.beam import BeamState

    n = int(msg.num_elements)

    def dofs(values: Any) -> np.ndarray:
        arr = np.asarray(values, dtype=float)
        return beam.dofs_from_strains(arr.reshape(n, 6)) if arr.size else np.zeros(beam.n_dof)

    return BeamState(q=dofs(msg.strains), qd=dofs(msg.strain_rates), qdd=dofs(msg.strain_accelerations),
                     t=msgs.stamp_seconds(msg.header.stamp))


def aero_loads_msg(loads: Any, step: int, gust_velocity: float = 0.0) -> Any:
    """flexwing_msgs/AeroLoads of core aerodynamic loads (nodal forces and moments in B)."""
    res = loads.result
    if res is None:
        spanwise, drag, cdi, cm = _EMPTY, 0.0, 0.0, 0.0
    else:
        spanwise = getattr(res, "spanwise_cl", _EMPTY)
        drag = float(getattr(res, "induced_drag", 0.0) or 0.0)
        cdi = float(getattr(res, "CDi", 0.0) or 0.0)
        cm = float(getattr(res, "CM", 0.0) or 0.0)
    f, m = loads.forces, loads.moments
    if (type(f) is np.ndarray and type(m) is np.ndarray and type(spanwise) is np.ndarray and f.dtype == np.float64
            and m.dtype == np.float64 and spanwise.dtype == np.float64 and f.flags.c_contiguous
            and m.flags.c_contiguous and spanwise.ndim == 1 and spanwise.flags.c_contiguous):
        # what the builder makes of these (flat float64 views), built directly
        ns = round(loads.t * 1e9)  # msgs.header's rounding
        return _LOADS_CLS(
            header=_HEADER(_TIME(ns // 1_000_000_000, ns % 1_000_000_000), "wing"), step=int(step),
            node_forces=f.reshape(-1), node_moments=m.reshape(-1), spanwise_cl=spanwise, lift=float(loads.lift),
            induced_drag=drag, cl=float(loads.CL), cdi=cdi, cm=cm, gust_velocity=float(gust_velocity),
        )
    return _LOADS(
        header=msgs.header(loads.t, "wing"), step=step, node_forces=loads.forces, node_moments=loads.moments,
        spanwise_cl=spanwise, lift=loads.lift, induced_drag=drag, cl=loads.CL, cdi=cdi, cm=cm,
        gust_velocity=gust_velocity,
    )


_EMPTY = np.zeros(0)
_LOADS = msgs.builder(T_LOADS)
_LOADS_CLS = msgs.msg_class(T_LOADS)
_HEADER, _TIME = msgs.msg_class("std_msgs/msg/Header"), msgs.msg_class("builtin_interfaces/msg/Time")
_STATE = msgs.builder(T_STATE)
_STATE_CLS = msgs.msg_class(T_STATE)


def aero_loads_of(msg: Any, rotations: np.ndarray) -> Any:
    """Core AeroLoads from a message; ``rotations`` (N+1, 3, 3) are the nodes' C_BG at the solve."""
    global _AeroLoads
    if _AeroLoads is None:  # imported on first use, as the kinematics
        from flexwing_ros.core.aeroelastic.coupling import AeroLoads as _AeroLoads
    stamp = msg.header.stamp
    forces = np.asarray(msg.node_forces, dtype=float).reshape(-1, 3)
    moments = np.asarray(msg.node_moments, dtype=float).reshape(-1, 3)
    return _AeroLoads((int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)) / 1e9,  # msgs.stamp_seconds
                      forces, moments, rotations, float(msg.lift), float(msg.cl), forces.sum(axis=0))


_AeroLoads: Any = None


class ProfileGust:
    """A gust field callable from one /gust/field message: w(y) interpolated in its profile."""

    def __init__(self, msg: Any) -> None:
        y, w, d = msg.profile_y, msg.profile_w, msg.direction
        nd = np.ndarray
        if not (type(y) is nd and type(w) is nd and type(d) is nd and y.dtype == w.dtype == d.dtype == np.float64):
            y, w, d = np.asarray(y, dtype=float), np.asarray(w, dtype=float), np.asarray(d, dtype=float)
        self.y, self.w, self.direction = y, w, d
        self.active = y.size > 0 and bool(w.any())  # any non-zero sample (the method: cheaper than np.any)

    def __call__(self, points: np.ndarray, t: float) -> np.ndarray:
        w = np.interp(points[:, 1], self.y, self.w) if self.y.size else np.zeros(points.shape[0])
        return np.multiply.outer(w, self.direction)
