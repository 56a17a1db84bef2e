"""SDT against the exact elastica at large deflection (the paper's wing reaches 20 % of span)."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.analysis.elastica import elastica_shape, scaled_to_tip_deflection
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.sdt import SdtSettings, reconstruct

SPAN, EI, Z = 0.9, 2.07, 0.75e-3  # the paper's steel ruler (section 3.1): EI = E b h^3 / 12


@pytest.mark.parametrize(
    ("load", "v", "h"),
    # Bisshopp & Drucker (1945), tip deflection ratios of the cantilever elastica (5 digits).
    [(1.0, 0.30172, 0.05643), (2.0, 0.49346, 0.16064), (3.0, 0.60325, 0.25442)],
)
def test_elastica_reference_against_bisshopp_drucker(load: float, v: float, h: float) -> None:
    tip = elastica_shape(1.0, 1.0, tip_force=load).at(1.0)["displacement"][0]
    assert tip[2] == pytest.approx(v, abs=6e-6)  # the table's last digit
    assert -tip[0] == pytest.approx(h, abs=6e-6)


def test_elastica_small_load_is_linear_theory() -> None:
    p = 1e-4
    tip = elastica_shape(SPAN, EI, tip_force=p).at(SPAN)["displacement"][0]
    # The geometric correction is O((P L^2/EI)^2) ~ 1e-9 relative.
    assert tip[2] == pytest.approx(p * SPAN**3 / (3 * EI), rel=1e-8)


def tip_errors(kind: str, fraction: float, n: int, method: str, segments: int = 200) -> tuple[float, float, float]:
    """(relative tip Uz error, tip Ux error / tip Uz, max station |U| error / tip Uz) for an SDT of an elastica."""
    shape, _ = scaled_to_tip_deflection(SPAN, EI, fraction, kind)
    st = (np.arange(n) + 0.5) / n
    eps = shape.at(st * SPAN)["kappa2"] * Z
    sh = reconstruct(SdtSettings(method=method, output_stations=20, segments=segments), SPAN, st, np.zeros(n), np.full(n, Z), eps)
    truth = shape.at(sh.stations * SPAN)["displacement"]
    uz = truth[-1, 2]
    err = sh.displacements - truth
    return err[-1, 2] / uz, err[-1, 0] / uz, float(np.max(np.linalg.norm(err, axis=1)) / uz)


@pytest.mark.parametrize("kind", ["tip", "elliptic"])
def test_nonlinear_sdt_is_accurate_at_25_percent_deflection_with_five_gratings(kind: str) -> None:
    ez, ex, emax = tip_errors(kind, 0.25, 5, "curvature")
    # The budget is 2 % of the tip deflection with noise; the shape-interpolation part
    # must be a small fraction of it: 0.1 %.
    assert abs(ez) < 1e-3 and abs(ex) < 1e-3 and emax < 1e-3


def test_nonlinear_sdt_converges_with_gratings() -> None:
    # A cubic spline of a smooth curvature converges like h^4 (h = span / n); the elliptic load's
    # curvature is smooth except at the tip (sqrt singularity of q), so demand at least h^2.
    e5 = tip_errors("elliptic", 0.2, 5, "curvature")[2]
    e15 = tip_errors("elliptic", 0.2, 15, "curvature")[2]
    assert e15 < e5 / 9.0


def test_nonlinear_sdt_converges_with_segments() -> None:
    # For a fixed interpolant the segment-mean integration is second order in the segment length.
    ref = tip_errors("tip", 0.2, 9, "curvature", segments=3200)[0]
    d50 = abs(tip_errors("tip", 0.2, 9, "curvature", segments=50)[0] - ref)
    d100 = abs(tip_errors("tip", 0.2, 9, "curvature", segments=100)[0] - ref)
    assert d100 < d50 / 3.0  # 4 for exact second order, allowing for the 3200-segment reference


def test_ko_error_is_the_small_deflection_kinematics() -> None:
    # Ko integrates w'' = curvature: its tip deflection is int_0^L (L - s) |kappa(s)| ds of its
    # linear curvature interpolant, larger than the true int sin(theta). At 25 % of span the
    # difference is about theta_tip^2 / 10 ~ 1.5 %; with 15 gratings the interpolation part is
    # tiny, so Ko's error must match the kinematic one computed from the exact curvature.
    shape, _ = scaled_to_tip_deflection(SPAN, EI, 0.25, "tip")
    s = np.linspace(0.0, SPAN, 20001)
    kin = np.trapezoid((SPAN - s) * -shape.at(s)["kappa2"], s)
    uz = shape.at(SPAN)["displacement"][0, 2]
    ez = tip_errors("tip", 0.25, 15, "ko")[0]
    assert ez == pytest.approx(kin / uz - 1.0, abs=2e-4)  # interpolation residue of 15 linear pieces
    assert ez > 0.01  # Ko overestimates at this deflection: the reason to prefer the nonlinear method


def chain_error(field: str, n_elem: int) -> float:
    """Tip Uz of FBG (no noise, 10 mm gauges) + SDT on an elastica held by a beam of n_elem
    constant-strain elements (element mean curvature), at 20 % deflection, relative to the same
    SDT fed the exact point strains: the part of the error due to the element discretization."""
    shape, _ = scaled_to_tip_deflection(SPAN, EI, 0.2, "elliptic")
    edges = np.linspace(0.0, SPAN, n_elem + 1)
    fine = np.linspace(0.0, SPAN, n_elem * 50 + 1)
    k_fine = shape.at(fine)["kappa2"]
    k_elem = np.array([np.trapezoid(k_fine[50 * i : 50 * i + 51], fine[50 * i : 50 * i + 51]) for i in range(n_elem)]) / (SPAN / n_elem)
    strains = np.zeros((n_elem, 6))
    strains[:, 4] = k_elem
    fbg = FbgInterrogator(FbgSettings(noise_pm=0.0, resolution_pm=0.0, strain_field=field), SPAN)
    smp = fbg.measure(0, 0.0, fbg.surface_strains(strains, edges))
    lay = fbg.layout
    sh = reconstruct(SdtSettings(output_stations=(1.0,)), SPAN, lay.stations, lay.y_face, lay.z_face, smp.strains)
    exact = shape.at(lay.stations * SPAN)["kappa2"] * lay.z_face
    ref = reconstruct(SdtSettings(output_stations=(1.0,)), SPAN, lay.stations, lay.y_face, lay.z_face, exact)
    return abs(sh.displacements[0, 2] / ref.displacements[0, 2] - 1.0)


def test_fbg_to_sdt_chain_on_a_discretized_elastica() -> None:
    # "element": a grating reads the element under it, biased by (offset from the element
    # centre) x dkappa/ds: first order in h (quartering h must cut it by more than 3).
    # "linear": midpoint samples interpolated linearly, second order (by more than 10).
    e16, e64 = chain_error("element", 16), chain_error("element", 64)
    l16, l64 = chain_error("linear", 16), chain_error("linear", 64)
    assert e64 < e16 / 3.0
    assert l64 < l16 / 10.0
    # At 64 elements the linear field leaves less than the 0.1 % shape-interpolation budget.
    assert l64 < 1e-3 and e64 < e16 and l16 < e16
