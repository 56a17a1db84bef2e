"""The SDT's own spline against scipy's make_interp_spline (scipy only here, not on the run path)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from flexwing_ros.core.rig.sdt_spline import interp_spline

# Two representations of the same pieces (scipy's B-spline coefficients, the local power basis
# here) from two solves of the same small system: they agree to round-off amplified by the
# ratio of the knots' spacings (at most 10 here, as for a grating layout) and by the powers of
# the span in the antiderivatives (values scaled by their largest magnitude): 1e-12, where 2e-14
# is the worst of 1800 such random cases.
TOL = 1e-12


@pytest.mark.parametrize(("k", "n"), [(1, 2), (1, 5), (1, 12), (3, 4), (3, 5), (3, 7), (3, 12)])
def test_interp_spline_equals_scipy_values_and_antiderivatives(k: int, n: int) -> None:
    rng = np.random.default_rng(100 * k + n)
    span = 1.6
    gaps = np.cumsum(rng.uniform(0.1, 1.0, n))  # uneven stations, the first one off the root
    x = span * (0.05 + 0.95 * gaps / gaps[-1])
    y = rng.normal(size=n)
    ours, ref = interp_spline(x, y, k), make_interp_spline(x, y, k=k)
    s = np.concatenate([np.linspace(0.0, span, 257), x, [span * 1.05]])  # the root is extrapolated
    for f, g in ((ours, ref), (ours.antiderivative(), ref.antiderivative()),
                 (ours.antiderivative().antiderivative(), ref.antiderivative().antiderivative())):
        want = g(s) - g(0.0)  # antiderivatives are defined up to a constant
        got = f(s) - f(0.0)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=TOL * max(1.0, np.abs(want).max()))
    np.testing.assert_allclose(ours(x), y, rtol=0.0, atol=TOL)  # it interpolates
    assert np.ndim(ours(0.3)) == 0  # a scalar for a scalar, as scipy's


def test_interp_spline_refuses_what_it_does_not_build() -> None:
    with pytest.raises(ValueError, match="cubic"):
        interp_spline(np.array([0.0, 0.5, 1.0]), np.zeros(3), 3)
    with pytest.raises(ValueError, match="linear"):
        interp_spline(np.arange(5.0), np.zeros(5), 2)
