"""Markers not seen, filled from the skeleton: the rigid foot and the two-link leg.

A swinging foot's discs drop out for tenths of a second (smeared, hidden by the other
leg); a straight line or spline across such a gap cuts the foot's arc. Here a foot
marker is placed from the others by the foot's rigid ankle–heel–toe triangle as the
clip shows it (in pixels, so the camera's own projection is kept), and a knee from
the hip and ankle by the thigh's and shank's lengths, bent the way the clip's knees
bend. Only what the skeleton determines is filled; the rest is left to the gap filler.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..core.motion import ankle_in_foot_frame
from ..core.skeleton import MARKERS, SIDES

_I = {m: i for i, m in enumerate(MARKERS)}


def _foot_shape(h: np.ndarray, t: np.ndarray, a: np.ndarray) -> np.ndarray | None:
    """Median foot triangle, ``(3, 2)`` px: heel at the origin, toe on +x, the ankle."""
    length = np.linalg.norm(t - h, axis=-1)
    local = ankle_in_foot_frame(h, t, a)
    ok = np.isfinite(local[:, 0]) & np.isfinite(length)
    if ok.sum() < 5:
        return None
    ax, ay = np.median(local[ok], axis=0)
    return np.array([[0.0, 0.0], [float(np.median(length[ok])), 0.0], [ax, ay]])


def _feet(uv: np.ndarray):
    """Per foot with a shape in the clip: its ``[heel, toe, ankle]`` columns of ``uv``
    and its median triangle (:func:`_foot_shape`)."""
    for side in SIDES:
        cols = [_I[f"{p}_{side}"] for p in ("heel", "toe", "ankle")]
        shape = _foot_shape(*(uv[:, c] for c in cols))
        if shape is not None:
            yield cols, shape


def _place(shape: np.ndarray, seen: list[int], pts: list[np.ndarray], angle: float | None):
    """The foot's three points from the seen ones (two: rotation from them; one: the
    given image angle of heel -> toe)."""
    if len(seen) >= 2:
        i, j = seen[:2]
        d_img = pts[1] - pts[0]
        d_loc = shape[j] - shape[i]
        angle = np.arctan2(d_img[1], d_img[0]) - np.arctan2(d_loc[1], d_loc[0])
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    world = shape @ rot.T
    return world + (pts[0] - world[seen[0]])


SHAPE_SIGMAS = 4.0  # a foot marker this many robust sigmas off the foot's shape ...
SHAPE_MIN_PX = 1.5  # ... and this far, is set aside (and placed from the other two)


def drop_off_shape(uv: np.ndarray) -> np.ndarray:
    """Foot markers measured off their foot's rigid shape, set aside (NaN).

    In each frame with a foot's three markers measured, the clip's median foot
    triangle is fitted to them (rotation and shift, least squares); the marker
    farthest from its fitted place is set aside when its distance exceeds
    ``SHAPE_SIGMAS`` robust standard deviations of the clip's distances and
    ``SHAPE_MIN_PX`` (a fast disc's streak measured in part: its centre lags or
    leads along the motion). ``uv``: ``(n_frames, n_markers, 2)`` px, NaN unseen.
    """
    out = uv.copy()
    for cols, shape in _feet(uv):
        pts = uv[:, cols]
        full = np.isfinite(pts[..., 0]).all(axis=1)
        if full.sum() < 5:
            continue
        p = pts[full] - pts[full].mean(axis=1, keepdims=True)
        s = shape - shape.mean(axis=0)
        cross = (s[None, :, 0] * p[..., 1] - s[None, :, 1] * p[..., 0]).sum(axis=1)
        dot = (s[None] * p).sum(axis=(1, 2))
        ang = np.arctan2(cross, dot)
        c, si = np.cos(ang)[:, None], np.sin(ang)[:, None]
        fitted = np.stack([c * s[:, 0] - si * s[:, 1], si * s[:, 0] + c * s[:, 1]], axis=-1)
        resid = np.linalg.norm(p - fitted, axis=-1)  # (f, 3)
        tol = max(SHAPE_SIGMAS * 1.4826 * float(np.median(resid)), SHAPE_MIN_PX)
        worst = np.argmax(resid, axis=1)
        off = resid[np.arange(len(resid)), worst] > tol
        frames = np.flatnonzero(full)[off]
        out[frames, np.asarray(cols)[worst[off]]] = np.nan
    return out


def fill_from_skeleton(
    uv: np.ndarray, time_s: np.ndarray, *, max_gap_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Foot markers and knees that the skeleton places, where not measured.

    Parameters
    ----------
    uv : (n_frames, n_markers, 2) float, px; NaN where not measured (``MARKERS`` order)
    max_gap_s : a foot seen by one marker only is placed at the foot angle interpolated
        over gaps up to this long

    Returns
    -------
    uv : (n_frames, n_markers, 2) float, px, with the skeleton's fills
    filled : (n_frames, n_markers) bool
    """
    out = uv.copy()
    seen0 = np.isfinite(uv[..., 0])
    for cols, shape in _feet(uv):
        seen = seen0[:, cols]
        # the heel -> toe image angle where the foot is fixed by two or more markers
        angle = np.full(len(uv), np.nan)
        for t in np.flatnonzero(seen.sum(axis=1) >= 2):
            k = [j for j in range(3) if seen[t, j]]
            placed = _place(shape, k, [uv[t, cols[j]] for j in k], None)
            angle[t] = np.arctan2(*(placed[1] - placed[0])[::-1])
        known = np.isfinite(angle)
        if known.sum() >= 2:
            unwrapped = np.unwrap(angle[known])
            interp = np.interp(time_s, time_s[known], unwrapped)
            near = _within_gap(known, time_s, max_gap_s)
            angle = np.where(known, angle, np.where(near, interp, np.nan))
        for t in np.flatnonzero((seen.sum(axis=1) >= 1) & (seen.sum(axis=1) < 3)):
            k = [j for j in range(3) if seen[t, j]]
            if len(k) == 1 and not np.isfinite(angle[t]):
                continue
            placed = _place(shape, k, [uv[t, cols[j]] for j in k], angle[t])
            for j in range(3):
                if not seen[t, j]:
                    out[t, cols[j]] = placed[j]
    for side in SIDES:
        _fill_knees(out, seen0, side)
    filled = np.isfinite(out[..., 0]) & ~seen0
    return out, filled


def _fill_knees(out: np.ndarray, seen0: np.ndarray, side: str) -> None:
    """A knee not seen, from the hip and ankle (measured or placed) by the thigh's and
    shank's median lengths, on the side of the hip–ankle line the clip's knees bend to."""
    hip, knee, ankle = (_I[m] for m in ("hip", f"knee_{side}", f"ankle_{side}"))
    h, k, a = out[:, hip], out[:, knee], out[:, ankle]
    both = seen0[:, knee] & seen0[:, hip] & np.isfinite(a[:, 0])
    if both.sum() < 5:
        return
    thigh = float(np.median(np.linalg.norm(k[both] - h[both], axis=-1)))
    shank = float(np.median(np.linalg.norm(a[both] - k[both], axis=-1)))
    ha, hk = a - h, k - h
    bend = float(np.sign(np.median((ha[:, 0] * hk[:, 1] - ha[:, 1] * hk[:, 0])[both])))
    need = ~seen0[:, knee] & np.isfinite(h[:, 0]) & np.isfinite(a[:, 0])
    d = np.linalg.norm(ha, axis=-1)
    ok = need & (d > abs(thigh - shank)) & (d < thigh + shank)
    if not ok.any():
        return
    # the point at ``along`` from the hip on the hip–ankle line, ``off`` across it
    along = (thigh**2 - shank**2 + d[ok] ** 2) / (2 * d[ok])
    off = np.sqrt(np.maximum(thigh**2 - along**2, 0.0))
    ex = ha[ok] / d[ok, None]
    ey = np.stack([-ex[:, 1], ex[:, 0]], axis=-1)
    # ey is the side where (a - h) x (k - h) > 0 in image coordinates
    out[ok, knee] = h[ok] + along[:, None] * ex + bend * off[:, None] * ey


def _within_gap(known: np.ndarray, time_s: np.ndarray, max_gap_s: float) -> np.ndarray:
    """Frames inside a run of unknowns no longer than ``max_gap_s``, bounded both sides."""
    out = np.zeros(len(known), bool)
    idx = np.flatnonzero(known)
    for a, b in itertools.pairwise(idx):
        if b - a > 1 and time_s[b] - time_s[a] <= max_gap_s + 1e-9:
            out[a + 1 : b] = True
    return out
