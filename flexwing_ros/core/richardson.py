"""Observed order of convergence, Richardson extrapolation and its uncertainty (pure numerics).

Three solutions f1, f2, f3 of one problem at steps h, h/r, h/r^2 (coarse to fine; r the constant
refinement ratio, 2 for dt, dt/2, dt/4) whose error behaves as ``f(h) = f0 + a h^p + ...``. With
the differences ``e21 = f2 - f1`` and ``e32 = f3 - f2`` and their ratio ``R = e32 / e21``:

* the observed order ``p = ln(1 / R) / ln(r)`` (``p = log2((f1 - f2) / (f2 - f3))`` for r = 2);
* the extrapolated value ``f0 ~ f3 + (f3 - f2) / (r^p - 1)`` (Richardson);
* the uncertainty: the grid convergence index of the finest solution (Roache),
  ``U = Fs |f0 - f3|``, i.e. the size of the correction the extrapolation made times a safety
  factor. Fs = 1.25 where the observed order agrees with the scheme's formal order to within 10 %
  (the sequence is then in its asymptotic range and the extrapolation is trusted). Otherwise the
  observed order is not trusted: the extrapolation uses ``p* = min(max(0.5, p), p_formal)`` (never
  more optimistic than the formal order, never a correction inflated by a vanishing order) and Fs
  = 3 (Roache's factor for an unconfirmed order; Oberkampf & Roy 2010, section 8.6.3). The exact
  value is expected within ``f0 +- U``, a band that also holds the finest solution f3.

No extrapolation is made (value and uncertainty None, with the reason) when the sequence does not
converge monotonically: R < 0 (oscillatory: the differences change sign), R >= 1 (the
differences do not shrink: not in the asymptotic range, or diverging), or one difference zero and
the other not (no order can be observed). Three equal values are converged exactly (uncertainty 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

#: The agreement (relative) of the observed with the formal order within which Fs = 1.25 applies.
ORDER_AGREEMENT = 0.10
#: Roache's safety factors: the observed order confirmed (three solutions), and not confirmed.
SAFETY_CONFIRMED = 1.25
SAFETY_UNCONFIRMED = 3.0
#: The smallest order used when the observed one is not trusted (a smaller one inflates the
#: correction 1 / (r^p - 1) without bound as p -> 0).
MIN_ORDER = 0.5


@dataclass(frozen=True)
class Extrapolation:
    """The outcome of :func:`richardson`.

    Attributes:
        value: the extrapolated value f0 (None when no extrapolation is made).
        order: the observed order p (None when it cannot be observed).
        order_used: the order the extrapolation used (p, or p* when p is not trusted).
        uncertainty: ``safety_factor * |value - finest|`` (None without extrapolation).
        correction: ``value - finest``, the change the extrapolation made (None without one).
        safety_factor: 1.25 or 3 (None without extrapolation).
        status: ``converged`` (monotone, observed order within 10 % of the formal one),
            ``order-mismatch`` (monotone, order not confirmed: p*, Fs = 3), ``exact`` (three equal
            values), ``oscillatory``, ``not-converging``, ``no-order`` or ``missing`` (a value is
            None: e.g. a search that found no crossing).
        reason: one sentence for the user.
    """

    value: float | None
    order: float | None
    order_used: float | None
    uncertainty: float | None
    correction: float | None
    safety_factor: float | None
    status: str
    reason: str


def _none(status: str, reason: str) -> Extrapolation:
    return Extrapolation(None, None, None, None, None, None, status, reason)


def richardson(values: Sequence[float | None], *, ratio: float = 2.0, formal_order: float = 1.0) -> Extrapolation:
    """Observed order, extrapolated value and uncertainty of three solutions, coarse to fine.

    Args:
        values: f(h), f(h / ratio), f(h / ratio^2); an entry may be None (no solution at that step).
        ratio: the refinement ratio r > 1 between consecutive steps.
        formal_order: the scheme's order of accuracy, > 0 (the module doc says how it is used).
    """
    if len(values) != 3:
        raise ValueError(f"need three values (coarse to fine), got {len(values)}")
    if not (ratio > 1 and math.isfinite(ratio)):
        raise ValueError(f"need a refinement ratio > 1, got {ratio}")
    if not (formal_order > 0 and math.isfinite(formal_order)):
        raise ValueError(f"need a formal order > 0, got {formal_order}")
    missing = [k for k, v in enumerate(values) if v is None or not math.isfinite(v)]
    if missing:
        return _none("missing", f"no value at step {', '.join(str(k + 1) for k in missing)} of 3 (coarse to fine)")
    f1, f2, f3 = (float(v) for v in values)  # type: ignore[arg-type]
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 and e32 == 0.0:
        return Extrapolation(f3, None, None, 0.0, 0.0, SAFETY_CONFIRMED, "exact", "the three values are equal")
    if e21 == 0.0 or e32 == 0.0:
        return _none("no-order", f"two consecutive values are equal but the third differs ({e21:+.4g}, {e32:+.4g}): "
                                 "no order can be observed")
    R = e32 / e21
    if R < 0:
        return _none("oscillatory", f"the differences change sign ({e21:+.4g}, {e32:+.4g}): oscillatory, "
                                    "not extrapolated")
    if R >= 1:
        return _none("not-converging", f"the differences do not shrink ({e21:+.4g}, {e32:+.4g}): "
                                       "not in the asymptotic range, not extrapolated")
    p = math.log(1.0 / R) / math.log(ratio)
    if abs(p - formal_order) <= ORDER_AGREEMENT * formal_order:
        p_used, fs, status = p, SAFETY_CONFIRMED, "converged"
        reason = f"observed order {p:.2f} agrees with the formal order {formal_order:g}"
    else:
        p_used, fs, status = min(max(MIN_ORDER, p), formal_order), SAFETY_UNCONFIRMED, "order-mismatch"
        reason = (f"observed order {p:.2f} differs from the formal order {formal_order:g} by more than "
                  f"{ORDER_AGREEMENT:.0%}: extrapolated with order {p_used:.3g} and safety factor {fs:g}")
    correction = e32 / (ratio ** p_used - 1.0)
    return Extrapolation(f3 + correction, p, p_used, fs * abs(correction), correction, fs, status, reason)


__all__ = ["MIN_ORDER", "ORDER_AGREEMENT", "SAFETY_CONFIRMED", "SAFETY_UNCONFIRMED", "Extrapolation", "richardson"]
