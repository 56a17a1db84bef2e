"""Result outputs shared by the commands and the campaign drivers: JSON files and plot directories."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from flexwing_ros.errors import UsageError


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: Path | None, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON (numpy values converted, non-finite floats as null)."""
    if path is None:
        return
    text = json.dumps(_jsonable(data), indent=2) + "\n"
    # Written beside the target and renamed over it, so a full disk never leaves half a file.
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"cannot write JSON to {path}: {exc.strerror}") from None


def plots_dir(path: Path | None) -> Path | None:
    """Create the ``--plots`` directory if one was given."""
    if path is None:
        return None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create plot directory {path}: {exc.strerror}") from None
    return path


__all__ = ["plots_dir", "write_json"]
