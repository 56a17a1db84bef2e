"""Harmonic pitch of a wing at incidence: the lattice with the steady terms against the UVLM."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings

from uvlm_harmonic import CHORD, pitch_plunge_stations, time_domain_harmonic_pitch

M, ALPHA, K = 4, np.radians(5.0), 0.5


class _Bdf2Lattice(FrequencyVortexLattice):
    """The lattice with the unsteady pressure's s replaced by its image under the UVLM's
    second-order backward difference at dt = panel / V: (3 - 4 z + z^2) / (2 dt), z = exp(-s dt)
    (the one place the two discrete models then differ is gone)."""

    def _forces(self, p):
        f_seg, f_aft, f_front, f_chord = super()._forces(p)
        dt = 2.0 / self.n_chord  # panel / V in units of b / V
        z = np.exp(-complex(p) * dt)
        r = (3.0 - 4.0 * z + z * z) / (2.0 * dt) / complex(p)
        return f_seg, r * f_aft, r * f_front, f_chord


def _lift_moment(vlm: FrequencyVortexLattice, k: float) -> np.ndarray:
    """(lift, nose-up moment about the elastic axis) of unit pitch at q_inf = 1."""
    f = sum(vlm.panel_forces(1j * k))[1]
    lift = f[:, 2].sum() + vlm.chordwise_forces(1j * k)[1, :, 2].sum()
    return np.array([lift, vlm.gaf(1j * k)[1, 1]])


def _settings(**kw) -> LatticeSettings:
    return LatticeSettings(chordwise_panels=M, wake_length_chords=20, wake_panels_per_chord=M, wake_growth=1.0, **kw)


@pytest.mark.parametrize("law", ["free_stream", "eq55"])
def test_linear_pitch_at_incidence_is_the_discrete_uvlms_image(law):
    # Rigid pitch about the quarter chord at 5 deg, k = 0.5, against the UVLM at dt = panel / V,
    # whose wake rings the default lattice reproduces ring for ring (wake_delay="step"). With the
    # backward difference's image in the unsteady pressure the two are the same discrete model up
    # to the linearization (amplitude 1e-3 rad) and the wake's motion (fixed rows in the UVLM, rows
    # moving with the trailing edge here): measured 0.15 % (lift) and 0.14 % (moment) with eq55,
    # 0.26 % and 0.29 % with the free-stream law; bound 0.6 %. The steady terms are small here
    # (a pitching flat wing's segments turn about themselves): 0.05 % of the moment.
    ref = time_domain_harmonic_pitch(M, K, ALPHA)
    vlm = _Bdf2Lattice(pitch_plunge_stations(ALPHA), CHORD, 0.25, _settings(), steady_terms=True, force_law=law)
    err = np.abs(_lift_moment(vlm, K) - ref) / np.abs(ref)
    assert np.all(err < 0.006)


def test_linear_pitch_centroid_wake_is_the_continuous_uvlm():
    # The UVLM at fixed M is first order in dt through its wake: each ring's strength is the
    # trailing edge's one step earlier at the ring's downstream edge, half a ring late. From
    # dt = panel / V to a quarter of it the pitch moment moves 0.62 - 3.62i -> 0.76 - 4.25i (17 %),
    # and the default lattice (its image at dt = panel / V) stays 17 % away from the finer UVLM.
    # The centroid delay (dt -> 0) is within 0.45 % (lift) and 0.74 % (moment) of the UVLM at dt =
    # panel / 4V; bound 1.5 %. The UVLM is not converged there: at panel / 8V the moment moves
    # another 2.3 % (first order again: the lattice's first wake ring stays one panel long, so its
    # near-wake lumping is that of dt = panel / V; the centroid removes the half-ring lag only).
    ref = time_domain_harmonic_pitch(M, K, ALPHA, substeps=4)
    st = pitch_plunge_stations(ALPHA)
    step = FrequencyVortexLattice(st, CHORD, 0.25, _settings(), steady_terms=True, force_law="eq55")
    cent = FrequencyVortexLattice(st, CHORD, 0.25, _settings(wake_delay="centroid"), steady_terms=True, force_law="eq55")
    assert np.all(np.abs(_lift_moment(cent, K) - ref) / np.abs(ref) < 0.015)
    assert np.abs(_lift_moment(step, K) - ref)[1] / abs(ref[1]) > 0.1
    # Quasi-steadily the two delays are the same lattice.
    assert np.allclose(cent.gaf(0.0), step.gaf(0.0), rtol=0.0, atol=1e-12)
