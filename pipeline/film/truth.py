"""The truth files ``rotosynth film`` writes beside its video (:mod:`pipeline.film.filming`):
``<stem>_truth.csv``, ``<stem>_motion.csv`` + ``.json`` and ``<stem>_film.json``."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..core.motion import Motion, inverse_kinematics
from ..core.resample import frames_at
from ..core.skeleton import MARKERS, SEGMENT_POINTS
from ..formats.atomic import write_text_atomic
from ..formats.markers_io import FILLED, MEASURED, MarkerTable, write_markers
from ..formats.motion_io import write_motion
from ..render.view import View


def write_truth(
    video_path, motion: Motion, times, hip, ang, world: dict, uv, visible, view: View, options
) -> dict:
    """The truth files beside a film of ``motion`` (the module's docstring lists them):
    ``times`` (n,) s the frames', ``hip`` (n, 2) m and ``ang`` (n, 7) rad the motion at
    them, ``world`` its marker discs' centres (name -> (n, 2) m), ``uv`` (n, 17, 2) px
    their mean over each exposure in the video, ``visible`` (n, 17) each disc's visible
    share, ``view`` the camera, ``options`` the :class:`.filming.FilmOptions`; returns the
    ``_film.json`` document with the frame count and the visible share."""
    stem = Path(video_path).with_suffix("")
    xy = np.stack([world[m] for m in MARKERS], 1)
    skeleton = motion.skeleton
    if options.marker_offsets_m:
        # discs off their points: the truth is the motion they show (what a perfect
        # tracker reports), not the joints' (its difference is the markers' placement)
        hip, ang, skeleton = inverse_kinematics(world)
    status = np.where(visible >= 0.5, MEASURED, FILLED).astype(np.int8)
    write_markers(
        f"{stem}_truth.csv",
        MarkerTable(
            names=MARKERS,
            frame=np.arange(len(times)),
            time_s=times - times[0],
            uv_px=uv,
            xy_m=xy,
            status=status,
        ),
    )
    at = frames_at(motion.time_s, times, lead_s=1e-9)  # the frame at or just after
    filmed = motion.with_(
        time_s=times - times[0],
        hip_xy_m=hip,
        angles_rad=ang,
        skeleton=skeleton,
        contact=np.asarray(motion.contact)[at],
        phase=np.asarray(motion.phase)[at],
        source={**motion.source, "filmed_as": Path(video_path).name},
    )
    write_motion(f"{stem}_motion.csv", filmed)
    meta = {
        "video": Path(video_path).name,
        "px_per_m": view.px_per_m,
        "centre_xy_m": list(view.centre_xy_m),
        "mirrored": options.direction == "rtl",
        "width": view.width,
        "height": view.height,
        "options": asdict(options),
        "segment_points": {k: list(v) for k, v in SEGMENT_POINTS.items()},
        "marker_radius_px": 0.5
        * options.marker_diameter_frac
        * motion.skeleton.height_m
        * view.px_per_m,
        "pixel_convention": "integer (u, v) are pixel centres; u right, v down",
        "mirror_note": "u_px = px_per_m * (-x_m if mirrored else x_m) + const",
        # with a lens or a pitch, the file is also a calibration (``track --calibration``)
        **(options.calibration() or {}),
    }
    write_text_atomic(f"{stem}_film.json", json.dumps(meta, indent=2) + "\n")
    return {"frames": len(times), "visible_fraction": float((visible >= 0.5).mean()), **meta}
