"""Where the world lands in the image: a side-view camera looking at the sagittal plane.

Pixel convention (as OpenCV's moments): integer ``(u, v)`` are pixel centres,
u right, v down, the image spans ``[-0.5, width - 0.5]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt


@dataclass(frozen=True)
class View:
    """A pinhole camera facing the sagittal plane: a similarity from metres to pixels.

    ``centre_xy_m`` is the world point at the image centre; ``px_per_m`` the scale.
    """

    centre_xy_m: tuple[float, float]
    px_per_m: float
    width: int
    height: int

    def to_px(self, xy_m: np.ndarray) -> np.ndarray:
        """World ``(..., 2)`` m -> image ``(..., 2)`` px (u right, v down, centres at integers)."""
        xy = np.asarray(xy_m, dtype=float)
        u = (xy[..., 0] - self.centre_xy_m[0]) * self.px_per_m + self.width / 2 - 0.5
        v = self.height / 2 - 0.5 - (xy[..., 1] - self.centre_xy_m[1]) * self.px_per_m
        return np.stack([u, v], axis=-1)

    def to_world(self, uv_px: np.ndarray) -> np.ndarray:
        """Image ``(..., 2)`` px -> world ``(..., 2)`` m (inverse of :meth:`to_px`)."""
        uv = np.asarray(uv_px, dtype=float)
        x = (uv[..., 0] + 0.5 - self.width / 2) / self.px_per_m + self.centre_xy_m[0]
        y = (self.height / 2 - 0.5 - uv[..., 1]) / self.px_per_m + self.centre_xy_m[1]
        return np.stack([x, y], axis=-1)

    def ndc_scale_offset(self) -> tuple[np.ndarray, np.ndarray]:
        """``ndc = xy * scale + offset`` for the GL vertex shader, two ``(2,)`` arrays."""
        scale = np.array([2 * self.px_per_m / self.width, 2 * self.px_per_m / self.height])
        return scale, -np.asarray(self.centre_xy_m) * scale


def framing_views(
    points: dict[str, np.ndarray],
    *,
    width: int,
    height: int,
    follow: bool,
    margin: float = 0.12,
    time_s: np.ndarray | None = None,
    follow_cutoff_hz: float = 0.5,
) -> list[View]:
    """One view per frame that keeps the figure in the picture.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
    follow : bool
        False: one fixed view framing the whole motion. True: fixed scale (the
        figure's height fills the frame), the centre follows the hip, smoothed by a
        zero-lag low-pass so the camera glides.
    """
    stacked = np.stack(list(points.values()), axis=1)  # (n, k, 2)
    n = stacked.shape[0]
    lo = np.nanmin(stacked, axis=(0, 1))
    hi = np.nanmax(stacked, axis=(0, 1))
    lo[1] = min(lo[1], 0.0)  # keep the ground in view
    figure_h = hi[1] - lo[1]
    if not follow:
        span = (hi - lo) * (1 + 2 * margin)
        scale = min(width / max(span[0], 1e-6), height / max(span[1], 1e-6))
        centre = tuple(0.5 * (lo + hi))
        return [View(centre, scale, width, height)] * n
    scale = height / (figure_h * (1 + 2 * margin))
    hip_x = np.asarray(points["hip"][:, 0], dtype=float)
    if time_s is not None and n > 15:
        fs = 1.0 / np.median(np.diff(time_s))
        b, a = butter(2, min(follow_cutoff_hz / (fs / 2), 0.99))
        hip_x = filtfilt(b, a, hip_x)
    cy = 0.5 * (lo[1] + hi[1])
    return [View((float(x), float(cy)), scale, width, height) for x in hip_x]
