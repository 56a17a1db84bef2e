"""Reference shapes for the SDT: the planar elastica of a cantilever under dead vertical loads.

An inextensible Euler-Bernoulli cantilever along X, clamped at s = 0, with a dead tip force Fz
and a dead distributed force q(s) per unit arc length, both along +Z. With the sign convention of
:mod:`flexwing_ros.core.rig.sdt` (``theta`` the rotation about G2, tangent ``(cos theta, 0, -sin theta)``,
``kappa2 = theta'`` = M2 / EI), the bending moment of the loads outboard of s gives

    theta' = kappa,   kappa' = cos(theta) F(s) / EI,   F(s) = Fz + int_s^L q,
    x' = cos(theta),  z' = -sin(theta),   theta(0) = 0, kappa(L) = 0,

solved here by shooting on kappa(0) (Brent's method on the free-end condition) with a tight
Runge-Kutta integration. It is checked against Bisshopp & Drucker (Q. Appl. Math. 3, 1945) in
test/validation/test_sdt_elastica.py.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Elastica:
    """A solved elastica; evaluate with :meth:`at` (arc length, m)."""

    span: float
    ei: float
    solution: object  # scipy OdeSolution over [0, span] of (theta, kappa, x, z)

    def at(self, s: FloatArray) -> dict[str, FloatArray]:
        """theta, kappa2, position (K, 3) and displacement (K, 3) at arc lengths s (K,)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        y = self.solution(s)  # type: ignore[operator]
        pos = np.column_stack([y[2], np.zeros_like(s), y[3]])
        disp = pos.copy()
        disp[:, 0] -= s
        return {"theta": y[0], "kappa2": y[1], "position": pos, "displacement": disp}


def elastica_shape(
    span: float, ei: float, tip_force: float = 0.0, load: Callable[[FloatArray], FloatArray] | None = None,
    k0_guess: float | None = None,
) -> Elastica:
    """Solve the cantilever elastica for a dead tip force (N, +Z) and a dead load q(s) (N/m, +Z).

    ``load`` must return the outboard resultant ``int_s^L q`` when called with ``s`` (so that any
    distribution with a closed-form resultant is exact); see :func:`elliptic_resultant`.
    """
    resultant = (lambda s: np.zeros_like(s)) if load is None else load

    def rhs(s: float, y: FloatArray) -> list[float]:
        f = tip_force + float(resultant(np.asarray(s)))
        return [y[1], np.cos(y[0]) * f / ei, np.cos(y[0]), -np.sin(y[0])]

    def shoot(k0: float, dense: bool = False):  # noqa: ANN202
        return solve_ivp(rhs, (0.0, span), [0.0, k0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=dense)

    f0 = tip_force + float(resultant(np.asarray(0.0)))
    if f0 == 0.0:
        sol = shoot(0.0, True)
        return Elastica(span, ei, sol.sol)
    bound = abs(f0) * span / ei  # |root curvature| <= (total load) * span / EI
    if k0_guess is not None:
        # Secant from a nearby solution (a load history); Brent's bracket if it strays.
        from scipy.optimize import newton

        try:
            k0 = newton(lambda k: shoot(k).y[1, -1], k0_guess, x1=k0_guess * (1 + 1e-3) - 1e-9, tol=1e-14, maxiter=30)
            if abs(shoot(k0).y[1, -1]) < 1e-10:
                return Elastica(span, ei, shoot(k0, True).sol)
        except RuntimeError:
            pass
    k0 = brentq(lambda k: shoot(k).y[1, -1], -1.001 * bound * np.sign(f0), 0.0, xtol=1e-14, rtol=1e-13)
    return Elastica(span, ei, shoot(k0, True).sol)


def elliptic_resultant(q0: float, span: float) -> Callable[[FloatArray], FloatArray]:
    """Outboard resultant of ``q(s) = q0 sqrt(1 - (s/L)^2)`` (an elliptic, lift-like loading), N."""

    def res(s: FloatArray) -> FloatArray:
        u = np.clip(np.asarray(s, dtype=float) / span, 0.0, 1.0)
        return q0 * span * (np.pi / 4.0 - 0.5 * (u * np.sqrt(1.0 - u * u) + np.arcsin(u)))

    return res


def scaled_to_tip_deflection(
    span: float, ei: float, target_fraction: float, kind: str = "tip"
) -> tuple[Elastica, float]:
    """Elastica whose tip deflection Uz is ``target_fraction * span``, for ``kind`` tip or elliptic.

    Returns the shape and the load magnitude (tip force, N, or elliptic peak q0, N/m).
    """

    guess: list[float | None] = [None]

    def make(p: float) -> Elastica:
        if kind == "tip":
            e = elastica_shape(span, ei, tip_force=p, k0_guess=guess[0])
        elif kind == "elliptic":
            e = elastica_shape(span, ei, load=elliptic_resultant(p, span), k0_guess=guess[0])
        else:
            raise ValueError(f"unknown load kind {kind!r}")
        guess[0] = float(e.at(0.0)["kappa2"][0])  # continuation: the next shot starts here
        return e

    def miss(p: float) -> float:
        return float(make(p).at(span)["displacement"][0, 2]) - target_fraction * span

    # Linear estimates: tip load P L^3 / 3EI; elliptic load ~ 0.1 q0 L^4 / EI. The deflection is
    # smooth and monotonic in the load, so a secant from the estimate converges in a few steps;
    # Brent's method on a wide bracket is the fallback.
    p_lin = target_fraction * span * 3.0 * ei / span**3 if kind == "tip" else target_fraction * span * ei / (0.1 * span**4)
    from scipy.optimize import newton

    try:
        p = float(newton(miss, p_lin, x1=1.2 * p_lin, tol=1e-13 * p_lin, maxiter=50))
        if abs(miss(p)) > 1e-10 * span:
            raise RuntimeError("secant did not reach the target")
    except RuntimeError:
        p = brentq(miss, 0.2 * p_lin, 5.0 * p_lin, xtol=1e-12)
    return make(p), p
