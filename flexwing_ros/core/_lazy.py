"""Lazy package exports: a package's public names are imported from their submodules on first use.

Importing a light submodule (the settings dataclasses the config takes its defaults from) must
not load the numerics (scipy, numba) of its siblings, which an eager ``__init__`` would.
"""

from __future__ import annotations

from typing import Any, Callable


def lazy_exports(package: str, where: dict[str, str], namespace: dict[str, Any]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``, whose name N lives in submodule where[N].

    Submodules themselves stay reachable as attributes (``flexwing_ros.core.rig.fbg``), as they
    were when the ``__init__`` imported them all.
    """

    def load(module: str) -> Any:
        # the import system's own call: the core imports numerics and the standard library only
        return __import__(f"{package}.{module}", fromlist=["__name__"])

    def getattr_(name: str) -> Any:
        module = where.get(name)
        if module is None:  # a submodule, or nothing
            if not name.startswith("__"):
                try:
                    return load(name)
                except ModuleNotFoundError as exc:
                    if exc.name != f"{package}.{name}":
                        raise
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(load(module), name)
        namespace[name] = value  # the next access is a plain attribute
        return value

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(where))

    return getattr_, dir_
