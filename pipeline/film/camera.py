"""The virtual camera's geometry (:mod:`pipeline.film.filming`): its tilt, roll and lens
applied to a level pinhole's pixels and image, and the camera moved nearer the walk and
raised."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import cv2
import numpy as np

from ..render.view import View

if TYPE_CHECKING:
    from .filming import FilmOptions


def rolled_px(uv: np.ndarray, roll_deg: float, *, width: int, height: int) -> np.ndarray:
    """Pixels ``(..., 2)`` of a level camera as one rolled by ``roll_deg`` sees them
    (turned about the image centre; positive: clockwise in the image)."""
    if roll_deg == 0.0:
        return uv
    a = np.radians(roll_deg)
    c = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    d = uv - c
    return c + np.stack(
        [
            np.cos(a) * d[..., 0] - np.sin(a) * d[..., 1],
            np.sin(a) * d[..., 0] + np.cos(a) * d[..., 1],
        ],
        axis=-1,
    )


def focal_px(width: int) -> float:
    """The pinhole's focal length in pixels (the lens's too: ``FilmOptions.lens``)."""
    return float(width)


def tilted_px(uv: np.ndarray, tilt_deg: float, *, width: int, height: int) -> np.ndarray:
    """Pixels ``(..., 2)`` of a level camera as one pitched down by ``tilt_deg`` (up where
    negative) about its centre sees them: the homography ``K R K⁻¹`` of a pure rotation
    (exact at every depth), so verticals converge and the scale changes with height."""
    if tilt_deg == 0.0:
        return uv
    a = np.radians(tilt_deg)
    f = focal_px(width)
    c = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    x, y = (uv[..., 0] - c[0]) / f, (uv[..., 1] - c[1]) / f
    z = np.sin(a) * y + np.cos(a)
    return np.stack(
        [c[0] + f * x / z, c[1] + f * (np.cos(a) * y - np.sin(a)) / z],
        axis=-1,
    )


def tilt_shift_px(tilt_deg: float, *, width: int) -> float:
    """How far below the level picture's centre a camera pitched down by ``tilt_deg`` has
    its own centre, px: the framing moves there so the subject stays in the picture (a
    camera set higher and pitched down at the walk, or lower and up)."""
    return focal_px(width) * float(np.tan(np.radians(tilt_deg)))


def walking_plane_normal(tilt_deg: float, roll_deg: float) -> np.ndarray:
    """The walking plane's normal ``(3,)`` in the coordinates of a camera pitched by
    ``tilt_deg`` and then rolled by ``roll_deg`` (as :func:`tilted_px`, :func:`rolled_px`)."""
    t, r = np.radians(tilt_deg), np.radians(roll_deg)
    x, y, z = 0.0, -np.sin(t), np.cos(t)
    return np.array([np.cos(r) * x - np.sin(r) * y, np.sin(r) * x + np.cos(r) * y, z])


def distort_px(uv: np.ndarray, lens: dict) -> np.ndarray:
    """Pinhole pixels ``(..., 2)`` as the lens shows them (``cv2.projectPoints``: the
    model whose inverse ``track --calibration`` undoes)."""
    K = np.asarray(lens["camera_matrix"], float)
    flat = uv.reshape(-1, 2)
    rays = np.column_stack(
        [(flat[:, 0] - K[0, 2]) / K[0, 0], (flat[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(flat))]
    )
    dist = np.asarray(lens["dist_coeffs"], float)
    out, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), K, dist)
    return out.reshape(uv.shape)


def camera_maps(options: FilmOptions) -> tuple[np.ndarray, np.ndarray] | None:
    """``cv2.remap`` maps that turn the level pinhole image into what the camera of
    ``options`` shows (its tilt, its roll, then its lens): for every pixel of the shown
    image, where it lies in the level pinhole image; None for a level pinhole."""
    lens = options.lens()
    if lens is None and options.roll_deg == 0.0 and options.tilt_deg == 0.0:
        return None
    w, h = options.width, options.height
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    pts = np.stack([u.ravel(), v.ravel()], axis=-1)
    if lens is not None:
        K = np.asarray(lens["camera_matrix"], float)
        dist = np.asarray(lens["dist_coeffs"], float)
        pts = cv2.undistortPoints(pts.reshape(-1, 1, 2), K, dist, P=K).reshape(-1, 2)
    pts = rolled_px(pts, -options.roll_deg, width=w, height=h)
    pts = tilted_px(pts, -options.tilt_deg, width=w, height=h)
    src = pts.reshape(h, w, 2).astype(np.float32)
    return src[..., 0], src[..., 1]


def camera_px(uv: np.ndarray, options: FilmOptions) -> np.ndarray:
    """Level pinhole pixels ``(..., 2)`` as the camera of ``options`` shows them."""
    uv = tilted_px(uv, options.tilt_deg, width=options.width, height=options.height)
    uv = rolled_px(uv, options.roll_deg, width=options.width, height=options.height)
    lens = options.lens()
    return distort_px(uv, lens) if lens else uv


def nearer_view(view: View, options: FilmOptions, *, figure_top_m: float) -> View:
    """``view`` zoomed by ``options.zoom`` about the walk's middle (the figure's height
    still within the picture, the floor at the same depth below it) and raised."""
    if options.zoom == 1.0 and options.camera_raise_frac == 0.0:
        return view
    zoom = min(options.zoom, 0.94 * view.height / max(figure_top_m * view.px_per_m, 1e-9))
    zoom = max(zoom, 1.0)
    scale = view.px_per_m * zoom
    # the floor stays where it was in the picture, then the camera is raised
    floor_v = view.to_px(np.array([view.centre_xy_m[0], 0.0]))[1]
    below_px = floor_v - (view.height / 2 - 0.5)
    centre_y = below_px / scale + options.camera_raise_frac * view.height / scale
    # the head and the floor kept in the picture
    centre_y = max(centre_y, figure_top_m - 0.47 * view.height / scale)
    centre_y = min(centre_y, 0.45 * view.height / scale)
    return replace(view, centre_xy_m=(view.centre_xy_m[0], float(centre_y)), px_per_m=scale)
