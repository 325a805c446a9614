"""The biped model and its file formats: the small public surface of the package.

Names are imported from their submodules on first use (PEP 562), so that importing one
light submodule (``pipeline.errors``, the CLI's parser) costs no numpy.
"""

from __future__ import annotations

import importlib

_SOURCES = {
    "BadInput": "errors",
    "MarkerTable": "markers_io",
    "read_markers": "markers_io",
    "write_markers": "markers_io",
    "Motion": "motion",
    "clinical_angles_deg": "motion",
    "estimate_skeleton": "motion",
    "forward_kinematics": "motion",
    "inverse_kinematics": "motion",
    "segment_angles": "motion",
    "read_motion": "motion_io",
    "write_motion": "motion_io",
    "ANTHROPOMETRY": "skeleton",
    "MARKERS": "skeleton",
    "SEGMENTS": "skeleton",
    "SIDES": "skeleton",
    "Skeleton": "skeleton",
    "TrcData": "trc",
    "read_trc": "trc",
    "write_trc": "trc",
}

__all__ = sorted(_SOURCES)


def __getattr__(name: str):
    if name in _SOURCES:
        value = getattr(importlib.import_module(f".{_SOURCES[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_SOURCES))
