"""SDT: exactness for constant curvature (2D and 3D), Ko against the linear beam, station fits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexwing_ros.core.rig.fbg import FbgSettings, build_layout
from flexwing_ros.core.rig.sdt import METHODS, SdtSettings, ShapeSensing, integrate_rod, reconstruct, station_curvatures

SPAN = 0.9
Z = 0.75e-3  # flap face half-thickness
Y = 17.5e-3  # edge face half-width


def flap_layout(n: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    st = (np.arange(n) + 0.5) / n
    return st, np.zeros(n), np.full(n, Z)


@pytest.mark.parametrize("kappa_l", [0.3, 1.0, np.pi, 2.0 * np.pi])
@pytest.mark.parametrize("method", ["curvature", "curvature_linear"])
def test_circle_is_exact_up_to_full_roll_up(kappa_l: float, method: str) -> None:
    # A constant curvature (pure tip moment) is a circular arc; with no tip knot the interpolant is
    # that constant and each segment is integrated in closed form, so only round-off remains.
    k = -kappa_l / SPAN  # negative kappa2 bends toward +Z
    st, y, z = flap_layout()
    for segments in (1, 7, 200):
        sh = reconstruct(SdtSettings(method=method, output_stations=40, tip_moment_free=False, segments=segments), SPAN, st, y, z, k * z)
        s = sh.stations * SPAN
        exact = np.column_stack([np.sin(-k * s) / -k, np.zeros_like(s), (1.0 - np.cos(k * s)) / -k])
        np.testing.assert_allclose(sh.positions, exact, atol=1e-13 * SPAN * 10)  # round-off of ~1e3 flops
        np.testing.assert_allclose(np.unwrap(sh.slopes[:, 0]), -k * s, atol=1e-12)


def test_constant_3d_curvature_matches_rod_ode() -> None:
    # Flap and chord curvature together (gratings on a flap and an edge face): the rod ODE
    # dC/ds = C K~, dR/ds = C e1 integrated with DOP853 at rtol 1e-12 is the reference.
    k2, k3 = -1.7, 0.9
    lay = build_layout(FbgSettings(strain_field="element", faces=("flap+", "edge+"), channels=2))
    eps = lay.z_face * k2 - lay.y_face * k3
    sh = reconstruct(SdtSettings(output_stations=9, tip_moment_free=False, segments=3), SPAN, lay.stations, lay.y_face, lay.z_face, eps)
    K = np.array([[0, -k3, k2], [k3, 0, 0], [-k2, 0, 0]])

    def rhs(_s: float, y: np.ndarray) -> np.ndarray:
        C = y[:9].reshape(3, 3)
        return np.concatenate([(C @ K).ravel(), C[:, 0]])

    sol = solve_ivp(rhs, (0, SPAN), np.concatenate([np.eye(3).ravel(), np.zeros(3)]), method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    ref = sol.sol(sh.stations * SPAN)[9:].T
    np.testing.assert_allclose(sh.positions, ref, atol=1e-11)  # the ODE tolerance
    assert sh.displacements[-1, 1] > 0 and sh.displacements[-1, 2] > 0  # +kappa3 -> +Y, -kappa2 -> +Z


def test_integrate_rod_segments_are_exact_for_any_length() -> None:
    # One segment of curvature K gives the same end point as many sub-segments of it.
    kap = np.array([[0.4, -2.0, 1.1]])
    p1, C1 = integrate_rod(kap, np.array([0.9]))
    pn, Cn = integrate_rod(np.repeat(kap, 64, axis=0), np.full(64, 0.9 / 64))
    np.testing.assert_allclose(p1[-1], pn[-1], atol=1e-14)
    np.testing.assert_allclose(C1[-1], Cn[-1], atol=1e-13)
    np.testing.assert_allclose(C1[-1] @ C1[-1].T, np.eye(3), atol=1e-14)


def test_ko_equals_linear_beam_for_a_linear_curvature() -> None:
    # A tip load on a linear beam: kappa2 = -P/EI (L - s), linear, zero at the tip. Ko's linear
    # strain interpolation with the tip knot and linear root extrapolation is then exact:
    # Uz = P s^2 (3L - s) / (6 EI).
    p_ei = 0.05
    for n in (2, 3, 5, 9):
        st, y, z = flap_layout(n)
        eps = -p_ei * (SPAN - st * SPAN) * z
        sh = reconstruct(SdtSettings(method="ko", output_stations=12), SPAN, st, y, z, eps)
        s = sh.stations * SPAN
        np.testing.assert_allclose(sh.displacements[:, 2], p_ei * s**2 * (3 * SPAN - s) / 6, atol=1e-15)
        np.testing.assert_allclose(np.tan(sh.slopes[:, 0]), p_ei * (2 * SPAN * s - s**2) / 2, atol=1e-14)
        np.testing.assert_array_equal(sh.displacements[:, 0], 0.0)  # Ko: no shortening


def test_station_fit_extension_bending_and_dropouts() -> None:
    lay = build_layout(FbgSettings(strain_field="element", stations=(0.2, 0.6), faces=("flap+", "flap-", "edge+"), channels=3))
    g1, k2, k3 = 3e-5, -0.4, 0.02
    eps = g1 + lay.z_face * k2 - lay.y_face * k3
    s, gg, kk2, kk3 = station_curvatures(lay.stations, lay.y_face, lay.z_face, eps)
    np.testing.assert_allclose(s, [0.2, 0.6])
    np.testing.assert_allclose(gg, g1, rtol=1e-9)
    np.testing.assert_allclose(kk2, k2, rtol=1e-12)
    np.testing.assert_allclose(kk3, k3, rtol=1e-9)
    eps2 = eps.copy()
    eps2[3] = np.nan  # station 0.6 loses flap+: only flap- and edge+ remain, gamma1 not separable
    _, gg, kk2, kk3 = station_curvatures(lay.stations, lay.y_face, lay.z_face, eps2)
    assert np.isnan(gg[1]) and kk2[1] == pytest.approx(k2 + g1 / -Z, rel=1e-12)
    eps3 = eps.copy()
    eps3[[3, 4, 5]] = np.nan  # a station lost entirely is left out of the interpolation
    sh = reconstruct(SdtSettings(), SPAN, lay.stations, lay.y_face, lay.z_face, eps3)
    assert np.all(np.isfinite(sh.positions))


def test_bad_arguments() -> None:
    st, y, z = flap_layout()
    with pytest.raises(ValueError, match="method"):
        ShapeSensing(SdtSettings(method="magic"), SPAN, st, y, z)
    with pytest.raises(ValueError, match="output_stations"):
        ShapeSensing(SdtSettings(output_stations=(1.5,)), SPAN, st, y, z)
    assert set(METHODS) == {"curvature", "curvature_linear", "ko"}


def test_compiled_rotation_chain_equals_the_numpy_reference() -> None:
    from flexwing_ros.core.rig import sdt

    if not sdt.HAVE_NUMBA:
        pytest.skip("numba disabled (FLEXWING_NO_NUMBA): only the reference runs")
    assert sdt._chain_rotations is not sdt.chain_rotations_numpy
    rng = np.random.default_rng(4)
    kap = rng.normal(0.0, 2.0, (200, 3))
    h = np.full(200, SPAN / 200)
    R = np.stack([integrate_rod(kap[j:j + 1], h[j:j + 1])[1][1] for j in range(200)])
    # numpy's matmul sums in its own order: each of the 200 products may round differently by a
    # few ulp of entries <= 1, so the chains may drift apart by up to 200 * 3 * 2.2e-16 = 1.3e-13
    C = sdt._chain_rotations(R)
    np.testing.assert_allclose(C, sdt.chain_rotations_numpy(R), rtol=0, atol=1.4e-13)
    np.testing.assert_allclose(np.einsum("mij,mkj->mik", C, C), np.broadcast_to(np.eye(3), C.shape), atol=1.4e-13)


@pytest.mark.parametrize("method", ["curvature", "curvature_linear"])
def test_linear_maps_reproduce_the_spline_path(method: str) -> None:
    """With every grating present, reconstruct() applies precomputed linear maps; they must give
    what the per-scan splines give, for flap and edge gratings and a non-planar load."""
    lay = build_layout(FbgSettings(strain_field="element", faces=("flap+", "edge+", "flap-"), channels=3))
    rng = np.random.default_rng(2)
    sdt_ = ShapeSensing(SdtSettings(method=method, output_stations=20), SPAN, lay.stations, lay.y_face, lay.z_face)
    spline = ShapeSensing(SdtSettings(method=method, output_stations=20), SPAN, lay.stations, lay.y_face, lay.z_face)
    spline._maps = None  # the per-scan spline path
    assert sdt_._maps is not None
    for _ in range(5):
        eps = rng.normal(0.0, 2e-3, lay.stations.size)
        a, b = sdt_.reconstruct(eps), spline.reconstruct(eps)
        # both are sums of the same few products in another order: round-off of a ~1 m shape
        np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-13)
        np.testing.assert_allclose(a.slopes, b.slopes, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.curvatures, b.curvatures, rtol=0, atol=1e-10 * np.abs(b.curvatures).max())
