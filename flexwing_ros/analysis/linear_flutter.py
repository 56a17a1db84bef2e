"""Linear flutter analysis of a config: beam from the config, modes, aerodynamics, p-k sweep.

This is the glue between :mod:`flexwing_ros.config` and the numerical core
(:mod:`flexwing_ros.core.aeroelastic.linear`, :mod:`.linear_aero`); the CLI command
``flexwing analyze flutter-linear`` and the validation tests call :func:`run_linear_flutter`.

"About deformed" needs the nonlinear static aeroelastic equilibrium: by default the aeroelastic
core's :func:`flexwing_ros.core.aeroelastic.static.solve_static_aero`; :func:`static_equilibrium`
here is an independent small loop (steady lattice of this module on the deformed geometry,
Kutta-Joukowski forces in the free stream, loads transferred with
:func:`flexwing_ros.core.aeroelastic.mapping.transfer_loads`, :func:`flexwing_ros.core.beam.solve_static`,
under-relaxed), kept as a cross-check of the two.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..config import Config
from ..core.aeroelastic.linear import LinearFlutterResult, ModalModel, linear_flutter, modal_model
from ..core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings, StationModes, StripTheory
from ..core.aeroelastic.mapping import StripTransfer, transfer_loads
from ..core.beam import BeamLoads, StrainBeam, solve_static
from ..errors import ConfigError, ConvergenceError
from flexwing_ros.assembly import beam_from_config, damping_matrix

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)

AERO_MODELS = ("vlm", "strip")


def station_arc_lengths(cfg: Config) -> FloatArray:
    """(K,) arc lengths of the aerodynamic stations: the beam nodes, or equal strips."""
    assert cfg.aero is not None
    n = cfg.wing.elements if cfg.aero.spanwise_panels is None else cfg.aero.spanwise_panels
    return np.linspace(0.0, cfg.wing.span, n + 1)


@dataclass(frozen=True)
class Equilibrium:
    """A static aeroelastic equilibrium: strains, the loads holding it, and the loop's record."""

    q: FloatArray
    loads: BeamLoads
    speed: float
    iterations: int
    residual: float
    tip_displacement: FloatArray
    beam: StrainBeam | None = None


def aeroelastic_equilibrium(cfg: Config, speed: float) -> Equilibrium:
    """The static aeroelastic equilibrium from the aeroelastic core (UVLM of core/aero).

    Its aerodynamic loads are returned as follower loads plus gravity
    (:meth:`AeroLoads.beam_loads`), ready for the linearization.
    """
    from ..core.aeroelastic.static import solve_static_aero
    from flexwing_ros.assembly import build_model

    model = build_model(cfg)
    res = solve_static_aero(model, speed)
    g = model.gravity if np.any(np.asarray(model.gravity) != 0) else None
    return Equilibrium(
        q=res.q,
        loads=res.loads.beam_loads(g),
        speed=float(speed),
        iterations=res.iterations,
        residual=float(res.residuals[-1]),
        tip_displacement=np.asarray(res.tip_displacement, float),
        beam=model.beam,
    )


def _steady_lattice(cfg: Config, beam: StrainBeam, q: FloatArray, s_st: FloatArray) -> FrequencyVortexLattice:
    assert cfg.aero is not None
    kin = beam.kinematics_at(q, None, None, s_st)
    zeros = np.zeros((1,) + kin.positions.shape)
    return _lattice(cfg, StationModes(kin.positions, kin.rotations, zeros, zeros))


def _lattice(cfg: Config, stations: StationModes) -> FrequencyVortexLattice:
    """The frequency-domain lattice of the config's wing on these stations."""
    settings = LatticeSettings(chordwise_panels=cfg.aero.chordwise_panels,
                               wake_length_chords=cfg.aero.wake_length_chords, mirror_root=cfg.aero.mirror_root)
    return FrequencyVortexLattice(stations, cfg.wing.chord, cfg.wing.elastic_axis, settings)


def steady_nodal_loads(cfg: Config, beam: StrainBeam, q: FloatArray, speed: float) -> tuple[FloatArray, FloatArray]:
    """Steady aerodynamic nodal forces and moments (N+1, 3) in B on the wing deformed by q.

    Steady vortex lattice on the deformed lattice (flat wake along +Y), Kutta-Joukowski forces of
    the bound spanwise segments in the free stream, transferred to the nodes preserving each strip's
    resultant force and moment (Eqs. 57-58).
    """
    assert cfg.aero is not None
    s_st = station_arc_lengths(cfg)
    vlm = _steady_lattice(cfg, beam, q, s_st)
    f, pts = vlm.steady_segment_forces(speed, cfg.aero.density)  # at the bound segments' midpoints
    nodes = beam.kinematics(q)
    transfer = StripTransfer.build(s_st, beam.sections.node_arc_lengths)
    return transfer_loads(f, pts, nodes.positions, transfer)


def static_equilibrium(
    cfg: Config,
    beam: StrainBeam,
    speed: float,
    relaxation: float = 0.5,
    tol: float = 1e-6,
    max_iterations: int = 60,
) -> Equilibrium:
    """Nonlinear static aeroelastic equilibrium by an under-relaxed fixed-point loop.

    Convergence: the relative change of the strains between iterations below ``tol``.

    Raises:
        ConvergenceError: after ``max_iterations`` iterations.
    """
    n = beam.n_dof
    g = np.asarray(cfg.wing.gravity, float)
    grav = BeamLoads(gravity=g) if np.any(g != 0) else None
    q = np.zeros(n)
    res = np.inf
    for it in range(1, max_iterations + 1):
        F, Mo = steady_nodal_loads(cfg, beam, q, speed)
        loads = BeamLoads(nodal_forces=F, nodal_moments=Mo)
        if grav is not None:
            loads = loads + grav
        q_new = solve_static(beam, loads, steps=1, q0=q).q
        res = float(np.linalg.norm(q_new - q) / max(np.linalg.norm(q_new), 1e-12))
        q = q + relaxation * (q_new - q)
        log.info("static aeroelastic iteration %d: relative change %.3e", it, res)
        if res < tol:
            break
    else:
        raise ConvergenceError(
            f"static aeroelastic loop did not converge at V = {speed:g} m/s", iterations=max_iterations, residual=res
        )
    F, Mo = steady_nodal_loads(cfg, beam, q, speed)
    # For the linearization the aerodynamic loads rotate with the wing: hold them as follower loads.
    C = beam.kinematics(q).rotations
    loads = BeamLoads(
        follower_forces=np.einsum("kji,kj->ki", C, F),
        follower_moments=np.einsum("kji,kj->ki", C, Mo),
        gravity=g if grav is not None else None,
    )
    tip = beam.kinematics(q).positions[-1] - beam.kinematics(np.zeros(n)).positions[-1]
    return Equilibrium(q, loads, speed, it, res, tip, beam)


@dataclass(frozen=True)
class LinearFlutterSetup:
    """What the sweep ran on: the beam, the modal model, the aerodynamic provider."""

    beam: StrainBeam
    model: ModalModel
    aero: FrequencyVortexLattice | StripTheory
    equilibrium: Equilibrium | None


def setup_linear_flutter(
    cfg: Config,
    n_modes: int = 5,
    about: str = "undeformed",
    aero_model: str = "vlm",
    equilibrium_speed: float | None = None,
    equilibrium: str = "aeroelastic",
) -> LinearFlutterSetup:
    """Build the beam, its modes about the chosen state, and the aerodynamic model of ``cfg``.

    ``equilibrium`` picks the static aeroelastic solver for ``about='deformed'``: "aeroelastic"
    (the project's :func:`flexwing_ros.core.aeroelastic.static.solve_static_aero`, the UVLM of
    core/aero, Aitken relaxation) or "own" (:func:`static_equilibrium` here, this module's lattice).
    """
    if cfg.aero is None:
        raise ConfigError("linear flutter needs an `aero` section", "aero")
    if about not in ("undeformed", "deformed"):
        raise ValueError("`about` must be 'undeformed' or 'deformed'")
    if aero_model not in AERO_MODELS:
        raise ValueError(f"`aero_model` must be one of {AERO_MODELS}")
    beam = beam_from_config(cfg)
    eq = None
    q0 = None
    loads = None
    if about == "deformed":
        if equilibrium_speed is None:
            raise ValueError("about='deformed' needs `equilibrium_speed`")
        if equilibrium == "aeroelastic":
            eq = aeroelastic_equilibrium(cfg, equilibrium_speed)
            beam = eq.beam
        else:
            eq = static_equilibrium(cfg, beam, equilibrium_speed)
        q0, loads = eq.q, eq.loads
    s_st = station_arc_lengths(cfg)
    model = modal_model(beam, n_modes, s_st, q0, loads, damping_matrix(cfg.wing, beam, q0))
    if aero_model == "vlm":
        aero: FrequencyVortexLattice | StripTheory = _lattice(cfg, model.stations)
    else:
        aero = StripTheory(model.stations, cfg.wing.chord, cfg.wing.elastic_axis)
    return LinearFlutterSetup(beam, model, aero, eq)


def run_linear_flutter(
    cfg: Config,
    speeds: FloatArray,
    n_modes: int = 5,
    about: str = "undeformed",
    aero_model: str = "vlm",
    equilibrium_speed: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    equilibrium: str = "aeroelastic",
) -> tuple[LinearFlutterSetup, LinearFlutterResult]:
    """Set up (see :func:`setup_linear_flutter`) and sweep ``speeds`` by the p-k method."""
    setup = setup_linear_flutter(cfg, n_modes, about, aero_model, equilibrium_speed, equilibrium)
    assert cfg.aero is not None
    result = linear_flutter(setup.model, setup.aero, speeds, cfg.aero.density, progress=progress)
    return setup, result


def beyond_k_range(result: LinearFlutterResult) -> list[dict[str, object]]:
    """Branches with roots above the tabulated reduced frequencies (aerodynamics extrapolated):
    [{"mode": j, "below_speed": V}] with V the highest such speed of the branch."""
    out: list[dict[str, object]] = []
    k_max = result.info.get("k_max", np.inf)
    for br in result.branches:
        k = np.abs(br.s.imag) * result.info.get("semi_chord", np.nan) / br.speed
        bad = np.nonzero(k > k_max * (1 + 1e-9))[0]
        if bad.size:
            out.append({"mode": br.mode, "below_speed": float(br.speed[bad.max()])})
    return out


def result_json(result: LinearFlutterResult, setup: LinearFlutterSetup, about: str, aero_model: str) -> dict[str, object]:
    """The JSON document of the command (its keys are an interface scripts rely on)."""
    fl = result.flutter
    out: dict[str, object] = {
        "flutter_speed": None if fl is None else fl.speed,
        "flutter_frequency_hz": None if fl is None else fl.frequency_hz,
        "flutter_branch": None if fl is None else fl.branch,
        "flutter_reduced_frequency": None if fl is None else fl.k,
        "divergence_speed": result.divergence_speed,
        "reduced_frequency_range": [result.info.get("k_min"), result.info.get("k_max")],
        "beyond_k_range": beyond_k_range(result),
        "damping_convention": "g = 2 Re(s) / Im(s) (p-k, Nastran); g ~ 2 zeta",
        "about": about,
        "aero_model": aero_model,
        "density": result.density,
        "modes": [
            {"frequency_hz": float(f), "kind": k} for f, k in zip(setup.model.frequencies_hz, setup.model.kinds)
        ],
        "branches": [
            {
                "mode": br.mode,
                "kind": br.kind,
                "speed": br.speed.tolist(),
                "damping": br.damping.tolist(),
                "frequency_hz": br.frequency_hz.tolist(),
            }
            for br in result.branches
        ],
    }
    if setup.equilibrium is not None:
        eq = setup.equilibrium
        out["equilibrium"] = {
            "speed": eq.speed,
            "iterations": eq.iterations,
            "residual": eq.residual,
            "tip_displacement": eq.tip_displacement.tolist(),
        }
    return out


__all__ = [
    "AERO_MODELS",
    "Equilibrium",
    "LinearFlutterSetup",
    "aeroelastic_equilibrium",
    "result_json",
    "run_linear_flutter",
    "setup_linear_flutter",
    "static_equilibrium",
    "steady_nodal_loads",
]
