"""``rotosynth render``: a motion (and an optional ghost) to an H.264 clip."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from ..motion import Motion, forward_kinematics
from .renderer import Renderer
from .scene import GHOST_STYLE, FigureStyle, figure_rows, head_top, shadow_rows
from .video import VideoWriter
from .view import framing_views


@dataclass(frozen=True)
class RenderOptions:
    """What ``rotosynth render`` draws: size, rate, camera, and extras."""

    width: int = 1280
    height: int = 720
    fps: float | None = None  # None: the motion's own rate
    follow: bool = True
    samples: int = 4
    shadows: bool = True
    near_side: str = "r"
    crf: int = 20


def resample_motion_arrays(motion: Motion, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hip ``(n, 2)`` and angles ``(n, 7)`` linearly interpolated at ``time_s``."""
    t = np.clip(time_s, motion.time_s[0], motion.time_s[-1])
    hip = np.stack([np.interp(t, motion.time_s, motion.hip_xy_m[:, k]) for k in range(2)], -1)
    ang = np.stack(
        [
            np.interp(t, motion.time_s, motion.angles_rad[:, k])
            for k in range(motion.angles_rad.shape[1])
        ],
        -1,
    )
    return hip, ang


def output_times(motion: Motion, fps: float | None) -> np.ndarray:
    """Frame times of the clip: the motion's own, or a regular grid at ``fps``."""
    if fps is None:
        return motion.time_s.copy()
    n = int(np.floor((motion.time_s[-1] - motion.time_s[0]) * fps + 1e-9)) + 1
    return motion.time_s[0] + np.arange(n) / fps


def treads_of(motion: Motion) -> list[tuple[float, float, float]]:
    return [(float(s["x0_m"]), float(s["x1_m"]), float(s["height_m"])) for s in motion.stairs]


def render_motion(
    motion: Motion,
    path: str | os.PathLike,
    *,
    options: RenderOptions = RenderOptions(),
    ghost: Motion | None = None,
    progress=None,
) -> dict:
    """Render ``motion`` to an MP4 at ``path``; returns timings.

    Rendering of frame k+1 overlaps with the encoding of frame k (the encoder runs
    in its own thread).
    """
    times = output_times(motion, options.fps)
    fps = options.fps or motion.fps
    hip, ang = resample_motion_arrays(motion, times)
    pts = forward_kinematics(ang, hip, motion.skeleton)
    ghost_pts = None
    if ghost is not None:
        g_hip, g_ang = resample_motion_arrays(ghost, times)
        ghost_pts = forward_kinematics(g_ang, g_hip, ghost.skeleton)
    frame_pts = {**pts, "head_top": head_top(pts, motion.skeleton)}
    if ghost_pts is not None:
        frame_pts.update({f"ghost_{k}": v for k, v in ghost_pts.items()})
        frame_pts["ghost_head_top"] = head_top(ghost_pts, ghost.skeleton)
    views = framing_views(
        frame_pts | {"hip": pts["hip"]},
        width=options.width,
        height=options.height,
        follow=options.follow,
        time_s=times,
    )
    renderer = Renderer(options.width, options.height, samples=options.samples)
    treads = treads_of(motion)
    style = FigureStyle()
    t0 = time.perf_counter()
    try:
        with VideoWriter(
            path, width=options.width, height=options.height, fps=fps, crf=options.crf
        ) as writer:
            for i in range(len(times)):
                frame = {k: v[i] for k, v in pts.items()}
                rows = figure_rows(frame, motion.skeleton, near_side=options.near_side, style=style)
                translucent = []
                if options.shadows:
                    translucent += shadow_rows(
                        frame, motion.skeleton, ground_y_m=motion.ground_height_m
                    )
                if ghost_pts is not None:
                    g = {k: v[i] for k, v in ghost_pts.items()}
                    translucent += figure_rows(
                        g,
                        ghost.skeleton,
                        near_side=options.near_side,
                        style=GHOST_STYLE,
                        depth_bias=-0.05,
                    )
                renderer.draw(
                    views[i],
                    np.asarray(rows, "f4"),
                    translucent=np.asarray(translucent, "f4"),
                    ground_y_m=motion.ground_height_m,
                    treads=treads,
                )
                writer.write(renderer.read())
                if progress is not None:
                    progress(1)
    finally:
        renderer.release()
    elapsed = time.perf_counter() - t0
    return {
        "frames": len(times),
        "seconds": elapsed,
        "fps": len(times) / max(elapsed, 1e-9),
        "width": options.width,
        "height": options.height,
    }
