"""Package faces whose public names are imported from their submodules on first use
(PEP 562), so that importing a package, or one light module of it, pays for no stage."""

from __future__ import annotations

import sys
from collections.abc import Callable
from importlib import import_module


def lazy_names(package: str, sources: dict[str, str]) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for ``package``: each name of ``sources`` comes from the
    submodule it maps to (relative to ``package``, e.g. ``".run"``), imported when the name
    is first used and then kept in the package's namespace."""

    def __getattr__(name: str):
        if name not in sources:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(sources[name], package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(sources))

    return __getattr__, __dir__
