"""FBG interrogator: surface strain, Bragg formula, spectra, noise, quantization, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.rig.fbg import (
    FbgInterrogator,
    FbgSettings,
    bragg_wavelength,
    build_layout,
    gauge_weights,
    strain_from_wavelength,
)

SPAN = 0.9
H = 1.5e-3
B = 35e-3


def tip_load_strains(n: int, p_over_ei: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Element strains of a linear cantilever under a tip load: kappa2(s) = -P/EI (L - s), exact element means."""
    s = np.linspace(0.0, SPAN, n + 1)
    mid = 0.5 * (s[1:] + s[:-1])
    strains = np.zeros((n, 6))
    strains[:, 4] = -p_over_ei * (SPAN - mid)  # the mean of a linear function is its midpoint value
    return strains, s


def test_surface_strain_converges_to_analytic_curvature() -> None:
    # Point gratings (no gauge length) read the element containing them: the error is bounded by
    # |kappa'| * h/2 * z and halves when the elements halve.
    st = FbgSettings(strain_field="element", stations=(0.1, 0.37, 0.5, 0.83), faces=("flap+", "flap-"), grating_length=0.0, channels=2)
    errs = []
    for n in (16, 32, 64, 128):
        strains, s = tip_load_strains(n)
        fbg = FbgInterrogator(st, SPAN)
        read = fbg.surface_strains(strains, s)
        exact = -0.5 * (SPAN - fbg.layout.stations * SPAN) * fbg.layout.z_face
        err = np.max(np.abs(read - exact))
        assert err <= 0.5 * (SPAN / n) * 0.5 * (H / 2) * (1 + 1e-12)  # the bound above
        errs.append(err)
    # Stations at element midpoints would be exact; these are generic, so the error is O(h).
    assert errs[-1] < errs[0] / 4.0


def test_gauge_average_of_linear_strain_is_exact_at_any_refinement() -> None:
    # For a linear strain field the average over the gauge equals the centre value; the
    # element-mean representation keeps that exactly only in the limit, so refine and compare.
    strains, s = tip_load_strains(400)
    fbg = FbgInterrogator(FbgSettings(strain_field="element", stations=(0.3,), grating_length=0.02), SPAN)
    exact = -0.5 * (SPAN - 0.3 * SPAN) * (H / 2)
    # Elements are 2.25 mm, the gauge 20 mm: the partial end elements bias the mean by at most
    # |kappa'| z h^2 / (4 gauge) ~ 2e-8 relative to 3e-4: use that bound.
    assert abs(fbg.surface_strains(strains, s)[0] - exact) <= 0.5 * (H / 2) * (SPAN / 400) ** 2 / (4 * 0.02)
    w = gauge_weights(s, np.array([0.0, 0.45, 0.9]), 0.02)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=1e-14)  # weights are an average


def test_face_signs_extension_and_edge_bending() -> None:
    n = 8
    s = np.linspace(0.0, SPAN, n + 1)
    strains = np.zeros((n, 6))
    strains[:, 0], strains[:, 4], strains[:, 5] = 2e-5, 0.3, 0.01
    fbg = FbgInterrogator(FbgSettings(strain_field="element", stations=(0.5,), faces=("flap+", "flap-", "edge+", "edge-"), channels=4), SPAN)
    got = fbg.surface_strains(strains, s)
    # Eq. (1): eps = gamma1 + kappa2 z - kappa3 y.
    np.testing.assert_allclose(got, [2e-5 + 0.3 * H / 2, 2e-5 - 0.3 * H / 2, 2e-5 - 0.01 * B / 2, 2e-5 + 0.01 * B / 2], rtol=1e-13)


def test_bragg_formula_and_inversion() -> None:
    lam = bragg_wavelength(np.array([1550.0]), np.array([1e-3]), 0.22, 1.6e-5, 0.0)
    assert lam[0] == pytest.approx(1550.0 * (1 + 0.78e-3), rel=1e-15)
    assert lam[0] - 1550.0 == pytest.approx(1.209, abs=1e-9)  # 1.2 pm per microstrain at 1550 nm
    eps = strain_from_wavelength(np.array([1550.0]), lam, 0.22)
    assert eps[0] == pytest.approx(1e-3, rel=1e-12)
    # An uncompensated temperature rise shows as apparent strain xi_T dT / (1 - p_e).
    lam_t = bragg_wavelength(np.array([1550.0]), np.array([0.0]), 0.22, 1.6e-5, 2.0)
    assert strain_from_wavelength(np.array([1550.0]), lam_t, 0.22)[0] == pytest.approx(1.6e-5 * 2 / 0.78, rel=1e-9)


def test_wavelengths_in_c_band_and_overlap_is_an_error() -> None:
    lay = build_layout(FbgSettings(strain_field="element"))
    assert np.all((lay.nominal_wavelengths > 1530) & (lay.nominal_wavelengths < 1565))
    assert np.all(np.diff(lay.nominal_wavelengths) > 0)
    many = tuple(np.linspace(0.05, 0.95, 15))
    with pytest.raises(ValueError, match="overlap"):
        build_layout(FbgSettings(strain_field="element", stations=many))
    build_layout(FbgSettings(strain_field="element", stations=many, channels=4))  # 4 fibres: 3.75 gratings each, fits
    with pytest.raises(ValueError, match="unknown face"):
        build_layout(FbgSettings(strain_field="element", faces=("top",)))


def test_noise_statistics_match_configured_levels() -> None:
    noise_pm, res_pm, n = 5.0, 1.0, 4000
    st = FbgSettings(strain_field="element", noise_pm=noise_pm, resolution_pm=res_pm, seed=3)
    fbg = FbgInterrogator(st, SPAN)
    true = np.full(5, 2e-4)
    eps = np.array([fbg.measure(k, 0.0, true).strains for k in range(n)])
    lam0 = fbg.layout.nominal_wavelengths
    # Gaussian noise plus a uniform quantization error (Sheppard: q^2 / 12, valid for sigma >> q).
    sigma = np.sqrt(noise_pm**2 + res_pm**2 / 12.0) * 1e-3 / (lam0 * (1 - st.photoelastic))
    # The standard error of a sample std is sigma / sqrt(2n) (1.1 % here): allow 4.5 of them.
    np.testing.assert_allclose(eps.std(axis=0, ddof=1), sigma, rtol=4.5 / np.sqrt(2 * n))
    # The mean is unbiased to within 4.5 standard errors of the mean.
    assert np.all(np.abs(eps.mean(axis=0) - true) < 4.5 * sigma / np.sqrt(n))
    # Scans are independent: lag-one correlation within 4.5 / sqrt(n) of zero.
    e = eps[:, 0] - eps[:, 0].mean()
    assert abs(np.dot(e[1:], e[:-1]) / np.dot(e, e)) < 4.5 / np.sqrt(n)


def test_quantization_without_noise() -> None:
    st = FbgSettings(strain_field="element", noise_pm=0.0, resolution_pm=2.0)
    fbg = FbgInterrogator(st, SPAN)
    true = np.array([1e-4, -3e-4, 0.0, 7e-5, 4.4e-4])
    smp = fbg.measure(0, 0.0, true)
    q = 2e-3
    np.testing.assert_allclose(smp.wavelengths / q, np.round(smp.wavelengths / q), atol=1e-6)
    exact = bragg_wavelength(fbg.layout.nominal_wavelengths, true, 0.22, st.thermal_sensitivity, 0.0)
    assert np.all(np.abs(smp.wavelengths - exact) <= q / 2 + 1e-9)


def test_determinism_dropouts_and_scan_timing() -> None:
    st = FbgSettings(strain_field="element", noise_pm=2.0, dropout_probability=0.1, seed=11)
    a, b = FbgInterrogator(st, SPAN), FbgInterrogator(st, SPAN)
    c = FbgInterrogator(FbgSettings(strain_field="element", noise_pm=2.0, dropout_probability=0.1, seed=12), SPAN)
    strains, s = tip_load_strains(16)
    sa, sb, sc = a.initial_state(), b.initial_state(), c.initial_state()
    outs_a, outs_b, outs_c = [], [], []
    dt = 1e-3  # 1 kHz simulation, 500 Hz scans: every second step
    for k in range(2001):
        t = k * dt
        sa, x = a.step(sa, t, strains, s)
        sb, y = b.step(sb, t, strains, s)
        sc, z = c.step(sc, t, strains, s)
        if x is not None:
            outs_a.append(x)
            outs_b.append(y)
            outs_c.append(z)
    assert len(outs_a) == 1001  # t = 0, 2 ms, ..., 2 s
    np.testing.assert_allclose(np.diff([o.stamp for o in outs_a]), 2e-3, rtol=1e-9)
    wa = np.array([o.wavelengths for o in outs_a])
    wb = np.array([o.wavelengths for o in outs_b])
    wc = np.array([o.wavelengths for o in outs_c])
    np.testing.assert_array_equal(wa, wb)  # NaN positions included
    assert not np.array_equal(np.nan_to_num(wa), np.nan_to_num(wc))
    valid = np.array([o.valid for o in outs_a])
    assert np.array_equal(np.isnan(wa), ~valid)
    # Dropout count ~ Binomial(5005, 0.1): mean 500.5, sd 21.2; 4.5 sd.
    assert abs((~valid).sum() - 500.5) < 4.5 * 21.2
