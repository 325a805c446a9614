"""A calibration file (``rotosynth calibrate``'s JSON, or one written by hand) read once,
at the edge, into frozen dataclasses: the scale ``px_per_m`` and, where the file gives
one, the lens (its camera matrix and distortion coefficients, OpenCV's layout, and the
rotation that turns the camera to face the walking plane).

The writer is ``pipeline.track.calibrate.write_calibration``. A malformed file is
:class:`~pipeline.core.errors.BadInput` naming the file and the field, before the video
is opened.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from .tomlio import read_json

#: Lengths of a distortion-coefficient vector OpenCV takes.
DIST_LENGTHS = (4, 5, 8, 12, 14)


@dataclass(frozen=True)
class Lens:
    """A camera's intrinsics: ``camera_matrix_px`` the 3 x 3 matrix (rows; focal lengths
    and principal point in pixels), ``dist_coeffs`` OpenCV's distortion coefficients
    (``k1, k2, p1, p2[, k3, ...]``, dimensionless; zeros: none), ``facing_rotation`` the
    3 x 3 rotation (rows) that turns the camera to face the walking plane squarely (None:
    it faces it already; ``pipeline.track.calibrate.facing_rotation``)."""

    camera_matrix_px: tuple[tuple[float, float, float], ...]
    dist_coeffs: tuple[float, ...]
    facing_rotation: tuple[tuple[float, float, float], ...] | None = None

    @property
    def principal_px(self) -> tuple[float, float]:
        """The principal point ``(cx, cy)`` px."""
        return self.camera_matrix_px[0][2], self.camera_matrix_px[1][2]

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K (3, 3), dist (n,))`` as float arrays, as OpenCV takes them."""
        return np.asarray(self.camera_matrix_px, dtype=float), np.asarray(self.dist_coeffs, float)


@dataclass(frozen=True)
class Calibration:
    """A checked calibration: ``px_per_m`` the scale in the walking plane (px per m),
    ``lens`` the camera's (None: no camera matrix given, the pixels taken as they are)."""

    px_per_m: float
    lens: Lens | None = None


def read_calibration(path: str | os.PathLike) -> Calibration:
    """The :class:`Calibration` of the JSON file at ``path``: a table with a positive
    finite ``px_per_m`` and, optionally, a ``camera_matrix`` (then also, optionally, its
    ``dist_coeffs``: :func:`lens_of`)."""
    where = str(path)
    cal = read_json(path, what="calibration")
    if not isinstance(cal, dict):
        raise BadInput(f"{where}: expected a JSON object")
    try:
        px_per_m = float(cal["px_per_m"])
    except (ValueError, KeyError, TypeError) as exc:
        raise BadInput(f"{where}: needs a positive px_per_m ({exc})") from None
    if not (px_per_m > 0 and math.isfinite(px_per_m)):
        raise BadInput(f"{where}: px_per_m must be a positive finite number")
    for key in ("dist_coeffs", "facing_rotation"):  # else silently unused
        if key in cal and "camera_matrix" not in cal:
            raise BadInput(f"{where}: {key} given without its camera_matrix")
    lens = lens_of(cal, where=where) if "camera_matrix" in cal else None
    return Calibration(px_per_m=px_per_m, lens=lens)


def lens_of(table: dict, *, where: str) -> Lens:
    """The :class:`Lens` of a table with a ``camera_matrix`` (and ``dist_coeffs``): a 3 x 3
    finite matrix with positive focal lengths and 4, 5, 8, 12 or 14 finite coefficients
    (none given: no distortion); ``BadInput`` naming the field otherwise."""
    try:
        k = np.asarray(table["camera_matrix"], dtype=float)
    except (TypeError, ValueError):
        k = np.zeros(0)
    if k.shape != (3, 3) or not np.isfinite(k).all() or not (k[0, 0] > 0 and k[1, 1] > 0):
        raise BadInput(f"{where}: camera_matrix must be 3 x 3 finite numbers with positive fx, fy")
    try:
        dist = np.asarray(table.get("dist_coeffs", [0.0] * 5), dtype=float).ravel()
    except (TypeError, ValueError):
        dist = np.zeros(0)
    if dist.size not in DIST_LENGTHS or not np.isfinite(dist).all():
        raise BadInput(f"{where}: dist_coeffs must be 4, 5, 8, 12 or 14 finite numbers")
    return Lens(
        camera_matrix_px=_rows(k),
        dist_coeffs=tuple(float(v) for v in dist),
        facing_rotation=_facing(table, where=where),
    )


def _rows(a: np.ndarray) -> tuple:
    return tuple(tuple(float(v) for v in row) for row in a)


def _facing(table: dict, *, where: str) -> tuple | None:
    """A table's ``facing_rotation`` checked: a 3 x 3 rotation matrix to 1e-3 (as one typed
    to four decimals is), made exactly orthonormal (None: not given)."""
    if "facing_rotation" not in table:
        return None
    try:
        r = np.asarray(table["facing_rotation"], dtype=float)
    except (TypeError, ValueError):
        r = np.zeros(0)
    if (
        r.shape != (3, 3)
        or not np.isfinite(r).all()
        or not np.allclose(r @ r.T, np.eye(3), atol=1e-3)
        or np.linalg.det(r) < 0
    ):
        raise BadInput(f"{where}: facing_rotation must be a 3 x 3 rotation matrix")
    u, _, vt = np.linalg.svd(r)
    return _rows(u @ vt)
