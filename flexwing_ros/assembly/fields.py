"""Config section -> core settings: the fields they share."""

from __future__ import annotations

import dataclasses
from typing import Any


def shared_fields(section: Any, settings: type) -> dict[str, Any]:
    """The values of a config section's fields that the core settings class ``settings`` also has
    (same name, same meaning): what the config names reaches the core without a copy per field."""
    names = {f.name for f in dataclasses.fields(settings)}
    return {f.name: getattr(section, f.name) for f in dataclasses.fields(section) if f.name in names}


__all__ = ["shared_fields"]
