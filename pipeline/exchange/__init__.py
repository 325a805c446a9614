"""Motion capture in, animation out: BVH / MOT / C3D / TRC export and lab-file import."""

from .bvh import bvh_segment_angles, write_bvh
from .export import EXPORT_FORMATS, export_motion
from .labfiles import write_c3d, write_mot

__all__ = [
    "EXPORT_FORMATS",
    "bvh_segment_angles",
    "export_motion",
    "write_bvh",
    "write_c3d",
    "write_mot",
]
