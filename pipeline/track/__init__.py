"""The capture stage: coloured disc markers in side-view video to labelled markers,
segment angles, gait events and phases (``rotosynth track``)."""

from .config import TrackConfig, read_track_config
from .detect import ColourModel, detect_markers
from .outputs import write_track
from .run import TrackResult, track, track_video

__all__ = [
    "ColourModel",
    "TrackConfig",
    "TrackResult",
    "detect_markers",
    "read_track_config",
    "track",
    "track_video",
    "write_track",
]
