"""``overlay.mp4``: the source frames with markers, names and the skeleton drawn on."""

from __future__ import annotations

import cv2
import numpy as np

from ..core.skeleton import SEGMENT_POINTS
from ..formats.markers_io import FILLED, MEASURED, MarkerTable
from ..formats.video import VideoWriter, iter_frames, probe_video


def _marker_rgb(name: str) -> tuple[int, int, int]:
    """Overlay colour of a measured marker: yellow trunk, cyan left, red right."""
    if name.endswith("_l"):
        return (0, 220, 255)
    if name.endswith("_r"):
        return (255, 60, 60)
    return (255, 230, 0)


def write_overlay(video, path, table: MarkerTable) -> None:
    """Measured markers as filled rings, gap-filled ones hollow and orange."""
    meta = probe_video(video)
    w, h = meta["width"], meta["height"]
    scale = max(w, h) / 960.0
    with VideoWriter(
        path, width=w - w % 2, height=h - h % 2, fps=meta["fps"] or 30.0, crf=23
    ) as writer:
        for k, (_, frame) in enumerate(iter_frames(video)):
            if k >= len(table.time_s):
                break
            img = np.ascontiguousarray(frame[: h - h % 2, : w - w % 2])
            draw_overlay(img, table.uv_px[k], table.status[k], table.names, scale=scale)
            writer.write(img)


def draw_overlay(
    img: np.ndarray, uv_px: np.ndarray, status: np.ndarray, names, *, scale: float
) -> np.ndarray:
    """One frame's markers, names and skeleton drawn into ``img`` (in place, returned).

    Parameters
    ----------
    img : (h, w, 3) uint8 RGB, C-contiguous
    uv_px : (n_markers, 2) float, px
        In ``img``'s pixel frame; NaN where missing.
    status : (n_markers,) int
        ``MEASURED`` draws a filled dot with a white ring, else a hollow orange ring.
    names : sequence of str, n_markers
    scale : float
        Line and text size (1 for a 960-px-wide frame).
    """
    index = {n: i for i, n in enumerate(names)}
    uv, st = uv_px, status
    for a, b in SEGMENT_POINTS.values():
        pa, pb = uv[index[a]], uv[index[b]]
        if np.all(np.isfinite(pa)) and np.all(np.isfinite(pb)):
            cv2.line(
                img, _pt(pa), _pt(pb), (255, 255, 255), max(1, int(scale)), cv2.LINE_AA, shift=4
            )
    for name, i in index.items():
        if not np.all(np.isfinite(uv[i])):
            continue
        # measured: a dot in the side's colour with a white ring (cyan left, red right,
        # yellow trunk); gap-filled: a hollow orange ring
        radius = int(4 * scale * 16)
        if st[i] == MEASURED:
            cv2.circle(img, _pt(uv[i]), radius, _marker_rgb(name), -1, cv2.LINE_AA, shift=4)
            cv2.circle(img, _pt(uv[i]), radius, (255, 255, 255), 1, cv2.LINE_AA, shift=4)
        else:
            cv2.circle(
                img, _pt(uv[i]), radius, (255, 140, 0), max(1, int(scale)), cv2.LINE_AA, shift=4
            )
        cv2.putText(
            img,
            name,
            (int(uv[i][0] + 6 * scale), int(uv[i][1] - 4 * scale)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35 * scale,
            (255, 255, 255) if st[i] != FILLED else (255, 140, 0),
            1,
            cv2.LINE_AA,
        )
    return img


def _pt(p) -> tuple[int, int]:
    """Sub-pixel point for OpenCV drawing with ``shift=4``."""
    return round((p[0] + 0.5) * 16 - 8), round((p[1] + 0.5) * 16 - 8)
