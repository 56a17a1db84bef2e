"""Speed of the rig's core objects per call (printed, never asserted).

Each figure is the median of repeated timings; the ratio is against the coupled time step
(2 ms of simulated time, the paper's dt), i.e. the share of a real-time budget one call takes.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from flexwing_ros.core.beam import BeamSections, StrainBeam
from flexwing_ros.core.rig.adxl345 import Adxl345, Adxl345Settings, specific_force
from flexwing_ros.core.rig.fbg import FbgInterrogator, FbgSettings
from flexwing_ros.core.rig.gust_generator import GustGenerator, GustSettings, discrete_vortex_gust, gust_coefficient
from flexwing_ros.core.rig.sdt import METHODS, SdtSettings, ShapeSensing

DT = 2e-3


def median_time(fn: Callable[[], object], repeat: int = 200) -> float:
    """Median wall time of fn() over `repeat` calls, s."""
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def row(name: str, seconds: float) -> None:
    print(f"{name:<52s} {1e6 * seconds:10.1f} us   {seconds / DT:7.4f} of a 2 ms step")


def main() -> None:
    span, n = 0.9, 16
    edges = np.linspace(0.0, span, n + 1)
    strains = np.zeros((n, 6))
    strains[:, 4] = -0.5 * (span - 0.5 * (edges[1:] + edges[:-1]))
    fbg = FbgInterrogator(FbgSettings(strain_field="element"), span)
    st = fbg.initial_state()
    row("FBG surface strains + scan (16 elements, 5 gratings)", median_time(lambda: fbg.step(st, 0.0, strains, edges)))
    fbg_lin = FbgInterrogator(FbgSettings(strain_field="linear"), span)
    row("FBG, strain_field=linear", median_time(lambda: fbg_lin.step(st, 0.0, strains, edges)))

    adxl = Adxl345(Adxl345Settings())
    ast = adxl.initial_state()
    g = np.array([9.81, 0.0, 0.0])
    row("ADXL345 specific_force", median_time(lambda: specific_force(np.zeros(3), np.eye(3), np.ones(3), np.ones(3), np.ones(3), np.full(3, 0.01), g)))
    row("ADXL345 step (filter + sample)", median_time(lambda: adxl.step(ast, 0.0, np.ones(3))))
    beam = StrainBeam(BeamSections.uniform(span, n, EA=None, GA2=None, GA3=None, GJ=1.0, EI2=2.0, EI3=3.0, mass=0.5))
    q = np.full(beam.n_dof, 0.01)
    s_sensor = np.array([0.6])
    row("StrainBeam.kinematics_at 2/3 span (16 elements)", median_time(lambda: beam.kinematics_at(q, q, q, s_sensor)))

    lay = fbg.layout
    eps = fbg.surface_strains(strains, edges)
    for m in METHODS:
        sdt = ShapeSensing(SdtSettings(method=m, output_stations=20), span, lay.stations, lay.y_face, lay.z_face)
        row(f"SDT reconstruct, {m} (5 gratings, 20 outputs)", median_time(lambda sdt=sdt: sdt.reconstruct(eps)))
    lay2 = FbgInterrogator(FbgSettings(strain_field="element", faces=("flap+", "edge+"), channels=2), span).layout
    sdt3 = ShapeSensing(SdtSettings(output_stations=20), span, lay2.stations, lay2.y_face, lay2.z_face)
    eps3 = lay2.z_face * -0.3 - lay2.y_face * 0.01
    row("SDT reconstruct, curvature, flap + edge (3-D)", median_time(lambda: sdt3.reconstruct(eps3), 50))

    gen = GustGenerator(GustSettings(), 14.0)
    gst = gen.initial_state()
    gen.transfer()
    state = [gst]

    def gust_step() -> None:
        state[0], _ = gen.step(state[0], state[0].t + DT)

    row("gust generator step (servo 15 Hz, 2 ms)", median_time(gust_step))
    t0 = time.perf_counter()
    discrete_vortex_gust(14.0, 2.0)
    t_dvm = time.perf_counter() - t0
    t0 = time.perf_counter()
    gust_coefficient.__wrapped__(14.0, 2.0)
    t_th = time.perf_counter() - t0
    print(f"A_g, vortex simulation (once per speed and frequency): {t_dvm:.3f} s; closed form: {1e3 * t_th:.1f} ms; ratio {t_dvm / t_th:.0f}")


if __name__ == "__main__":
    main()
