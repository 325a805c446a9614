"""From labelled pixel tracks to world points: outliers, gaps, scale, direction, ground."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import median_filter

from ..markers_io import FILLED, MEASURED, MISSING

END_FIT_SAMPLES = 5


def hampel(
    track: np.ndarray, *, window: int = 7, n_sigma: float = 4.0, min_px: float = 3.0
) -> np.ndarray:
    """NaN where a sample jumps away from its running median: ``(n, 2)`` -> ``(n, 2)``."""
    out = track.copy()
    ok = np.isfinite(track[:, 0])
    if ok.sum() < window:
        return out
    idx = np.flatnonzero(ok)
    for c in range(2):
        values = track[idx, c]
        med = median_filter(values, size=window, mode="nearest")
        mad = median_filter(np.abs(values - med), size=window, mode="nearest")
        bad = np.abs(values - med) > np.maximum(n_sigma * 1.4826 * mad, min_px)
        out[idx[bad]] = np.nan
    return out


def fill_gaps(
    track: np.ndarray, time_s: np.ndarray, *, max_gap_s: float, max_end_gap_s: float = 0.05
) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float]]]:
    """Spline-fill gaps up to ``max_gap_s`` in a ``(n, 2)`` track.

    A gap at the clip's start or end (the marker not yet, or no longer, seen) is
    filled when it is no longer than ``max_end_gap_s`` (a few frames, as a disc hidden
    at the last frame): by the straight line fitted to the nearest ``END_FIT_SAMPLES``
    measured samples (a spline's end piece would amplify their noise).
    Returns the track, the status per frame (MEASURED / FILLED / MISSING) and the
    longer gaps left open as ``(t_start, t_end)``.
    """
    out = track.copy()
    ok = np.isfinite(track[:, 0])
    status = np.where(ok, MEASURED, MISSING).astype(np.int8)
    long_gaps = []
    if ok.sum() < 4:
        return out, status, [(float(time_s[0]), float(time_s[-1]))] if len(time_s) else []
    spline = CubicSpline(time_s[ok], track[ok], axis=0)
    d = np.diff(np.r_[0, (~ok).astype(int), 0])
    measured = np.flatnonzero(ok)
    for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True):
        if 0 < a and b < len(time_s):
            if time_s[b] - time_s[a - 1] > max_gap_s + 1e-9:
                long_gaps.append((float(time_s[a]), float(time_s[b - 1])))
                continue
            out[a:b] = spline(time_s[a:b])
        else:  # from the first frame on, or to the last
            if time_s[b - 1] - time_s[a] >= max_end_gap_s - 1e-9:
                long_gaps.append((float(time_s[a]), float(time_s[b - 1])))
                continue
            near = measured[:END_FIT_SAMPLES] if a == 0 else measured[-END_FIT_SAMPLES:]
            for c in range(track.shape[1]):
                slope, icpt = np.polyfit(time_s[near], track[near, c], 1)
                out[a:b, c] = icpt + slope * time_s[a:b]
        status[a:b] = FILLED
    return out, status, long_gaps


def ground_line(
    heel_toe_v: np.ndarray, heel_toe_u: np.ndarray, *, min_span_px: float = 100.0
) -> tuple[float, float]:
    """``v = a + b u`` through the planted sole points, px.

    Inputs are ``(k, n_frames)`` tracks of the heel and toe markers. Planted points
    are low (the lowest 30 %) and still in height (|dv| < 0.5 px/frame). The tilt
    ``b`` is fitted only when planted points span at least ``min_span_px``
    horizontally; otherwise the ground is taken as level.
    """
    dv = np.abs(np.gradient(heel_toe_v, axis=1))
    v, u, d = heel_toe_v.ravel(), heel_toe_u.ravel(), dv.ravel()
    ok = np.isfinite(v) & np.isfinite(u) & np.isfinite(d)
    v, u, d = v[ok], u[ok], d[ok]
    planted = (v >= np.quantile(v, 0.7)) & (d < 0.5)
    if planted.sum() < 5:
        planted = v >= np.quantile(v, 0.9)
    level = float(np.median(v[planted]))
    if np.ptp(u[planted]) < min_span_px:
        return level, 0.0
    b, a = np.polyfit(u[planted], v[planted], 1)
    near = planted & (np.abs(v - (a + b * u)) < 2.0)
    if near.sum() >= 5 and np.ptp(u[near]) >= min_span_px:
        b, a = np.polyfit(u[near], v[near], 1)
    return float(a), float(b)


def to_world(
    uv: np.ndarray, *, px_per_m: float, ground: tuple[float, float], mirrored: bool
) -> np.ndarray:
    """Pixels ``(..., 2)`` -> world metres: x forward (mirrored footage flipped), y up
    from the ground line (its tilt removed by rotating the image frame)."""
    a, b = ground
    angle = np.arctan(b)
    u, v = uv[..., 0], uv[..., 1]
    # rotate about the ground line's point at u = 0 so that the ground becomes level
    du, dv = u, v - a
    c, s = np.cos(angle), np.sin(angle)
    ur = c * du + s * dv
    vr = -s * du + c * dv
    x = ur / px_per_m
    y = -vr / px_per_m
    return np.stack([-x if mirrored else x, y], axis=-1)
