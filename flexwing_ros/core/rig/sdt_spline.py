"""The SDT's curvature interpolant: a piecewise-linear or not-a-knot cubic spline through a few knots.

The SDT fits one spline through a handful of curvature knots per bending component. It needs the
values, the antiderivative and the second antiderivative, extrapolated beyond the end knots with
the end pieces. That is scipy's ``make_interp_spline(x, y, k)`` for ``k`` = 1 or 3 (not-a-knot
ends); importing scipy.interpolate costs a run more than its whole set-up, so the spline is built
here, in the local power basis of each piece. ``test/rig/test_sdt_spline.py`` holds it equal to
scipy's to round-off.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class PiecewisePolynomial:
    """``f(x) = sum_j c[i, j] (x - breaks[i])^j`` on ``breaks[i] <= x < breaks[i + 1]``, the end
    pieces extended beyond the first and last breaks.

    Args:
        breaks: (P + 1,) increasing.
        coeffs: (P, d + 1), ascending powers.
    """

    def __init__(self, breaks: FloatArray, coeffs: FloatArray) -> None:
        self.breaks = np.asarray(breaks, dtype=float)
        self.coeffs = np.asarray(coeffs, dtype=float)

    def __call__(self, x: FloatArray | float) -> FloatArray:
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, self.coeffs.shape[0] - 1)
        t = x - self.breaks[i]
        c = self.coeffs[i]
        y = c[..., -1]
        for j in range(self.coeffs.shape[1] - 2, -1, -1):  # Horner
            y = y * t + c[..., j]
        return y

    def antiderivative(self) -> PiecewisePolynomial:
        """The antiderivative, zero at ``breaks[0]`` and continuous."""
        p, d1 = self.coeffs.shape
        c = np.zeros((p, d1 + 1))
        c[:, 1:] = self.coeffs / np.arange(1, d1 + 1)
        h = np.diff(self.breaks)
        for i in range(1, p):  # each piece starts where the one before ends
            c[i, 0] = c[i - 1, 0] + (c[i - 1, 1:] @ h[i - 1] ** np.arange(1, d1 + 1))
        return PiecewisePolynomial(self.breaks, c)


def interp_spline(x: FloatArray, y: FloatArray, k: int) -> PiecewisePolynomial:
    """The interpolating spline of degree ``k`` (1, or 3 with not-a-knot ends and at least 4 knots)
    through ``(x, y)``, x increasing: scipy's ``make_interp_spline(x, y, k)``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    h = np.diff(x)
    delta = np.diff(y) / h
    if k == 1:
        return PiecewisePolynomial(x, np.column_stack([y[:-1], delta]))
    if k != 3 or n < 4:
        raise ValueError("the spline is linear (k = 1) or cubic (k = 3, at least 4 knots)")
    # Slopes d of the C2 cubic: continuity of f'' at the interior knots; not-a-knot (f''' continuous
    # at the second and the last-but-one knot) closes the system. Dense: n is a few stations.
    A = np.zeros((n, n))
    r = np.zeros(n)
    i = np.arange(1, n - 1)
    A[i, i - 1] = h[1:]
    A[i, i] = 2.0 * (h[:-1] + h[1:])
    A[i, i + 1] = h[:-1]
    r[i] = 3.0 * (h[1:] * delta[:-1] + h[:-1] * delta[1:])
    A[0, 0], A[0, 1] = h[1], h[0] + h[1]
    r[0] = ((h[0] + 2.0 * (h[0] + h[1])) * h[1] * delta[0] + h[0] ** 2 * delta[1]) / (h[0] + h[1])
    A[-1, -2], A[-1, -1] = h[-1] + h[-2], h[-2]
    r[-1] = (h[-1] ** 2 * delta[-2] + (2.0 * (h[-2] + h[-1]) + h[-1]) * h[-2] * delta[-1]) / (h[-2] + h[-1])
    d = np.linalg.solve(A, r)
    c = np.column_stack([y[:-1], d[:-1], (3.0 * delta - 2.0 * d[:-1] - d[1:]) / h, (d[:-1] + d[1:] - 2.0 * delta) / h**2])
    return PiecewisePolynomial(x, c)


__all__ = ["PiecewisePolynomial", "interp_spline"]
