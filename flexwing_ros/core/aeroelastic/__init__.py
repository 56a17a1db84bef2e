"""Aeroelastic coupling of the strain-based beam and the UVLM (the paper's sections 2.3-2.4, 4).

* :mod:`.mapping`: lattice from beam nodes (Eq. 56) and resultant-preserving load transfer (Eqs. 57-58);
* :mod:`.coupling`: the aerodynamic half (:class:`AeroPart`) and the structural half
  (:class:`StructurePart`) of a coupled step, exchanging :class:`WingKinematics` and :class:`AeroLoads`;
* :mod:`.model`: :class:`AeroelasticModel`, the beam, layout, UVLM settings, gravity and damping;
* :mod:`.static`: static aeroelastic equilibrium (:func:`solve_static_aero`, Aitken relaxation,
  optional small-displacement structure);
* :mod:`.dynamic`: the loosely coupled time stepping (:class:`CoupledStepper`, explicit
  :class:`CoupledState`, ``step(state) -> CoupledStepResult``);
* :mod:`.flutter`: the time-domain nonlinear flutter boundary; :mod:`.gust_response`: gust response;
* :mod:`.lco`: limit cycles against speed (up and down sweeps), their classification (limit cycle,
  decay, growth, bursts; super- or subcritical, hysteresis) and the model's validity along them;
* :mod:`.signals`, :mod:`.boundary`: growth rates, harmonic amplitudes, bracketing;
  :mod:`.tracking`: the unstable mode followed across the probes, its crossing interpolated on it alone.
"""

from .boundary import BoundaryResult, Probe, find_boundary, tracked_boundary
from .coupling import AeroLoads, AeroPart, StructurePart, WingKinematics
from .dynamic import CoupledState, CoupledStepper, CoupledStepResult, History, run_transient
from .flutter import FlutterProbe, FlutterResult, FlutterSettings, flutter_boundary, run_probe
from .gust_response import CURVATURE_STATIONS, GustCase, curvature_at, gust_response
from .mapping import ChordwiseLayout, StripTransfer, surface_grid, transfer_loads
from .model import STREAM_DIRECTION, AeroelasticModel
from .signals import GrowthEstimate, Harmonic, dominant_frequency, growth_rate, harmonic_at, spectrum
from .static import LinearStructure, StaticAeroResult, pitch_angle, solve_static_aero
from .tracking import TrackedCrossing, track_crossing

__all__ = [
    "CURVATURE_STATIONS", "STREAM_DIRECTION", "AeroLoads", "AeroPart", "AeroelasticModel", "BoundaryResult",
    "ChordwiseLayout", "CoupledState", "CoupledStepResult", "CoupledStepper", "FlutterProbe", "FlutterResult",
    "FlutterSettings", "GrowthEstimate", "GustCase", "Harmonic", "History", "LinearStructure", "Probe",
    "StaticAeroResult", "StripTransfer", "StructurePart", "TrackedCrossing", "WingKinematics", "curvature_at", "dominant_frequency",
    "find_boundary", "flutter_boundary", "growth_rate", "gust_response", "harmonic_at", "pitch_angle",
    "run_probe", "run_transient", "solve_static_aero", "spectrum", "surface_grid", "track_crossing", "tracked_boundary",
    "transfer_loads",
]
