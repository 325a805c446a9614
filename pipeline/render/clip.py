"""``rotosynth render``: a motion (and an optional ghost) to an H.264 clip."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from ..core.motion import Motion, forward_kinematics
from ..core.phases import surface_height_m
from ..core.resample import states_at
from ..core.skeleton import SIDES
from ..formats.video import PngWriter, VideoWriter
from .hud import HudLines, draw_hud
from .renderer import Renderer
from .scene import GHOST_STYLE, FigureStyle, figure_rows, head_top, shadow_rows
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
    hud: bool = False
    near_side: str = "r"
    crf: int = 20

    def facing(self, motion: Motion) -> RenderOptions:
        """These options with ``motion``'s near side: its left when filmed mirrored."""
        return replace(self, near_side="l" if motion.source.get("mirrored") else "r")


def output_times(motion: Motion, fps: float | None) -> np.ndarray:
    """Frame times of the clip: the motion's own, or a regular grid at ``fps``."""
    if fps is None:
        return motion.time_s.copy()
    n = int(np.floor((motion.time_s[-1] - motion.time_s[0]) * fps + 1e-9)) + 1
    return motion.time_s[0] + np.arange(n) / fps


def treads_of(motion: Motion) -> list[tuple[float, float, float]]:
    return [(float(s["x0_m"]), float(s["x1_m"]), float(s["height_m"])) for s in motion.stairs]


def hud_lines(motion: Motion, time_s: np.ndarray, pts: dict[str, np.ndarray]) -> list[HudLines]:
    """Per frame: clip time, gait phase (and swing side), swing-foot clearance above the
    ground or the stairs under it.

    Parameters
    ----------
    time_s : (n,) float, s
    pts : name -> (n, 2) float, m, the figure's points at ``time_s``
    """
    idx = np.clip(np.searchsorted(motion.time_s, time_s - 0.5 / motion.fps), 0, motion.n_frames - 1)
    contact = np.asarray(motion.contact)[idx]
    phase = np.asarray(motion.phase)[idx]
    # each sole's height above the ground or the tread under it, per frame
    sole = {
        s: np.minimum.reduce(
            [
                pts[f"{p}_{s}"][:, 1]
                - surface_height_m(
                    pts[f"{p}_{s}"][:, 0], motion.stairs, ground_m=motion.ground_height_m
                )
                for p in ("toe", "heel")
            ]
        )
        for s in SIDES
    }
    lines = []
    for i, t in enumerate(time_s):
        swing = [s for k, s in enumerate(SIDES) if not contact[i, k]]
        text = [f"t {t - motion.time_s[0]:6.2f} s", f"phase {phase[i] or '-'}"]
        if len(swing) == 1:
            s = swing[0]
            text[1] += f" ({s})"
            text.append(f"swing clearance {1e3 * sole[s][i]:5.0f} mm")
        lines.append(HudLines(tuple(text)))
    return lines


class ClipScene:
    """``motion`` (and a ghost) at given times, ready to draw one frame at a time.

    The figure's points, the camera of every frame and (with ``options.hud``) the HUD
    text are computed once; :meth:`draw` lays frame ``i`` into a :class:`Renderer`.

    Parameters
    ----------
    time_s : (n,) float, s, optional
        Times of ``motion`` to draw (default: :func:`output_times`).
    ghost_time_s : (n,) float, s, optional
        Times of ``ghost`` drawn beside them (default: ``time_s``).
    """

    def __init__(
        self,
        motion: Motion,
        *,
        options: RenderOptions = RenderOptions(),
        ghost: Motion | None = None,
        time_s: np.ndarray | None = None,
        ghost_time_s: np.ndarray | None = None,
    ) -> None:
        self.motion, self.ghost, self.options = motion, ghost, options
        times = output_times(motion, options.fps) if time_s is None else np.asarray(time_s, float)
        self.time_s = times
        hip, ang = states_at(motion, times)
        pts = self.points = forward_kinematics(ang, hip, motion.skeleton)
        ghost_pts = None
        if ghost is not None:
            g_hip, g_ang = states_at(
                ghost, times if ghost_time_s is None else np.asarray(ghost_time_s, float)
            )
            ghost_pts = forward_kinematics(g_ang, g_hip, ghost.skeleton)
        self.ghost_points = ghost_pts
        frame_pts = {**pts, "head_top": head_top(pts, motion.skeleton)}
        if ghost_pts is not None:
            frame_pts.update({f"ghost_{k}": v for k, v in ghost_pts.items()})
            frame_pts["ghost_head_top"] = head_top(ghost_pts, ghost.skeleton)
        self.views = framing_views(
            frame_pts | {"hip": pts["hip"]},
            width=options.width,
            height=options.height,
            follow=options.follow,
            time_s=times,
        )
        self.hud = hud_lines(motion, times, pts) if options.hud else None
        self.treads = treads_of(motion)
        self.style = FigureStyle()

    def __len__(self) -> int:
        return len(self.time_s)

    def draw(self, renderer: Renderer, i: int, *, ghost: bool = True) -> None:
        """Draw frame ``i`` (the ghost too, when there is one and ``ghost``)."""
        options, motion = self.options, self.motion
        frame = {k: v[i] for k, v in self.points.items()}
        rows = figure_rows(frame, motion.skeleton, near_side=options.near_side, style=self.style)
        translucent = []
        if options.shadows:
            translucent += shadow_rows(frame, motion.skeleton, ground_y_m=motion.ground_height_m)
        if ghost and self.ghost_points is not None:
            g = {k: v[i] for k, v in self.ghost_points.items()}
            translucent += figure_rows(
                g,
                self.ghost.skeleton,
                near_side=options.near_side,
                style=GHOST_STYLE,
                depth_bias=-0.05,
            )
        renderer.draw(
            self.views[i],
            np.asarray(rows, "f4"),
            translucent=np.asarray(translucent, "f4"),
            ground_y_m=motion.ground_height_m,
            treads=self.treads,
        )


def clip_frames(
    motion: Motion,
    *,
    options: RenderOptions = RenderOptions(),
    ghost: Motion | None = None,
    time_s: np.ndarray | None = None,
    ghost_time_s: np.ndarray | None = None,
) -> Iterator[np.ndarray]:
    """Render ``motion`` frame by frame: ``(height, width, 3)`` uint8 RGB, row 0 at the top.

    Parameters
    ----------
    time_s : (n,) float, s, optional
        Times of ``motion`` to draw (default: :func:`output_times`).
    ghost_time_s : (n,) float, s, optional
        Times of ``ghost`` drawn beside them (default: ``time_s``).
    """
    scene = ClipScene(
        motion, options=options, ghost=ghost, time_s=time_s, ghost_time_s=ghost_time_s
    )
    renderer = Renderer(options.width, options.height, samples=options.samples)
    try:
        for i in range(len(scene)):
            scene.draw(renderer, i)
            image = renderer.read()
            yield image if scene.hud is None else draw_hud(image, scene.hud[i])
    finally:
        renderer.release()


def render_motion(
    motion: Motion,
    path: str | os.PathLike,
    *,
    options: RenderOptions = RenderOptions(),
    ghost: Motion | None = None,
    png_dir: str | os.PathLike | None = None,
    progress=None,
) -> dict:
    """Render ``motion`` to an MP4 at ``path`` (and PNG frames into ``png_dir``); returns timings.

    Drawing frame k+1 overlaps with the encoding of frame k (the encoder runs in its
    own thread). Files appear only when the whole clip is done.
    """
    times = output_times(motion, options.fps)
    fps = options.fps or motion.fps
    t0 = time.perf_counter()
    pngs = PngWriter(png_dir) if png_dir is not None else contextlib.nullcontext()
    # the frames folder is replaced only once the clip itself is finished
    with (
        pngs,
        VideoWriter(
            path, width=options.width, height=options.height, fps=fps, crf=options.crf
        ) as writer,
    ):
        for image in clip_frames(motion, options=options, ghost=ghost, time_s=times):
            writer.write(image)
            if png_dir is not None:
                pngs.write(image)
            if progress is not None:
                progress(1)
    elapsed = time.perf_counter() - t0
    return {
        "frames": len(times),
        "seconds": elapsed,
        "fps": len(times) / max(elapsed, 1e-9),
        "width": options.width,
        "height": options.height,
    }
