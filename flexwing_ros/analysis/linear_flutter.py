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
import scipy.optimize
from numpy.typing import NDArray

from ..config import Config
from ..core.aeroelastic.linear import LinearFlutterResult, ModalModel, linear_flutter, modal_model
from ..core.aeroelastic.linear_aero import FrequencyVortexLattice, LatticeSettings, StationModes, StripTheory
from ..core.aeroelastic.mapping import StripTransfer, transfer_loads
from ..core.beam import BeamLoads, StrainBeam, solve_static
from ..errors import ConfigError, ConvergenceError
from flexwing_ros.assembly import beam_from_config, build_model, damping_matrix

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
log = logging.getLogger(__name__)

AERO_MODELS = ("vlm", "strip")
#: where the modal damping of the config is built (setup_linear_flutter's ``damping_about``)
DAMPING_ABOUT = ("undeformed", "equilibrium")
#: the methods of ``--about each``: p-k on the frequency-domain lattice, or the eigenvalues of the
#: time-domain coupled step linearized about the equilibrium (core.aeroelastic.step_map)
EACH_METHODS = ("pk", "state-space")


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

    model = build_model(cfg)
    return _equilibrium(model, solve_static_aero(model, speed), speed)


def _equilibrium(model, res, speed: float) -> Equilibrium:  # type: ignore[no-untyped-def]
    """The :class:`Equilibrium` of a solved static aeroelastic state ``res`` of ``model``."""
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


def _lattice(cfg: Config, stations: StationModes, steady_terms: bool = False,
             force_law: str = "free_stream", wake_delay: str = "step") -> FrequencyVortexLattice:
    """The frequency-domain lattice of the config's wing on these stations."""
    settings = LatticeSettings(chordwise_panels=cfg.aero.chordwise_panels,
                               wake_length_chords=cfg.aero.wake_length_chords, mirror_root=cfg.aero.mirror_root,
                               wake_delay=wake_delay)
    return FrequencyVortexLattice(stations, cfg.wing.chord, cfg.wing.elastic_axis, settings, steady_terms=steady_terms,
                                  force_law=force_law)


def dead_loads(beam: StrainBeam, q: FloatArray, loads: BeamLoads) -> BeamLoads:
    """``loads`` with their follower forces and moments held fixed in B at the state q (dead loads).

    With the lattice's ``steady_terms`` the aerodynamic model carries the whole change of the steady
    loads, their turning included; the structure then keeps only the moving points of action.
    """
    C = beam.kinematics(q).rotations
    def in_b(local: FloatArray | None, fixed: FloatArray | None) -> FloatArray | None:
        if local is None:
            return fixed
        v = np.einsum("kij,kj->ki", C, local)
        return v if fixed is None else np.asarray(fixed, float) + v
    return BeamLoads(
        nodal_forces=in_b(loads.follower_forces, loads.nodal_forces),
        nodal_moments=in_b(loads.follower_moments, loads.nodal_moments),
        distributed_forces=loads.distributed_forces,
        distributed_moments=loads.distributed_moments,
        gravity=loads.gravity,
    )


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
    steady_terms: bool = False,
    force_law: str = "free_stream",
    damping_about: str = "undeformed",
    wake_delay: str = "step",
) -> LinearFlutterSetup:
    """Build the beam, its modes about the chosen state, and the aerodynamic model of ``cfg``.

    ``steady_terms`` (about='deformed', lattice only): the lattice's perturbation terms of the
    steady circulation (:class:`FrequencyVortexLattice` ``steady_terms``), with the equilibrium's
    aerodynamic loads then held as dead loads in the tangent (:func:`dead_loads`) so that their
    turning is counted once. False (default): the steady loads enter only as follower loads.
    ``force_law`` (with ``steady_terms``): the lattice's force law (:class:`FrequencyVortexLattice`
    ``force_law``): "free_stream" (default) or "eq55", the time-domain UVLM's.

    ``equilibrium`` picks the static aeroelastic solver for ``about='deformed'``: "aeroelastic"
    (the project's :func:`flexwing_ros.core.aeroelastic.static.solve_static_aero`, the UVLM of
    core/aero, Aitken relaxation) or "own" (:func:`static_equilibrium` here, this module's lattice).

    ``damping_about``: the state whose modes the config's modal damping is built on. "undeformed"
    (default): the constant damping matrix of the time-domain model (``assembly.build_model``), so
    that the eigenvalues are those of the model the time domain integrates. "equilibrium": built on
    the modes of the state linearized about (the same about the undeformed wing).

    ``wake_delay`` (lattice only): the convection delay of the wake rings'
    strengths (``LatticeSettings.wake_delay``): "step" (default), the image of the time-domain
    UVLM at dt = panel / V; "centroid", closer to its limit dt -> 0.
    """
    if damping_about not in DAMPING_ABOUT:
        raise ValueError(f"`damping_about` must be one of {DAMPING_ABOUT}, got {damping_about!r}")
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
        if steady_terms and aero_model == "vlm":
            loads = dead_loads(beam, q0, loads)
    s_st = station_arc_lengths(cfg)
    model = modal_model(beam, n_modes, s_st, q0, loads,
                        damping_matrix(cfg.wing, beam, q0 if damping_about == "equilibrium" else None))
    if aero_model == "vlm":
        on = steady_terms and about == "deformed"
        aero: FrequencyVortexLattice | StripTheory = _lattice(cfg, model.stations, on,
                                                              force_law if on else "free_stream", wake_delay)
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
    steady_terms: bool = False,
    force_law: str = "free_stream",
    damping_about: str = "undeformed",
    wake_delay: str = "step",
) -> tuple[LinearFlutterSetup, LinearFlutterResult]:
    """Set up (see :func:`setup_linear_flutter`) and sweep ``speeds`` by the p-k method."""
    setup = setup_linear_flutter(cfg, n_modes, about, aero_model, equilibrium_speed, equilibrium, steady_terms,
                                 force_law, damping_about, wake_delay)
    assert cfg.aero is not None
    result = linear_flutter(setup.model, setup.aero, speeds, cfg.aero.density, progress=progress)
    return setup, result


#: speeds of the p-k ramp that carries each root from its natural mode (at a quarter of the speed)
#: to the speed itself about that speed's equilibrium, so that every root keeps its identity
EACH_RAMP = 6
#: relative speed tolerance of the refined crossings about each equilibrium (each evaluation is a
#: static aeroelastic solve: 1e-3 of 18 m/s is 0.02 m/s, well inside the model's other errors)
EACH_XTOL = 1e-3
#: the static tolerance of the equilibria the coupled step is linearized about: 1e-11 of the
#: strains, as tight as the static loop goes in a few more iterations; the Jacobian is that of the
#: equilibrium to this tolerance (the central differences are symmetric about the state)
STEP_MAP_STATIC_TOL = 1e-11


@dataclass(frozen=True)
class EachCrossing:
    """A refined sign change of a tracked branch's damping about each speed's equilibrium."""

    branch: int
    kind: str
    onset: bool  # flutter (g up through 0) or restabilization (g down through 0)
    speed: float | None  # None: the branch was lost inside the bracket (only the bracket is known)
    frequency_hz: float | None
    bracket: tuple[float, float]


@dataclass(frozen=True)
class EachResult:
    """``analyze flutter-linear --about each``: tracked branches, crossings, equilibria."""

    branches: tuple  # linear_each.TrackedBranch
    crossings: tuple[EachCrossing, ...]
    equilibria: tuple[Equilibrium | None, ...]  # per speed (None where the static solve failed)
    density: float

    @property
    def flutter(self) -> EachCrossing | None:
        """The lowest onset."""
        return next((c for c in self.crossings if c.onset), None)

    @property
    def restabilization(self) -> EachCrossing | None:
        """The first restabilization of the flutter branch above its onset."""
        fl = self.flutter
        if fl is None:
            return None
        return next((c for c in self.crossings if not c.onset and c.branch == fl.branch
                     and c.bracket[0] >= fl.bracket[1]), None)


def roots_about_equilibrium(cfg: Config, speed: float, n_modes: int = 5, aero_model: str = "vlm",
                            steady_terms: bool = False, force_law: str = "free_stream",
                            damping_about: str = "undeformed", wake_delay: str = "step"):
    """The p-k roots at ``speed`` about that speed's own static aeroelastic equilibrium, each
    carried by a short p-k ramp from its natural mode (``linear_each.Roots``), and the equilibrium."""
    from ..core.aeroelastic.linear_each import Roots

    assert cfg.aero is not None
    setup = setup_linear_flutter(cfg, n_modes, "deformed", aero_model, float(speed), steady_terms=steady_terms,
                                 force_law=force_law, damping_about=damping_about, wake_delay=wake_delay)
    ramp = np.linspace(0.25 * speed, speed, EACH_RAMP)
    res = linear_flutter(setup.model, setup.aero, ramp, cfg.aero.density)
    Phi = setup.model.shapes  # (m, n)
    roots = Roots(
        speed=float(speed),
        damping=np.array([br.damping[-1] for br in res.branches]),
        frequency_hz=np.array([br.frequency_hz[-1] for br in res.branches]),
        kinds=tuple(br.kind for br in res.branches),
        shapes=np.array([Phi.T @ br.shapes[-1] for br in res.branches]),
    )
    return roots, setup.equilibrium


def roots_of_step_map(cfg: Config, model, speed: float, dt: float, subiterations: int = 3,  # type: ignore[no-untyped-def]
                      n_modes: int = 5):
    """The roots at ``speed`` as the eigenvalues of the time-domain coupled step linearized about
    that speed's static aeroelastic equilibrium (:class:`~flexwing_ros.core.aeroelastic.step_map.StepMap`),
    as ``linear_each.Roots`` (g = 2 Re(s) / Im(s), s = ln(mu) / dt), and the equilibrium.

    The step has a root for every structural mode and many for the UVLM's circulations; the
    ``n_modes`` kept are those that continue the equilibrium's first natural modes (the beam's
    tangent there under its loads, as the p-k model's basis): the one-to-one assignment of the
    structural roots (a share in the strains and rates above 1e-3 of the largest) to the natural
    modes that maximizes the summed MAC of their strain shapes. Each root is labelled with its
    natural mode's kind."""
    from ..core.aeroelastic.linear_each import Roots, mac
    from ..core.beam import modal_analysis

    eq, modes, structural = _step_modes(model, speed, dt, subiterations)
    natural = modal_analysis(model.beam, eq.q, eq.loads, n_modes=n_modes)
    M = mac(natural.shapes, modes.shapes[structural])
    rows, cols = scipy.optimize.linear_sum_assignment(-M)
    m, n = natural.shapes.shape
    damping, freq = np.full(m, np.nan), np.full(m, np.nan)
    shapes = np.zeros((m, n), complex)
    # The best one-to-one match is kept whatever its MAC: past the onset the flutter root mixes
    # torsion with flap bending (on meng2021 at 19 m/s its MAC with the natural torsion mode is
    # 0.18, the next best far lower), and the tracking across speeds, by the MAC of the roots'
    # own shapes, judges the match. A natural mode left without a root (fewer structural roots
    # than modes) is NaN: the tracking counts it as lost.
    for r, c in zip(rows, cols):
        j = structural[c]
        damping[r], freq[r], shapes[r] = modes.damping[j], modes.frequency_hz[j], modes.shapes[j]
    return Roots(float(speed), damping, freq, tuple(natural.kinds), shapes), eq


def _step_modes(model, speed: float, dt: float, subiterations: int):  # type: ignore[no-untyped-def]
    """The equilibrium at ``speed`` (to :data:`STEP_MAP_STATIC_TOL`), the oscillatory eigenvalues
    of the coupled step linearized about it (``step_map.discrete_modes``), and the indices of the
    structural ones: a share in the strains and rates above 1e-3 of the largest (the UVLM's own
    roots have none to round-off)."""
    from ..core.aeroelastic import CoupledStepper, solve_static_aero
    from ..core.aeroelastic.step_map import StepMap, discrete_modes

    res = solve_static_aero(model, float(speed), tol=STEP_MAP_STATIC_TOL)
    stepper = CoupledStepper(model, float(speed), dt, subiterations=subiterations)
    sm = StepMap(stepper, stepper.initial_state(res.q))
    modes = discrete_modes(sm.jacobian(), sm)
    structural = np.flatnonzero(modes.participation > 1e-3 * modes.participation.max())
    return _equilibrium(model, res, speed), modes, structural


def run_linear_flutter_each(
    cfg: Config,
    speeds: FloatArray,
    n_modes: int = 5,
    aero_model: str = "vlm",
    progress: Callable[[int, int], None] | None = None,
    refine: bool = True,
    steady_terms: bool = False,
    force_law: str = "free_stream",
    damping_about: str = "undeformed",
    wake_delay: str = "step",
    method: str = "pk",
    dt: float | None = None,
    subiterations: int = 3,
) -> EachResult:
    """p-k about each speed's own static aeroelastic equilibrium, the roots tracked across speeds by
    their shapes (``linear_each.track``), and each sign change of a branch's damping refined by
    Brent's method on g(V) (a fresh equilibrium at every trial speed; the root matched to the
    branch by MAC).

    ``method="state-space"``: the roots are instead the eigenvalues of the time-domain coupled
    step (time step ``dt``, default ``run.dt``, and ``subiterations`` predictor-corrector passes)
    linearized about each equilibrium (:func:`roots_of_step_map`); ``n_modes`` roots are kept.
    """
    if method not in EACH_METHODS:
        raise ValueError(f"`method` must be one of {EACH_METHODS}, got {method!r}")
    if method == "state-space":
        step = float(cfg.run.dt if dt is None else dt)
        model = build_model(cfg)

        def roots_at(v: float):  # type: ignore[no-untyped-def]
            return roots_of_step_map(cfg, model, v, step, subiterations, n_modes)
    else:
        def roots_at(v: float):  # type: ignore[no-untyped-def]
            return roots_about_equilibrium(cfg, v, n_modes, aero_model, steady_terms, force_law, damping_about,
                                           wake_delay)

    from ..core.aeroelastic.linear_each import MAC_MIN, Roots, crossings, mac, track

    assert cfg.aero is not None
    V = np.asarray(speeds, float)
    all_roots: list[Roots] = []
    eqs: list[Equilibrium | None] = []
    m = None
    for i, v in enumerate(V):
        try:
            roots, eq = roots_at(float(v))
        except ConvergenceError as exc:  # past divergence, or a static solve that fails
            log.warning("no static aeroelastic equilibrium at %g m/s (%s): no roots there", v, exc)
            if m is None:
                raise
            n = all_roots[-1].shapes.shape[1]
            roots = Roots(float(v), np.full(m, np.nan), np.full(m, np.nan), all_roots[-1].kinds,
                          np.zeros((m, n), complex))
            eq = None
        m = roots.damping.size
        all_roots.append(roots)
        eqs.append(eq)
        if progress is not None:
            progress(i + 1, V.size)
    branches = track(all_roots)
    refined = []
    for c in crossings(branches):
        br = branches[c.branch]
        if not c.tracked:  # lost in between: no interpolation across it
            refined.append(EachCrossing(c.branch, c.kind, c.onset, None, None, (c.low, c.high)))
            continue
        k = int(np.searchsorted(br.speed, c.low))
        ref_shape = br.shapes[k]

        seen: dict[float, tuple[float, float, float]] = {}  # each trial speed's solve, once

        def matched(v: float, ref: ComplexArray = ref_shape,
                    seen: dict[float, tuple[float, float, float]] = seen) -> tuple[float, float, float]:
            if v not in seen:  # brentq's answer is its last trial speed: its frequency needs no new solve
                r, _ = roots_at(v)
                M = mac(ref, r.shapes)[0]
                j = int(np.argmax(M))
                seen[v] = (float(r.damping[j]), float(r.frequency_hz[j]), float(M[j]))
            return seen[v]

        speed, freq = None, None
        if refine:
            try:
                speed = scipy.optimize.brentq(lambda v: matched(v)[0], c.low, c.high, xtol=EACH_XTOL * c.low)
                g, freq, quality = matched(speed)
                if quality < MAC_MIN:
                    speed = None
            except (ValueError, ConvergenceError):
                speed = None
        if speed is None:  # not refined: the linear interpolation between the bracketing speeds
            g0, g1 = br.damping[k], br.damping[k + 1]
            w = -g0 / (g1 - g0)
            speed = c.low + w * (c.high - c.low)
            freq = float(br.frequency_hz[k] + w * (br.frequency_hz[k + 1] - br.frequency_hz[k]))
        refined.append(EachCrossing(c.branch, c.kind, c.onset, float(speed), float(freq), (c.low, c.high)))
    return EachResult(branches, tuple(refined), tuple(eqs), cfg.aero.density)


def each_result_json(result: EachResult) -> dict[str, object]:
    """The JSON document of ``analyze flutter-linear --about each`` (the keys of the fixed-state
    analysis where they apply, plus the restabilization, the crossings and the equilibria)."""
    fl, rs = result.flutter, result.restabilization
    return {
        "flutter_speed": None if fl is None else fl.speed,
        "flutter_frequency_hz": None if fl is None else fl.frequency_hz,
        "flutter_branch": None if fl is None else fl.branch,
        "flutter_bracket": None if fl is None else list(fl.bracket),
        "restabilization_speed": None if rs is None else rs.speed,
        "restabilization_frequency_hz": None if rs is None else rs.frequency_hz,
        "restabilization_bracket": None if rs is None else list(rs.bracket),
        "crossings": [{"branch": c.branch, "kind": c.kind, "onset": c.onset, "speed": c.speed,
                       "frequency_hz": c.frequency_hz, "bracket": list(c.bracket)} for c in result.crossings],
        "damping_convention": "g = 2 Re(s) / Im(s) (p-k, Nastran); g ~ 2 zeta",
        "about": "each",
        "density": result.density,
        "branches": [{"mode": br.index, "kind": br.kind, "speed": br.speed.tolist(), "damping": br.damping.tolist(),
                      "frequency_hz": br.frequency_hz.tolist(), "mac": br.mac.tolist(),
                      "tracking_lost_at": br.lost_at()} for br in result.branches],
        "equilibria": [None if eq is None else {"speed": eq.speed, "iterations": eq.iterations,
                                                "tip_displacement": eq.tip_displacement.tolist()}
                       for eq in result.equilibria],
    }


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



#: relative speed tolerance of :func:`state_space_boundary` (the boundary under dt refinement moves
#: by 0.05-0.2 m/s per halving: 1e-5 of 18 m/s, 2e-4 m/s, keeps the observed order clean)
STATE_SPACE_XTOL = 1e-5


def least_stable_root(cfg: Config, model, speed: float, dt: float, subiterations: int = 3) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """(growth rate 1/s, frequency Hz) of the least stable structural eigenvalue of the coupled step
    linearized about the static equilibrium at ``speed``: the mode a time-domain probe sees grow
    first (structural as :func:`_step_modes` says)."""
    _, modes, structural = _step_modes(model, speed, dt, subiterations)
    i = structural[int(np.argmax(modes.growth_rate[structural]))]
    return float(modes.growth_rate[i]), float(modes.frequency_hz[i])


def state_space_boundary(cfg: Config, low: float, high: float, dt: float, subiterations: int = 3,
                         progress: Callable[[float, float], None] | None = None) -> dict[str, object]:
    """The speed in [low, high] where the least stable structural eigenvalue of the linearized
    coupled step (:func:`least_stable_root`) reaches the unit circle, by Brent's method to
    :data:`STATE_SPACE_XTOL`: the time domain's flutter boundary at this dt without a transient
    or a fit. ``{"speed", "frequency_hz", "dt", "subiterations", "evaluations"}``; speed None
    (with ``reason``) when [low, high] does not bracket a sign change."""
    model = build_model(cfg)
    seen: dict[float, tuple[float, float]] = {}

    def rate(v: float) -> float:
        if v not in seen:
            seen[v] = least_stable_root(cfg, model, v, dt, subiterations)
            if progress is not None:
                progress(v, seen[v][0])
        return seen[v][0]

    out: dict[str, object] = {"dt": dt, "subiterations": subiterations, "bracket": [low, high]}
    a, b = rate(low), rate(high)
    if not (a < 0 < b):
        out.update(speed=None, frequency_hz=None, evaluations=len(seen),
                   reason=f"the least stable growth rate is {a:+.3g} 1/s at {low:g} m/s and {b:+.3g} at {high:g}: "
                          "no onset bracketed")
        return out
    v = float(scipy.optimize.brentq(rate, low, high, xtol=STATE_SPACE_XTOL * low))
    rate(v)  # brentq's answer is its last trial speed: seen already, as a rule
    out.update(speed=v, frequency_hz=seen[v][1], evaluations=len(seen))
    return out


__all__ = [
    "AERO_MODELS",
    "EachResult",
    "each_result_json",
    "run_linear_flutter_each",
    "Equilibrium",
    "LinearFlutterSetup",
    "aeroelastic_equilibrium",
    "result_json",
    "run_linear_flutter",
    "setup_linear_flutter",
    "state_space_boundary",
    "least_stable_root",
    "roots_of_step_map",
    "static_equilibrium",
    "steady_nodal_loads",
]
