"""Gait-lab files out: OpenSim MOT joint angles and C3D markers."""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..core.motion import Motion, clinical_angles_deg
from ..core.skeleton import MARKERS, SIDES
from ..formats.atomic import atomic_paths

#: MOT columns (OpenSim Rajagopal-2015 coordinate names; degrees, flexion positive,
#: ankle dorsiflexion positive) and the clinical angle each one holds.
MOT_COLUMNS = {
    **{f"hip_flexion_{s}": f"hip_flexion_{s}" for s in SIDES},
    **{f"knee_angle_{s}": f"knee_flexion_{s}" for s in SIDES},
    **{f"ankle_angle_{s}": f"ankle_dorsiflexion_{s}" for s in SIDES},
}


def write_mot(path: str | os.PathLike, motion: Motion) -> None:
    """OpenSim ``.mot``: time, pelvis translation (m), trunk lean and joint angles (deg)."""
    clinical = clinical_angles_deg(motion)
    cols = {
        "time": motion.time_s,
        "pelvis_tx": motion.hip_xy_m[:, 0],
        "pelvis_ty": motion.hip_xy_m[:, 1],
        # trunk forward lean from upright: OpenSim's lumbar extension is its negative
        "lumbar_extension": np.degrees(motion.angle("trunk") - np.pi / 2),
        **{name: clinical[src] for name, src in MOT_COLUMNS.items()},
    }
    header = [
        os.path.basename(os.fspath(path)),
        "version=1",
        f"nRows={motion.n_frames}",
        f"nColumns={len(cols)}",
        "inDegrees=yes",
        "endheader",
        "\t".join(cols),
    ]
    table = np.stack(list(cols.values()), axis=-1)
    rows = ["\t".join(f"{v:.8f}" for v in row) for row in table]
    with atomic_paths(path) as (tmp,):
        tmp.write_text("\n".join(header + rows) + "\n", encoding="utf-8")


def marker_points_m(motion: Motion) -> tuple[list[str], np.ndarray]:
    """The biped's markers in 3-D, ``(n_frames, n_markers, 3)`` m (z = 0, the sagittal plane)."""
    pts = motion.points()
    xyz = np.zeros((motion.n_frames, len(MARKERS), 3))
    for k, name in enumerate(MARKERS):
        xyz[:, k, :2] = pts[name]
    return list(MARKERS), xyz


def write_c3d(path: str | os.PathLike, motion: Motion) -> None:
    """C3D of the biped's markers in metres (``POINT:UNITS`` = m) at the motion's rate."""
    import c3d

    names, xyz = marker_points_m(motion)
    writer = c3d.Writer(point_rate=float(motion.fps), point_units="m   ")
    n, m, _ = xyz.shape
    frames = []
    for i in range(n):
        points = np.zeros((m, 5), np.float32)
        points[:, :3] = xyz[i]
        frames.append((points, np.zeros((0, 0), np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels([f"{nm:<8}" for nm in names])
    with atomic_paths(path) as (tmp,), open(tmp, "wb") as handle, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data": markers only, by design
        writer.write(handle)
