"""Capture and output: biped model, file formats, reference gait, rendering, virtual camera.

The small public surface of the stage; the submodules hold the details.
"""

from .errors import BadInput
from .markers_io import MarkerTable, read_markers, write_markers
from .motion import (
    Motion,
    clinical_angles_deg,
    estimate_skeleton,
    forward_kinematics,
    inverse_kinematics,
    segment_angles,
)
from .motion_io import read_motion, write_motion
from .skeleton import ANTHROPOMETRY, MARKERS, SEGMENTS, SIDES, Skeleton
from .trc import TrcData, read_trc, write_trc

__all__ = [
    "ANTHROPOMETRY",
    "MARKERS",
    "SEGMENTS",
    "SIDES",
    "BadInput",
    "MarkerTable",
    "Motion",
    "Skeleton",
    "TrcData",
    "clinical_angles_deg",
    "estimate_skeleton",
    "forward_kinematics",
    "inverse_kinematics",
    "read_markers",
    "read_motion",
    "read_trc",
    "segment_angles",
    "write_markers",
    "write_motion",
    "write_trc",
]
