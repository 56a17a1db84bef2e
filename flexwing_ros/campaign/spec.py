"""The campaign file: what to run, over which values, and what to tabulate.

A campaign is a base config, one analysis with its options, and a set of cases: the full
factorial of ``grid`` times the ``sample`` draws (Latin hypercube or Monte Carlo, seeded). Each
case is the base config with the case's values applied at their dotted key paths, validated as a
config file is; a key path that starts with ``args.`` sets an option of the analysis instead.

Each case has a stable id: a hash of its resolved config and analysis options, so the same file
gives the same ids on any machine, and ``--resume`` recognises the cases already done. A case that
does not set ``run.seed`` itself runs with a seed derived from its id (never from the worker).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from flexwing_ros.config import (
    config_from_dict,
    load_config,
    non_default,
    parse_yaml,
    read_config_text,
    safe_name,
    to_dict,
)
from flexwing_ros.errors import ConfigError

#: The analyses a campaign can run, and the command line each stands for.
ANALYSES: dict[str, tuple[str, ...]] = {
    "run": ("run",),
    "compare": ("run", "compare"),
    "static-aero": ("analyze", "static-aero"),
    "flutter": ("analyze", "flutter"),
    "flutter-linear": ("analyze", "flutter-linear"),
    "gust": ("analyze", "gust"),
    "modal": ("analyze", "modal"),
}
SAMPLING = ("latin_hypercube", "monte_carlo")
TOP_KEYS = ("name", "base", "analysis", "args", "grid", "sample", "outputs", "keep_bags")
#: Options the engine sets itself for every case.
RESERVED_ARGS = ("json", "out", "plots", "workers", "config")
#: Cases a campaign may hold (a larger study is several campaigns, or a cluster of its own).
MAX_CASES = 100_000
ARGS_PREFIX = "args."


@dataclasses.dataclass(frozen=True)
class Case:
    """One case: its place in the campaign, its swept values, and what it runs (or why it can't)."""

    index: int
    values: dict[str, Any]
    case_id: str
    config: dict[str, Any] | None  # the resolved config as plain data; None when invalid
    args: dict[str, Any]
    error: str | None = None  # why the case is invalid

    @property
    def valid(self) -> bool:
        return self.error is None


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A validated campaign file."""

    name: str
    source: Path
    base: Path
    analysis: str
    args: dict[str, Any]
    grid: dict[str, list[Any]]
    sample: dict[str, Any] | None
    outputs: tuple[str, ...]
    keep_bags: bool

    @property
    def swept(self) -> list[str]:
        """The swept key paths, grid first, in file order."""
        ranges = list(self.sample["ranges"]) if self.sample else []
        return list(self.grid) + [k for k in ranges if k not in self.grid]


def _fail(source: Path, message: str, path: str = "") -> ConfigError:
    return ConfigError(f"{source}: {path + ': ' if path else ''}{message}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _has_path(data: Any, dotted: str) -> bool:
    """Whether ``dotted`` names a value of the resolved config (a number indexes a list; a name
    under a list, such as ``wing.section.GJ`` of a wing of several sections, names it in each)."""
    parts = dotted.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        if isinstance(node, list):
            if part.isdigit():
                if int(part) >= len(node):
                    return False
                node = node[int(part)]
                continue
            return bool(node) and all(_has_path(item, ".".join(parts[i:])) for item in node)
        if not isinstance(node, Mapping) or part not in node:
            return False
        node = node[part]
    return True


def _set_path(data: Any, dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if part.isdigit():
                node = node[int(part)]
                continue
            for item in node:
                _set_path(item, ".".join(parts[i:]), value)
            return
        if not isinstance(node.get(part), (dict, list)):
            node[part] = {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        if last.isdigit():
            node[int(last)] = value
        else:
            for item in node:
                item[last] = value
    else:
        node[last] = value


def _check_key(source: Path, base_data: Mapping[str, Any], key: Any, where: str) -> str:
    if not isinstance(key, str) or not key:
        raise _fail(source, f"expected a dotted key path (e.g. tunnel.speed), got {key!r}", where)
    if key.startswith(ARGS_PREFIX):
        name = key[len(ARGS_PREFIX):]
        if not name or name.replace("_", "-") in RESERVED_ARGS:
            raise _fail(source, f"{key!r} is set by the campaign for every case", f"{where}.{key}")
        return key
    if not _has_path(base_data, key):
        raise _fail(source, f"not a config key (see `flexwing config schema`)", f"{where}.{key}")
    return key


def _check_range(source: Path, spec: Any, where: str) -> dict[str, list[float]]:
    if isinstance(spec, list):
        spec = {"uniform": spec}
    if not isinstance(spec, Mapping) or len(spec) != 1:
        raise _fail(source, "expected [low, high], {uniform: [low, high]} or {normal: [mean, std]}", where)
    (kind, pair), = spec.items()
    if kind not in ("uniform", "normal"):
        raise _fail(source, f"unknown distribution {kind!r}: uniform or normal", where)
    if not (isinstance(pair, list) and len(pair) == 2 and all(_is_number(v) for v in pair)):
        raise _fail(source, f"expected two numbers, got {pair!r}", f"{where}.{kind}")
    a, b = float(pair[0]), float(pair[1])
    if kind == "uniform" and not a < b:
        raise _fail(source, f"expected low < high, got [{a:g}, {b:g}]", f"{where}.{kind}")
    if kind == "normal" and not b > 0:
        raise _fail(source, f"the standard deviation must be > 0, got {b:g}", f"{where}.{kind}")
    return {kind: [a, b]}


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file.

    Raises:
        ConfigError: one line naming the file and the key path, for anything wrong in the file
            itself (a case whose values make an invalid config is not an error here: it is
            reported as an invalid case and the others run).
    """
    source = Path(path)
    data = parse_yaml(read_config_text(source).replace("\t", "  "), str(source))
    if not isinstance(data, Mapping):
        raise _fail(source, "expected a mapping at the top level")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise _fail(source, f"unknown key (expected one of {', '.join(TOP_KEYS)})", str(unknown[0]))
    name = data.get("name", source.stem)
    if not isinstance(name, str) or safe_name(name):
        raise _fail(source, f"expected a file-safe name, got {name!r}", "name")
    if "base" not in data or not isinstance(data["base"], str):
        raise _fail(source, "required: the config the cases start from, relative to this file", "base")
    base = (source.parent / data["base"]).resolve()
    try:
        base_cfg = load_config(base)
    except ConfigError as exc:
        raise _fail(source, str(exc), "base") from None
    base_data = to_dict(base_cfg)
    analysis = data.get("analysis")
    if analysis not in ANALYSES:
        raise _fail(source, f"expected one of {', '.join(ANALYSES)}, got {analysis!r}", "analysis")
    args = data.get("args") or {}
    if not isinstance(args, Mapping) or not all(isinstance(k, str) for k in args):
        raise _fail(source, "expected a mapping of the analysis' options (its CLI flags without --)", "args")
    for key in args:
        if key.replace("_", "-") in RESERVED_ARGS:
            raise _fail(source, "set by the campaign for every case", f"args.{key}")
    grid = data.get("grid") or {}
    if not isinstance(grid, Mapping):
        raise _fail(source, "expected a mapping of key paths to lists of values", "grid")
    checked_grid: dict[str, list[Any]] = {}
    for key, values in grid.items():
        key = _check_key(source, base_data, key, "grid")
        if not isinstance(values, list) or not values:
            raise _fail(source, "expected a non-empty list of values", f"grid.{key}")
        checked_grid[key] = list(values)
    sample = data.get("sample")
    if sample is not None:
        sample = _check_sample(source, base_data, sample)
        clash = [k for k in sample["ranges"] if k in checked_grid]
        if clash:
            raise _fail(source, "swept by grid already", f"sample.ranges.{clash[0]}")
    outputs = data.get("outputs") or []
    if not isinstance(outputs, list) or not all(isinstance(o, str) and o for o in outputs):
        raise _fail(source, "expected a list of JSON keys of the analysis (dotted paths allowed)", "outputs")
    keep = data.get("keep_bags", False)
    if not isinstance(keep, bool):
        raise _fail(source, f"expected true or false, got {keep!r}", "keep_bags")
    camp = Campaign(name=name, source=source, base=base, analysis=analysis, args=dict(args), grid=checked_grid,
                    sample=sample, outputs=tuple(outputs), keep_bags=keep)
    n = case_count(camp)
    if n > MAX_CASES:
        raise _fail(source, f"{n:,} cases, more than the {MAX_CASES:,} a campaign may hold")
    return camp


def _check_sample(source: Path, base_data: Mapping[str, Any], sample: Any) -> dict[str, Any]:
    if not isinstance(sample, Mapping):
        raise _fail(source, "expected a mapping with method, n, seed and ranges", "sample")
    extra = [k for k in sample if k not in ("method", "n", "seed", "ranges")]
    if extra:
        raise _fail(source, "unknown key (expected method, n, seed, ranges)", f"sample.{extra[0]}")
    method = sample.get("method", "latin_hypercube")
    if method not in SAMPLING:
        raise _fail(source, f"expected one of {', '.join(SAMPLING)}, got {method!r}", "sample.method")
    n = sample.get("n")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise _fail(source, f"expected a whole number of draws >= 1, got {n!r}", "sample.n")
    seed = sample.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _fail(source, f"expected a whole number >= 0, got {seed!r}", "sample.seed")
    ranges = sample.get("ranges")
    if not isinstance(ranges, Mapping) or not ranges:
        raise _fail(source, "expected a mapping of key paths to ranges", "sample.ranges")
    checked = {}
    for key, spec in ranges.items():
        key = _check_key(source, base_data, key, "sample.ranges")
        checked[key] = _check_range(source, spec, f"sample.ranges.{key}")
    return {"method": method, "n": n, "seed": seed, "ranges": checked}


def case_count(camp: Campaign) -> int:
    n = math.prod(len(v) for v in camp.grid.values()) if camp.grid else 1
    return n * (camp.sample["n"] if camp.sample else 1)


def sample_points(sample: Mapping[str, Any]) -> list[dict[str, float]]:
    """The sampled values, draw by draw: seeded, the same on every machine."""
    import numpy as np
    from scipy.stats import norm, qmc

    keys = list(sample["ranges"])
    n, d = int(sample["n"]), len(keys)
    if sample["method"] == "latin_hypercube":
        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(sample["seed"])).random(n)
    else:
        u = np.random.default_rng(sample["seed"]).random((n, d))
    points = []
    for row in u:
        point = {}
        for key, q in zip(keys, row):
            (kind, (a, b)), = sample["ranges"][key].items()
            value = a + (b - a) * q if kind == "uniform" else a + b * float(norm.ppf(q))
            point[key] = float(value)
        points.append(point)
    return points


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)


def case_id_of(analysis: str, config: Mapping[str, Any], args: Mapping[str, Any]) -> str:
    """A case's stable id: its analysis, config and options, hashed (12 hex digits). ``config``
    is the resolved config's values that differ from the defaults (``config.non_default``), so
    that a version adding a config key does not change every id (and every derived seed)."""
    text = _canonical({"analysis": analysis, "config": config, "args": args})
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def seed_of(case_id: str) -> int:
    """The seed of a case that does not set ``run.seed``: from its id, never from its worker."""
    return int(case_id[:7], 16)


def expand(camp: Campaign) -> list[Case]:
    """Every case of the campaign, in a fixed order (grid in file order, then the draws)."""
    base_data = to_dict(load_config(camp.base))
    grid_points = [dict(zip(camp.grid, combo)) for combo in itertools.product(*camp.grid.values())] \
        if camp.grid else [{}]
    draws = sample_points(camp.sample) if camp.sample else [{}]
    cases = []
    for index, (g, s) in enumerate(itertools.product(grid_points, draws)):
        values = {**g, **s}
        cases.append(make_case(camp, base_data, index, values))
    return cases


def make_case(camp: Campaign, base_data: Mapping[str, Any], index: int, values: dict[str, Any]) -> Case:
    data = json.loads(json.dumps(base_data))  # a deep copy of plain data
    args = dict(camp.args)
    for key, value in values.items():
        if key.startswith(ARGS_PREFIX):
            args[key[len(ARGS_PREFIX):]] = value
        else:
            _set_path(data, key, value)
    shown = ", ".join(f"{k}={v!r}" for k, v in values.items())
    try:
        cfg = config_from_dict(data, source="case")
    except ConfigError as exc:
        cid = case_id_of(camp.analysis, data, args)
        return Case(index, values, cid, None, args, error=f"invalid case ({shown}): {exc}")
    resolved = to_dict(cfg)
    cid = case_id_of(camp.analysis, non_default(cfg), args)
    if "run.seed" not in values:
        resolved["run"]["seed"] = seed_of(cid)
    return Case(index, values, cid, resolved, args)
