"""Linear flutter about a static aeroelastic equilibrium: continuity to the undeformed case."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexwing_ros.analysis.linear_flutter import run_linear_flutter, static_equilibrium
from flexwing_ros.assembly import beam_from_config
from flexwing_ros.config import load_config

CONFIG = Path(__file__).resolve().parents[2] / "config"


def test_equilibrium_at_vanishing_speed_recovers_the_undeformed_flutter():
    # The HALE wing has no gravity and no root incidence in its config; give it 2 deg so the
    # equilibrium is loaded. At 1 m/s the loads are ~1e-3 of those at 32 m/s, the deflection
    # ~1 mm, so the flutter speed about it equals the undeformed one to ~1e-4: bound 1e-3.
    import dataclasses

    cfg = load_config(CONFIG / "hale_patil.yaml")
    cfg = dataclasses.replace(cfg, wing=dataclasses.replace(cfg.wing, root_alpha_deg=2.0))
    speeds = np.linspace(25.0, 40.0, 16)
    _, und = run_linear_flutter(cfg, speeds, aero_model="strip")
    setup, dfm = run_linear_flutter(cfg, speeds, about="deformed", equilibrium_speed=1.0, aero_model="strip")
    assert setup.equilibrium is not None and setup.equilibrium.residual < 1e-6
    assert abs(setup.equilibrium.tip_displacement[2]) < 5e-3
    assert dfm.flutter.speed == pytest.approx(und.flutter.speed, rel=1e-3)


@pytest.mark.slow
def test_static_equilibrium_lifts_the_wing_and_scales_with_dynamic_pressure():
    # Small deflections are linear in q_inf: doubling the speed quadruples the tip deflection
    # (to the geometric nonlinearity, ~(w/L)^2 = 1e-4 here; 2 % bound covers the loop tolerance).
    import dataclasses

    cfg = load_config(CONFIG / "hale_patil.yaml")
    cfg = dataclasses.replace(cfg, wing=dataclasses.replace(cfg.wing, root_alpha_deg=0.5))
    beam = beam_from_config(cfg)
    # tol 1e-4 on the strain change: with relaxation 0.5 the loop's error is ~1e-4, far below 2 %.
    w1 = static_equilibrium(cfg, beam, 2.0, tol=1e-4).tip_displacement[2]
    w2 = static_equilibrium(cfg, beam, 4.0, tol=1e-4).tip_displacement[2]
    assert w1 > 0
    assert w2 / w1 == pytest.approx(4.0, rel=0.02)


@pytest.mark.slow
def test_own_equilibrium_loop_agrees_with_the_aeroelastic_core():
    # Two independent static aeroelastic solvers (this module's lattice and loop; the aeroelastic
    # core's UVLM with Aitken relaxation) on the meng2021 wing at 18 m/s, 3 deg, gravity along
    # the span: tip deflection ~20 % of the span. They differ in the lattice details (wake length
    # and discretization, vortex core), which move the lift by well under 2 %: bound 2 %.
    from flexwing_ros.analysis.linear_flutter import aeroelastic_equilibrium

    cfg = load_config(CONFIG / "meng2021.yaml")
    core = aeroelastic_equilibrium(cfg, 18.0)
    own = static_equilibrium(cfg, core.beam, 18.0)
    assert own.tip_displacement[2] == pytest.approx(core.tip_displacement[2], rel=0.02)
    assert 0.15 * cfg.wing.span < core.tip_displacement[2] < 0.25 * cfg.wing.span
