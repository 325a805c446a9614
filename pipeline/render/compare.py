"""Side-by-side clips: a source video (e.g. the tracked overlay) | the rendered motion, in sync."""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import replace

import numpy as np

from ..core.motion import Motion
from ..formats.video import VideoWriter, iter_frames, probe_video
from .clip import RenderOptions, clip_frames


def _source_size(video: str | os.PathLike, fallback_fps: float) -> tuple[int, int, float]:
    """Even width, height and frame rate of ``video`` (its frames are cropped to that)."""
    meta = probe_video(video)
    return meta["width"] // 2 * 2, meta["height"] // 2 * 2, meta["fps"] or fallback_fps


def _write_pairs(
    path: str | os.PathLike, pairs, *, width: int, height: int, fps: float, crf: int, progress
) -> dict:
    """Write ``(left, right)`` panels of ``width`` x ``height`` side by side; returns the
    frame count, size and timings. ``pairs`` is closed (with the renderers behind it)."""
    t0 = time.perf_counter()
    n = 0
    with (
        contextlib.closing(pairs),
        VideoWriter(path, width=2 * width, height=height, fps=fps, crf=crf) as writer,
    ):
        for left, right in pairs:
            writer.write(np.concatenate([left, right], axis=1))
            n += 1
            if progress is not None:
                progress(1)
    elapsed = time.perf_counter() - t0
    return {
        "frames": n,
        "width": 2 * width,
        "height": height,
        "seconds": elapsed,
        "fps": n / elapsed,
    }


def render_side_by_side(
    left_video: str | os.PathLike,
    motion: Motion,
    path: str | os.PathLike,
    *,
    time_s: np.ndarray,
    options: RenderOptions | None = None,
    ghost: Motion | None = None,
    ghost_time_s: np.ndarray | None = None,
    progress=None,
) -> dict:
    """``left_video``'s frames beside ``motion`` rendered at the same size, one clip.

    Parameters
    ----------
    time_s : (n_frames,) float, s
        For each frame of ``left_video``, the time of ``motion`` drawn beside it (a
        re-timed edit maps source time to its own). The clip stops at the shorter.
    ghost_time_s : (n_frames,) float, s, optional
        Times of ``ghost`` (default ``time_s``).

    Returns the frame count, size and timings.
    """
    w, h, fps = _source_size(left_video, motion.fps)
    options = options or RenderOptions()
    right = replace(options, width=w, height=h, fps=None)
    frames = clip_frames(
        motion, options=right, ghost=ghost, time_s=time_s, ghost_time_s=ghost_time_s
    )

    def pairs():
        with contextlib.closing(frames):
            for (_, left), image in zip(iter_frames(left_video), frames, strict=False):
                yield left[:h, :w], image

    return _write_pairs(
        path, pairs(), width=w, height=h, fps=fps, crf=options.crf, progress=progress
    )


def render_with_comparison(
    motion: Motion,
    clip_path: str | os.PathLike,
    left_video: str | os.PathLike,
    compare_path: str | os.PathLike,
    *,
    options: RenderOptions | None = None,
    ghost: Motion | None = None,
    progress=None,
) -> tuple[dict, dict]:
    """The clip of ``motion`` and, from the same drawn frames scaled to ``left_video``'s
    size, the side-by-side comparison: one rendering pass for both files.

    ``motion`` must be drawn at ``left_video``'s frame times (its own times, one per
    source frame) and the clip's aspect ratio must match the source's; otherwise use
    :func:`render_motion` and :func:`render_side_by_side`. Returns both files' timings.
    """
    import cv2

    options = replace(options or RenderOptions(), fps=None)
    w, h, fps = _source_size(left_video, motion.fps)
    frames = clip_frames(motion, options=options, ghost=ghost)
    with VideoWriter(
        clip_path, width=options.width, height=options.height, fps=motion.fps, crf=options.crf
    ) as clip:

        def pairs():
            with contextlib.closing(frames):
                for (_, left), image in zip(iter_frames(left_video), frames, strict=False):
                    clip.write(image)
                    small = cv2.resize(image, (w, h), interpolation=cv2.INTER_LINEAR)
                    yield left[:h, :w], small

        compare_info = _write_pairs(
            compare_path, pairs(), width=w, height=h, fps=fps, crf=options.crf, progress=progress
        )
    clip_info = {**compare_info, "width": options.width, "height": options.height}
    return clip_info, compare_info


def render_motion_pair(
    left: Motion,
    right: Motion,
    path: str | os.PathLike,
    *,
    right_time_s: np.ndarray | None = None,
    options: RenderOptions | None = None,
    progress=None,
) -> dict:
    """Two motions side by side, each in its own half (when there is no source video).

    Parameters
    ----------
    right_time_s : (left.n_frames,) float, s, optional
        For each frame of ``left``, the time of ``right`` drawn beside it (default: the
        same times).
    """
    options = options or RenderOptions()
    w, h = options.width // 4 * 2, options.height // 2 * 2
    half = replace(options, width=w, height=h, fps=None)
    a = clip_frames(left, options=half)
    b = clip_frames(
        right, options=half, time_s=left.time_s if right_time_s is None else right_time_s
    )

    def pairs():
        with contextlib.closing(a), contextlib.closing(b):
            yield from zip(a, b, strict=False)

    return _write_pairs(
        path, pairs(), width=w, height=h, fps=left.fps, crf=options.crf, progress=progress
    )
