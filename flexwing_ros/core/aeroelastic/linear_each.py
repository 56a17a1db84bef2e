"""Flutter by eigenvalues about each speed's own equilibrium: the roots, and their tracking.

About a fixed state (``linear.pk_sweep``) the modal basis is the same at every speed, so a
branch is continued from one speed to the next. About each speed's own static aeroelastic
equilibrium every speed has its own modes: the torsion mode of the deformed wing softens with
speed and passes bending modes, so the i-th root at one speed need not be the i-th at the next.
The roots are matched across speeds by the modal assurance criterion of their shapes in strain
coordinates, the one basis all speeds share.

Pure numerics: the caller supplies, per speed, the roots and their strain-space shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: below this MAC the best match of a root at the next speed is not taken as the same mode: the
#: tracking is lost there (0.5: a mode and its match share more than half their shape; at the
#: default 41 speeds adjacent equilibria differ little and matched modes give MAC > 0.9)
MAC_MIN = 0.5


@dataclass(frozen=True)
class Roots:
    """The p-k roots at one speed, about that speed's equilibrium."""

    speed: float
    damping: FloatArray  # (m,) g = 2 Re(s) / Im(s)
    frequency_hz: FloatArray  # (m,)
    kinds: tuple[str, ...]  # the label of the natural mode each root was continued from
    shapes: ComplexArray  # (m, n) the roots' shapes in strain coordinates


@dataclass(frozen=True)
class TrackedBranch:
    """One mode followed across the speeds."""

    index: int
    kind: str  # its label at the first speed
    speed: FloatArray
    damping: FloatArray
    frequency_hz: FloatArray
    mac: FloatArray  # MAC of each speed's match with the previous speed (1 at the first)
    shapes: ComplexArray  # (nV, n) its shape in strain coordinates at each speed

    def lost_at(self) -> list[float]:
        """Speeds at which the match fell below MAC_MIN (the tracking is not trusted there)."""
        return [float(v) for v, m in zip(self.speed, self.mac) if m < MAC_MIN]


def mac(a: ComplexArray, b: ComplexArray) -> FloatArray:
    """Modal assurance criterion of every row of ``a`` against every row of ``b``: |a^H b|^2 / (|a|^2 |b|^2)."""
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    cross = np.abs(np.conj(a) @ b.T) ** 2
    na = np.real(np.sum(np.conj(a) * a, axis=1))
    nb = np.real(np.sum(np.conj(b) * b, axis=1))
    return cross / np.maximum(np.outer(na, nb), 1e-300)


#: two roots at one speed closer than this (|s1 - s2| / |s1|, through g and f) with the same shape
#: are one root found twice: two p-k continuations landed on the same eigenvalue, typically where
#: two modes coalesce, and the other root of the pair is missing there
DUPLICATE = 1e-4


def duplicates(r: Roots) -> set[int]:
    """Indices of the roots at one speed that another root there duplicates (same g, f, shape)."""
    dup: set[int] = set()
    M = mac(r.shapes, r.shapes)
    for i in range(r.damping.size):
        for j in range(i + 1, r.damping.size):
            same_f = abs(r.frequency_hz[i] - r.frequency_hz[j]) <= DUPLICATE * max(abs(r.frequency_hz[i]), 1e-12)
            same_g = abs(r.damping[i] - r.damping[j]) <= DUPLICATE * max(abs(r.damping[i]), 1.0)
            if same_f and same_g and M[i, j] > 1.0 - 1e-6:
                dup.update((i, j))
    return dup


def track(roots: list[Roots]) -> tuple[TrackedBranch, ...]:
    """Follow each root of the first speed through the later ones, by the best one-to-one match of
    shapes between adjacent speeds (the assignment that maximizes the summed MAC). A branch
    matched to a duplicated root (:func:`duplicates`) counts as lost there (MAC 0)."""
    if not roots:
        return ()
    m = roots[0].damping.size
    order = [np.arange(m)]  # order[k][i]: the index at speed k of branch i
    macs = [np.ones(m)]
    for prev, cur in zip(roots, roots[1:]):
        a = prev.shapes[order[-1]]
        M = mac(a, cur.shapes)
        rows, cols = scipy.optimize.linear_sum_assignment(-M)
        pick = np.empty(m, dtype=int)
        pick[rows] = cols
        order.append(pick)
        quality = M[np.arange(m), pick]
        dup = duplicates(cur)
        macs.append(np.where([p in dup for p in pick], 0.0, quality))
    out = []
    for i in range(m):
        idx = [int(o[i]) for o in order]
        out.append(TrackedBranch(
            index=i, kind=roots[0].kinds[i],
            speed=np.array([r.speed for r in roots]),
            damping=np.array([r.damping[j] for r, j in zip(roots, idx)]),
            frequency_hz=np.array([r.frequency_hz[j] for r, j in zip(roots, idx)]),
            mac=np.array([mm[i] for mm in macs]),
            shapes=np.array([r.shapes[j] for r, j in zip(roots, idx)]),
        ))
    return tuple(out)


@dataclass(frozen=True)
class Crossing:
    """Where a tracked branch's damping changes sign between two speeds of the sweep."""

    branch: int
    kind: str
    low: float
    high: float
    onset: bool  # True: g from < 0 to > 0 (flutter); False: back to < 0 (restabilization)
    tracked: bool = True  # False: the sign changed across speeds where the branch was lost


def crossings(branches: tuple[TrackedBranch, ...], neutral: float = 1e-9) -> list[Crossing]:
    """Every sign change of every branch's g between adjacent trusted speeds (a branch the air does
    not touch, |g| < ``neutral``, has none), in speed order. Speeds where the branch was lost are
    skipped: a sign change across them is a bracket (``tracked`` False), not to be interpolated."""
    found = []
    for br in branches:
        g = br.damping
        good = [k for k in range(g.size) if np.isfinite(g[k]) and br.mac[k] >= MAC_MIN]
        for a, b in zip(good, good[1:]):
            tracked = b == a + 1
            if g[a] < -neutral and g[b] > neutral:
                found.append(Crossing(br.index, br.kind, float(br.speed[a]), float(br.speed[b]), True, tracked))
            elif g[a] > neutral and g[b] < -neutral:
                found.append(Crossing(br.index, br.kind, float(br.speed[a]), float(br.speed[b]), False, tracked))
    return sorted(found, key=lambda c: (c.low, c.branch))


__all__ = ["MAC_MIN", "Crossing", "Roots", "TrackedBranch", "crossings", "mac", "track"]
