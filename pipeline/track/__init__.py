"""The capture stage: coloured disc markers in side-view video to labelled markers,
segment angles, gait events and phases (``rotosynth track``).

The configuration is imported at once; the tracker itself (numba kernels, OpenCV,
SciPy) when one of its names is first used, so that a command refuses a malformed
configuration before it pays for them."""

from ..core.lazy import lazy_names
from .config import TrackConfig, read_track_config

#: the names of the tracker proper, and the module each comes from
_LAZY = {
    "ColourModel": ".detect",
    "detect_markers": ".detect",
    "write_track": ".outputs",
    "TrackResult": ".run",
    "track": ".run",
    "track_video": ".run",
}

__all__ = ["TrackConfig", "read_track_config", *_LAZY]


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
