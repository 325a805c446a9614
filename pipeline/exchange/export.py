"""``rotosynth export MOTION --to bvh|mot|c3d|trc -o FILE``."""

from __future__ import annotations

import os

from ..core.motion import Motion
from ..formats.trc import write_trc
from .bvh import write_bvh
from .labfiles import marker_points_m, write_c3d, write_mot


def _write_trc(path: str | os.PathLike, motion: Motion) -> None:
    names, xyz = marker_points_m(motion)
    write_trc(path, names=names, time_s=motion.time_s, xyz_m=xyz, rate_hz=motion.fps)


EXPORT_FORMATS = {"bvh": write_bvh, "mot": write_mot, "c3d": write_c3d, "trc": _write_trc}


def export_motion(motion: Motion, path: str | os.PathLike, *, to: str) -> None:
    """Write ``motion`` to ``path`` in the format ``to`` (a key of :data:`EXPORT_FORMATS`)."""
    EXPORT_FORMATS[to](path, motion)
