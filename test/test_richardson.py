"""Observed order, Richardson extrapolation and uncertainty of three solutions (core.richardson)."""

from __future__ import annotations

import math

import pytest

from flexwing_ros.core.richardson import SAFETY_CONFIRMED, SAFETY_UNCONFIRMED, richardson

V0 = 17.8  # m/s: a flutter speed's size
STEPS = (4e-3, 2e-3, 1e-3)  # s: dt, dt/2, dt/4 with dt = 4 ms, the ratio 2


def _sequence(p: int, a: float, b: float, steps=STEPS) -> list[float]:
    return [V0 + a * h ** p + b * h ** (p + 1) for h in steps]


@pytest.mark.parametrize("p, a", [(1, 95.0), (2, 2.0e4)])
def test_a_pure_power_law_is_recovered_to_rounding(p, a):
    e = richardson(_sequence(p, a, 0.0), formal_order=p)
    # the values are ~18 and their differences ~0.1: double rounding (1e-16 relative) of the values
    # puts ~2e-14 on the ratio of the differences, hence on p and V0; 1e-9 is far above that
    assert e.status == "converged" and e.safety_factor == SAFETY_CONFIRMED
    assert e.order == pytest.approx(p, abs=1e-9)
    assert e.value == pytest.approx(V0, abs=1e-9)
    assert e.uncertainty == pytest.approx(SAFETY_CONFIRMED * abs(V0 - _sequence(p, a, 0.0)[2]), rel=1e-9)


@pytest.mark.parametrize("p, a", [(1, 95.0), (2, 2.0e4)])
@pytest.mark.parametrize("size", [0.05, -0.05])
def test_a_higher_order_term_moves_p_and_v0_as_the_expansion_predicts(p, a, size):
    # f(h) = V0 + a h^p (1 + c h), c h = `size` at the coarsest step. To first order in c h the
    # observed order is p + c h3 k (r - 1) / ln r and the extrapolated value errs by
    # b h3^(p+1) r^p (r - 1) (k - 1) / (r^p - 1), with k = (r^(p+1) - 1) / (r^p - 1), h3 the finest step
    r, h3 = 2.0, STEPS[2]
    c = size / STEPS[0]
    b = c * a
    k = (r ** (p + 1) - 1) / (r ** p - 1)
    dp = c * h3 * k * (r - 1) / math.log(r)
    dv = b * h3 ** (p + 1) * r ** p * (r - 1) * (k - 1) / (r ** p - 1)
    e = richardson(_sequence(p, a, b), formal_order=p)
    # the neglected second-order terms are of relative size k r c h3 (7.5 % for p = 1, 6 % for p = 2
    # here): 20 % leaves room for their constant
    assert e.order - p == pytest.approx(dp, rel=0.2)
    assert e.value - V0 == pytest.approx(dv, rel=0.2)
    # the extrapolation is better than the finest solution, and its band holds the exact value
    assert abs(e.value - V0) < 0.1 * abs(_sequence(p, a, b)[2] - V0)
    assert abs(e.value - V0) <= e.uncertainty


def test_the_extrapolation_error_falls_one_order_faster_than_the_solutions():
    # halving every step of a first-order sequence with a second-order term: the solutions' error
    # halves, the extrapolated value's falls by 2^(p+1) = 4 (to the same 20 % as above)
    a, b = 95.0, 0.05 * 95.0 / STEPS[0]
    coarse = richardson(_sequence(1, a, b))
    fine = richardson(_sequence(1, a, b, tuple(h / 2 for h in STEPS)))
    assert (coarse.value - V0) / (fine.value - V0) == pytest.approx(4.0, rel=0.2)


def test_the_published_strong_coupling_sequence_is_first_order():
    # docs/reproduction.md: 18.19, 18.00, 17.90 m/s at 4, 2, 1 ms
    e = richardson([18.19, 18.00, 17.90])
    assert e.status == "converged"
    assert e.order == pytest.approx(math.log2(0.19 / 0.10), abs=1e-12)
    assert e.value == pytest.approx(17.90 - 0.10 / (2 ** e.order - 1), abs=1e-12)
    assert round(e.value, 1) == 17.8


def test_an_order_far_from_the_formal_one_is_extrapolated_cautiously():
    # the loose coupling's 18.70, 18.38, 18.13 m/s: observed order 0.36, not the scheme's 1
    e = richardson([18.70, 18.38, 18.13])
    assert e.status == "order-mismatch" and e.order == pytest.approx(math.log2(0.32 / 0.25), abs=1e-12)
    assert e.order_used == 0.5 and e.safety_factor == SAFETY_UNCONFIRMED
    correction = -0.25 / (math.sqrt(2.0) - 1.0)
    assert e.value == pytest.approx(18.13 + correction, abs=1e-12)
    assert e.uncertainty == pytest.approx(3.0 * abs(correction), abs=1e-12)
    # an order above the formal one is not trusted either: the formal order is used
    e = richardson(_sequence(2, 2.0e4, 0.0))
    assert e.status == "order-mismatch" and e.order_used == 1.0


@pytest.mark.parametrize("values, status", [
    ([18.0, 17.9, 17.95], "oscillatory"),
    ([18.0, 17.9, 17.7], "not-converging"),
    ([18.0, 17.5, 17.0], "not-converging"),  # equal differences (exact in binary): no convergence
    ([18.0, 18.0, 17.9], "no-order"),
    ([18.0, 17.9, 17.9], "no-order"),
    ([18.0, None, 17.9], "missing"),
    ([18.0, 17.9, math.nan], "missing"),
])
def test_degenerate_sequences_are_flagged_not_extrapolated(values, status):
    e = richardson(values)
    assert e.status == status and e.reason
    assert e.value is None and e.uncertainty is None and e.correction is None


def test_three_equal_values_are_exact():
    e = richardson([18.0, 18.0, 18.0])
    assert e.status == "exact" and e.value == 18.0 and e.uncertainty == 0.0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="three values"):
        richardson([1.0, 2.0])
    with pytest.raises(ValueError, match="ratio"):
        richardson([1.0, 2.0, 3.0], ratio=1.0)
    with pytest.raises(ValueError, match="formal order"):
        richardson([1.0, 2.0, 3.0], formal_order=0.0)
