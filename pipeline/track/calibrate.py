"""``rotosynth calibrate``: lens intrinsics, distortion and scale from a checkerboard video.

Every few frames the board's inner corners are found (``cv2.findChessboardCorners`` and
``cv2.cornerSubPix``); ``cv2.calibrateCamera`` fits the camera matrix and distortion.
The scale (``px_per_m``) is that of the board in the frame where it faces the camera
most squarely — hold it there once, upright in the walking plane. That frame's board pose
also gives ``facing_rotation``: the rotation that turns the camera to face the walking
plane squarely (a camera pitched down at the walk, or panned), which the tracker applies
to the undistorted pixels (``K R K⁻¹``) so that verticals stop converging and the scale
is the same at every height in the picture.
"""

from __future__ import annotations

import json
import os

import cv2
import numpy as np

from ..core.errors import BadInput
from ..formats.atomic import write_text_atomic
from ..formats.calibration_io import Lens
from ..formats.video import iter_frames, probe_video


def board_points(pattern: tuple[int, int], square_m: float) -> np.ndarray:
    """Inner-corner positions on the board, ``(cols * rows, 3)`` m (z = 0)."""
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float32)
    return np.hstack([grid * square_m, np.zeros((len(grid), 1), np.float32)])


def calibrate_video(
    video: str | os.PathLike,
    *,
    pattern: tuple[int, int] = (9, 6),
    square_m: float = 0.025,
    max_views: int = 40,
) -> dict:
    """Calibrate from a video of a checkerboard; raises ``BadInput`` if it is not seen."""
    meta = probe_video(video)
    total = meta["frames"] or 300
    stride = max(1, total // (3 * max_views))
    obj = board_points(pattern, square_m)
    views, size = [], None
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-4)
    for k, (_, frame) in enumerate(iter_frames(video)):
        if k % stride or len(views) >= max_views:
            continue
        gray = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
        size = gray.shape[::-1]
        ok, corners = cv2.findChessboardCorners(gray, pattern, None)
        if ok:
            views.append(cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria))
    if len(views) < 3:
        raise BadInput(
            f"{video}: a {pattern[0]}x{pattern[1]} checkerboard was found in "
            f"{len(views)} frames (need at least 3)"
        )
    rms, K, dist, rvecs, _ = cv2.calibrateCamera([obj] * len(views), views, size, None, None)
    # the most frontal view gives the plane's scale: px per metre on the board
    tilts = [abs(cv2.Rodrigues(r)[0][2, 2]) for r in rvecs]
    best = int(np.argmax(tilts))
    facing = facing_rotation(cv2.Rodrigues(rvecs[best])[0][:, 2])
    undist = cv2.undistortPoints(views[best], K, dist, P=K).reshape(-1, 2)
    undist = faced_pixels(undist, K, facing)
    cols = pattern[0]
    grid = undist.reshape(pattern[1], cols, 2)
    step = np.concatenate(
        [
            np.linalg.norm(np.diff(grid, axis=1), axis=-1).ravel(),
            np.linalg.norm(np.diff(grid, axis=0), axis=-1).ravel(),
        ]
    )
    return {
        "camera_matrix": K.tolist(),
        "dist_coeffs": dist.ravel().tolist(),
        "image_size": list(size),
        "rms_reprojection_px": float(rms),
        "views": len(views),
        "px_per_m": float(np.median(step) / square_m),
        "facing_rotation": facing.tolist(),
        "pattern": list(pattern),
        "square_m": square_m,
    }


def facing_rotation(normal: np.ndarray) -> np.ndarray:
    """The least rotation ``(3, 3)`` that turns camera coordinates so that the plane of
    normal ``normal`` (camera coordinates) faces the camera squarely (its normal onto the
    optical axis), with no turn about that axis (a roll stays the floor's to show)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n) * (1.0 if n[2] >= 0 else -1.0)
    axis = np.cross(n, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(n[2])
    if s < 1e-12:
        return np.eye(3)
    return cv2.Rodrigues(axis / s * np.arctan2(s, c))[0]


def _facing(camera_matrix, rotation) -> tuple[np.ndarray, np.ndarray]:
    """``K R K⁻¹`` and the shift ``(2,)`` px that brings the principal point's image back
    to the principal point."""
    K = np.asarray(camera_matrix, dtype=float)
    turned = K @ np.asarray(rotation, dtype=float) @ np.linalg.inv(K)
    centre = turned @ np.array([K[0, 2], K[1, 2], 1.0])
    return turned, np.array([K[0, 2], K[1, 2]]) - centre[:2] / centre[2]


def facing_homography(camera_matrix, rotation) -> np.ndarray:
    """``(3, 3)``: undistorted pixels to those of the camera turned by ``rotation`` to face
    the walking plane (:func:`facing_rotation`), ``K R K⁻¹``, shifted so that the picture's
    centre (the principal point) stays where it is: the walking plane's pictures differ
    by a similarity alone, and the tracker's pixels stay about the picture's."""
    turned, shift = _facing(camera_matrix, rotation)
    return np.array([[1.0, 0.0, shift[0]], [0.0, 1.0, shift[1]], [0.0, 0.0, 1.0]]) @ turned


def faced_pixels(uv: np.ndarray, camera_matrix, rotation) -> np.ndarray:
    """Undistorted pixels ``(..., 2)`` as the camera turned to face the walking plane sees
    them (:func:`facing_homography`)."""
    H = facing_homography(camera_matrix, rotation)
    flat = uv.reshape(-1, 2)
    q = np.column_stack([flat, np.ones(len(flat))]) @ H.T
    return (q[:, :2] / q[:, 2:3]).reshape(uv.shape)


def faced_principal_px(camera_matrix, rotation) -> tuple[float, float]:
    """Where the turned camera's optical axis meets its picture, in faced pixels: its
    principal point (``K``'s, in ``K R K⁻¹``'s picture) moved by the facing shift."""
    _, shift = _facing(camera_matrix, rotation)
    K = np.asarray(camera_matrix, dtype=float)
    return float(K[0, 2] + shift[0]), float(K[1, 2] + shift[1])


def write_calibration(path: str | os.PathLike, calibration: dict) -> None:
    write_text_atomic(path, json.dumps(calibration, indent=2) + "\n")


def undistort_pixels(uv: np.ndarray, lens: Lens) -> np.ndarray:
    """Marker pixels ``(..., 2)`` with the distortion of ``lens`` removed (same camera
    matrix)."""
    K, dist = lens.matrices()
    flat = uv.reshape(-1, 2)
    ok = np.all(np.isfinite(flat), axis=1)
    out = np.full_like(flat, np.nan)
    if ok.any():
        pts = flat[ok].astype(np.float64).reshape(-1, 1, 2)
        out[ok] = cv2.undistortPoints(pts, K, dist, P=K).reshape(-1, 2)
    return out.reshape(uv.shape)
