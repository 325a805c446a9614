"""The biped model and its file formats: the small public surface of the package.

Names are imported from their submodules on first use (PEP 562), so that importing one
light submodule (``pipeline.core.errors``, the CLI's parser) costs no numpy.
"""

from __future__ import annotations

from .core.lazy import lazy_names

_SOURCES = {
    "BadInput": "core.errors",
    "MarkerTable": "formats.markers_io",
    "read_markers": "formats.markers_io",
    "write_markers": "formats.markers_io",
    "Motion": "core.motion",
    "clinical_angles_deg": "core.motion",
    "estimate_skeleton": "core.motion",
    "forward_kinematics": "core.motion",
    "inverse_kinematics": "core.motion",
    "segment_angles": "core.motion",
    "read_motion": "formats.motion_io",
    "write_motion": "formats.motion_io",
    "ANTHROPOMETRY": "core.skeleton",
    "MARKERS": "core.skeleton",
    "SEGMENTS": "core.skeleton",
    "SIDES": "core.skeleton",
    "Skeleton": "core.skeleton",
    "TrcData": "formats.trc",
    "read_trc": "formats.trc",
    "write_trc": "formats.trc",
}

__all__ = sorted(_SOURCES)


__getattr__, __dir__ = lazy_names(
    __name__, {name: f".{module}" for name, module in _SOURCES.items()}
)
