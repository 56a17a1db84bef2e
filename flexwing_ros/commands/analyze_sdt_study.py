"""``flexwing analyze sdt-study``: the SDT accuracy study; regenerates docs/sdt.md.

The study itself is :mod:`flexwing_ros.campaign.sdt_study` (sections A-F) and
:mod:`flexwing_ros.campaign.sdt_gust` (section G, the tunnel graph); this module parses the
command line, runs them and writes the report, the figures and the JSON.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from flexwing_ros.commands.units import with_units
from flexwing_ros.outputs import write_json
from flexwing_ros.config import DEFAULT_CONFIG, load_config


def register(analyses: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``flexwing analyze sdt-study``."""
    p = analyses.add_parser("sdt-study", help="SDT accuracy study; regenerates docs/sdt.md")
    _add_args(p)
    p.set_defaults(func=run)


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("docs/sdt.md"), help="markdown file to write")
    p.add_argument("--json", type=Path, default=None, help="write the raw results as JSON")
    p.add_argument("--quick", action="store_true", help="thinned grids (seconds instead of a minute)")
    p.add_argument("--plots", type=Path, default=None, help="write figures (PNG) into this directory")
    p.add_argument("--gust-config", type=Path, default=DEFAULT_CONFIG,
                   help="config of the gust case (section G; the coupled tunnel graph at each of 1, 2, 3 Hz)")
    p.add_argument("--no-gust", action="store_true", help="skip the gust case (section G)")
    p.add_argument("--workers", type=int, default=1,
                   help="Dask workers for the gust case's tunnel runs, one frequency each (default 1: one by one "
                        "in this process; the result is the same)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the gust case's frequencies on this Dask scheduler")


def run(args: argparse.Namespace) -> int:
    """Run the study (the paper's spar: the default config's ``wing.spar``) and write its outputs."""
    from flexwing_ros.campaign.sdt_study import Spar, render_markdown, run_study, write_figures
    from flexwing_ros.errors import UsageError

    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    res = run_study(Spar.from_config(load_config(DEFAULT_CONFIG)), quick=args.quick)
    if not args.no_gust:
        from flexwing_ros.campaign.sdt_gust import gust_case_study

        g0 = time.perf_counter()
        res.gust = gust_case_study(
            args.gust_config, frequencies=(2.0,) if args.quick else (1.0, 2.0, 3.0),
            gust_duration=0.5 if args.quick else 3.0, noise_pm=(1.0,) if args.quick else (0.0, 1.0, 5.0),
            progress=lambda f: print(f"sdt-study: gust case {f:g} Hz done", flush=True),
            workers=args.workers, scheduler=args.scheduler,
        )
        res.elapsed_s += time.perf_counter() - g0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render_markdown(res))
    if args.plots is not None:
        for path in write_figures(res, args.plots):
            print(f"sdt-study: wrote {path}")
    write_json(args.json, with_units(res.to_json()))
    c = next(r for r in res.noise if r["noise_pm"] == 1.0 and r["method"] == "curvature")
    print(f"sdt-study: wrote {args.out} ({res.elapsed_s:.0f} s); paper layout, 20 % elliptic, 1 pm: tip RMS {c['tip_rms']:.3f} % (curvature)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """The study's command line on its own (``flexwing analyze sdt-study`` is the same)."""
    p = argparse.ArgumentParser(prog="flexwing analyze sdt-study", description=__doc__.splitlines()[0])
    _add_args(p)
    return run(p.parse_args(argv))
