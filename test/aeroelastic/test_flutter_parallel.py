"""The flutter scan in worker processes gives the serial search's probes, in its order, bit for bit.

The core search takes any ``submit`` returning futures: the core tests run it on a forked
concurrent.futures pool (the fakes below are module attributes the forked workers inherit); the
command line runs it on Dask (``analyze flutter --workers 2``)."""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import multiprocessing

import numpy as np
import pytest
from wings import tunnel_wing

import flexwing_ros.core.aeroelastic.flutter as fl
from flexwing_ros.core.aeroelastic import FlutterSettings
from flexwing_ros.errors import ConvergenceError

FORK = "fork" in multiprocessing.get_all_start_methods()

# The coarse alpha-0 wing without gravity flutters near 31 m/s, stable at 22 and unstable at 36 m/s
# with these settings (test_flutter_gust.py): a scan from 22 m/s in 7 m/s steps probes 22 and 29
# (stable) and 36 (unstable), with 43 m/s started ahead in the second worker and discarded; the
# refinement then narrows 29-36 in this process.
SETTINGS = FlutterSettings(duration=1.2, dt=0.004, skip=0.2, disturbance=0.02)


def _probe(model, v, settings, static):  # noqa: ANN001, ANN202 - looked up in the worker: sees the fakes
    return fl.probe_from_static(model, v, settings, static)


@contextlib.contextmanager
def _forked_submit(model, workers: int):  # noqa: ANN001, ANN202
    """``submit`` on a forked pool of ``workers`` processes (None for the serial search)."""
    if workers == 1:
        yield None
        return
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
        yield lambda v, st, static: pool.submit(_probe, model, v, st, static)


def _search(workers: int, submitted: list | None = None):  # noqa: ANN202
    m = tunnel_wing(alpha_deg=0.0, damping_ratio=0.01)
    with _forked_submit(m, workers) as submit:
        spy = None if submit is None else (lambda v, st, static: submitted.append(v) or submit(v, st, static))
        return fl.flutter_boundary(m, 22.0, 44.0, SETTINGS, tolerance=1.0, max_probes=2, scan_step=7.0,
                                   workers=workers, submit=spy)


def _same_probe(a: fl.FlutterProbe, b: fl.FlutterProbe) -> None:
    assert a.probe == b.probe and a.probe.extra == b.probe.extra
    assert a.signal == b.signal and a.rates == b.rates and a.frequencies == b.frequencies
    np.testing.assert_array_equal(a.static.q, b.static.q)
    for name in ("t", "tip_displacement", "tip_twist", "curvature_flap", "lift"):
        np.testing.assert_array_equal(getattr(a.history, name), getattr(b.history, name))
    assert a.history.newton_iterations == b.history.newton_iterations and a.history.failure == b.history.failure
    np.testing.assert_array_equal(a.amplitude, b.amplitude)


@pytest.mark.skipif(not FORK, reason="the core test's pool forks its workers")
def test_parallel_scan_equals_serial():
    calls: list[float] = []
    serial = _search(1)
    parallel = _search(2, calls)
    assert calls == [22.0, 29.0, 36.0, 43.0]  # the scan did run in processes, 43 ahead of 36
    speeds = [p.probe.speed for p in serial.probes]
    assert speeds[:3] == [22.0, 29.0, 36.0] and 43.0 not in speeds  # the premise: 36 is the first unstable
    assert [p.probe.speed for p in parallel.probes] == speeds
    for a, b in zip(serial.probes, parallel.probes):
        _same_probe(a, b)
    assert serial.boundary == parallel.boundary
    assert serial.boundary.speed is not None and 29.0 < serial.boundary.speed < 36.0
    np.testing.assert_array_equal(serial.lco_amplitude, parallel.lco_amplitude)
    assert (serial.lco_speed, serial.lco_saturated) == (parallel.lco_speed, parallel.lco_saturated)


def test_cli_flutter_workers_give_the_same_json(run_cli, tmp_path):
    docs = []
    for w in ("1", "2"):
        out = tmp_path / f"f{w}.json"
        code, stdout, _ = run_cli("analyze", "flutter", "config/meng2021.yaml", "--speeds", "10", "12", "--duration",
                                  "0.6", "--dt", "0.005", "--skip", "0.1", "--max-probes", "1", "--scan-step", "1",
                                  "--workers", w, "--json", out)
        assert code == 0, stdout
        doc = json.loads(out.read_text())
        for k in ("search_wall_time", "wall_time", "workers"):
            doc.pop(k, None)
        for p in doc["probes"]:
            p.pop("wall_time")
        docs.append(doc)
    assert docs[0] == docs[1]
    assert [p["speed"] for p in docs[0]["probes"]] == [10.0, 11.0, 12.0]


def test_cli_rejects_zero_workers(run_cli):
    code, _, err = run_cli("analyze", "flutter", "config/meng2021.yaml", "--speeds", "10", "12", "--workers", "0")
    assert code == 2 and "--workers" in err


def test_more_workers_need_somewhere_to_run():
    with pytest.raises(ValueError, match="needs `submit`"):
        fl.flutter_boundary(None, 14.0, 30.0, SETTINGS, scan_step=1.0, workers=2)  # type: ignore[arg-type]


def test_cli_gust_workers_give_the_same_json(run_cli, tmp_path):
    docs = []
    for w in ("1", "2"):
        out = tmp_path / f"g{w}.json"
        code, stdout, _ = run_cli("analyze", "gust", "config/meng2021.yaml", "--speed", "12", "--frequencies", "3", "4",
                                  "--duration", "0.7", "--dt", "0.005", "--workers", w, "--json", out)
        assert code == 0, stdout
        doc = json.loads(out.read_text())
        for c in doc["cases"]:
            c.pop("wall_time")
        docs.append(doc)
    assert docs[0] == docs[1]
    assert [c["frequency_hz"] for c in docs[0]["cases"]] == [3.0, 4.0]


def _fake_search(monkeypatch: pytest.MonkeyPatch, workers: int, static_fails_from: float):  # noqa: ANN202
    """The search with a fake probe (growth > 0 from 20 m/s) whose static solve fails from a speed
    on; the fakes are module attributes, so the forked workers see them too."""
    import types

    def fake_static(model, v, q0=None):  # noqa: ANN001, ANN202
        if v >= static_fails_from:
            raise ConvergenceError(f"no static equilibrium at {v} m/s")
        return types.SimpleNamespace(q=np.array([v]))

    def fake_transient(model, v, settings, static, callback=None):  # noqa: ANN001, ANN202
        g = v - 19.5
        p = fl.Probe(v, g, 7.5, {"signal": "tip_uz", "rates": {"tip_uz": g}, "frequencies": {"tip_uz": 7.5}})
        h = types.SimpleNamespace(t=np.linspace(0, 3, 10), tip_displacement=np.zeros((10, 3)), wall_time=0.0)
        return fl.FlutterProbe(p, "tip_uz", {"tip_uz": g}, {"tip_uz": 7.5}, static, h, np.zeros(3))

    monkeypatch.setattr(fl, "solve_static_aero", fake_static)
    monkeypatch.setattr(fl, "probe_from_static", fake_transient)
    with _forked_submit(None, workers) as submit:
        return fl.flutter_boundary(None, 14.0, 30.0, SETTINGS, tolerance=0.05, scan_step=1.0,  # type: ignore[arg-type]
                                   workers=workers, submit=submit)


@pytest.mark.skipif(not FORK, reason="the core test's pool forks its workers")
def test_a_failure_only_ahead_of_the_first_unstable_speed_is_never_seen(monkeypatch):
    # 21 m/s is solved ahead while 20 (the first unstable) runs; the serial scan never reaches it
    serial = _fake_search(monkeypatch, 1, 21.0)
    parallel = _fake_search(monkeypatch, 2, 21.0)
    assert [p.probe for p in parallel.probes] == [p.probe for p in serial.probes]
    assert parallel.boundary == serial.boundary and serial.boundary.speed == pytest.approx(19.5)


@pytest.mark.skipif(not FORK, reason="the core test's pool forks its workers")
def test_a_failure_the_serial_scan_reaches_is_raised_alike(monkeypatch):
    with pytest.raises(ConvergenceError, match="17.0 m/s"):
        _fake_search(monkeypatch, 1, 17.0)
    with pytest.raises(ConvergenceError, match="17.0 m/s"):
        _fake_search(monkeypatch, 2, 17.0)
