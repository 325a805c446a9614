"""From labelled pixel tracks to world points: outliers, gaps, scale, direction, ground."""

from __future__ import annotations

import numpy as np

from ..core.resample import fill_gaps as fill_series
from ..core.resample import gap_runs
from ..formats.markers_io import FILLED, MEASURED, MISSING

END_FIT_SAMPLES = 5
NEAR_FLOOR_PX = (3.0, 2.0, 1.5, 1.5)  # a planted point's height above its kind's rest, by round
MAX_TILT = 0.12  # the floor's slope in the image, searched (7 deg)
TILT_STEP = 0.0025
STILL_PX_PER_FRAME = 0.5  # a sole point standing on the floor moves less than this
BELT_PX_PER_FRAME = 1.0  # one carried by a treadmill's belt, more than this
MIN_RUN = 3  # consecutive frames of a point carried by the belt that show its direction
STAND_FRAMES = 10  # a sole point still this long stands on the floor: there is no belt


JUMP_NEIGHBOUR_FRAMES = 3  # a sample is judged from measured neighbours this close


def drop_jumps(
    track: np.ndarray,
    time_s: np.ndarray,
    *,
    window: int = 7,
    n_sigma: float = 4.0,
    min_px: float = 3.0,
) -> np.ndarray:
    """NaN where a sample jumps off the path its neighbours give: ``(n, 2)`` -> ``(n, 2)``.

    Each measured sample's residual is its distance from the straight line in time
    between its nearest measured neighbours (within ``JUMP_NEIGHBOUR_FRAMES`` frames on
    each side). A sample is dropped when its residual exceeds ``n_sigma`` times the
    robust scale (1.4826 x median) of the residuals of the ``window`` samples around
    it (less its two neighbours, whose lines it enters), and ``min_px``. At a low frame
    rate a fast foot's own residuals are large, and so is its tolerance; a running
    median of the samples themselves (Hampel's test) drops most samples of a swing's
    take-off there.
    """
    out = track.copy()
    idx = np.flatnonzero(np.isfinite(track[:, 0]))
    if len(idx) < window:
        return out
    x, t = track[idx], time_s[idx]
    reach = JUMP_NEIGHBOUR_FRAMES * float(np.median(np.diff(time_s))) * (1 + 1e-6)
    before, after = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    judged = (before <= reach) & (after <= reach)
    share = (before / (before + after))[:, None]
    line = x[:-2] + share * (x[2:] - x[:-2])
    resid = np.full(len(idx), np.nan)
    resid[1:-1] = np.where(judged, np.linalg.norm(x[1:-1] - line, axis=1), np.nan)
    # per sample, the residuals of the ``window`` samples around it less the two
    # neighbours' (their lines hold it) and its own
    half = window // 2
    padded = np.pad(resid, half + 1, constant_values=np.nan)
    around = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 3)
    around = np.delete(around, [half, half + 1, half + 2], axis=1)
    counted = np.isfinite(around).sum(axis=1) >= 2
    sigma = np.full(len(idx), np.inf)
    with np.errstate(all="ignore"):
        sigma[counted] = 1.4826 * np.nanmedian(around[counted], axis=1)
    jump = np.isfinite(resid) & (resid > np.maximum(n_sigma * sigma, min_px))
    out[idx[jump]] = np.nan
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
    fill = fill_series(
        track,
        time_s,
        min_known=4,
        max_gap_s=max_gap_s,
        max_end_gap_s=max_end_gap_s,
        end_fit_samples=END_FIT_SAMPLES,
    )
    status = np.where(np.isfinite(track[:, 0]), MEASURED, MISSING).astype(np.int8)
    status[fill.filled] = FILLED
    long_gaps = [(float(time_s[a]), float(time_s[b - 1])) for a, b in fill.open_runs]
    return fill.values, status, long_gaps


def ground_line(
    heel_toe_v: np.ndarray,
    heel_toe_u: np.ndarray,
    *,
    kinds=None,
    belt_kind=None,
    min_spread_px: float = 10.0,
) -> tuple[float, float]:
    """``v = a + b u`` through the planted sole points, px.

    Inputs are ``(k, n_frames)`` tracks of the heel and toe markers; ``kinds[k]``:
    the kind of row ``k`` (heels rest alike, toes alike: markers sit at different
    heights on the shoe; default: each row its own). A planted point moves steadily
    (acceleration under 0.5 px/frame², height change under 0.5 px/frame across the
    ground) and lies within ``NEAR_FLOOR_PX`` of its kind's resting height. The tilt
    ``b`` comes from the points standing still (under ``STILL_PX_PER_FRAME``): first
    the tilt up to ``MAX_TILT`` that puts the most of them at rest (a tilted floor
    puts one end higher), then in turn the least-squares slope common to all kinds,
    each with its own intercept, where they stand at places spread over
    ``min_spread_px`` (steps over the floor). On a treadmill, where the belt carries
    the planted points, from those of ``belt_kind`` alone (the toes: a heel rises
    off the belt as the foot rolls, which would read as a tilt); otherwise the
    ground is level. ``a``: the median height on the line of every
    planted point (on a belt too).
    """
    v, u = heel_toe_v, heel_toe_u
    dv, du = np.gradient(v, axis=1), np.gradient(u, axis=1)
    acc = np.maximum(np.abs(np.gradient(du, axis=1)), np.abs(np.gradient(dv, axis=1)))
    ok = np.isfinite(v) & np.isfinite(u) & np.isfinite(acc)
    if not ok.any():
        return float("nan"), 0.0
    kinds = np.arange(len(v)) if kinds is None else np.asarray(kinds)
    steady = ok & (acc < 0.5)

    def planted_at(b: float, near_px: float, points: np.ndarray) -> np.ndarray:
        """Of ``points``, those within ``near_px`` of their kind's rest on a floor of
        tilt ``b`` (height changing under 0.5 px/frame across it)."""
        h = v - b * u
        candidate = points & (np.abs(dv - b * du) < 0.5)
        above = np.full(v.shape, np.inf)  # height above the kind's rest, px
        for kind in np.unique(kinds):
            rows = kinds == kind
            if candidate[rows].sum() >= 5:
                rest = np.quantile(h[rows][candidate[rows]], 0.9)
                above[rows] = np.where(candidate[rows], rest - h[rows], np.inf)
        return above <= near_px

    # the tilt from sole points standing still on the floor: the first, of the tilts
    # up to MAX_TILT, the one that puts the most at rest; then the least-squares slope
    # through those at rest, in turn
    still = steady & (np.abs(du) < STILL_PX_PER_FRAME)
    tilts = np.arange(-MAX_TILT, MAX_TILT + 1e-9, TILT_STEP)

    def most_at_rest(points: np.ndarray) -> float:
        return float(
            tilts[np.argmax([planted_at(t, NEAR_FLOOR_PX[-1], points).sum() for t in tilts])]
        )

    b = _refined_tilt(most_at_rest(still), still, planted_at, u, v, kinds, min_spread_px)
    if b is None:
        # no steps over the floor: on a treadmill, from the sole points of
        # ``belt_kind`` the belt carries (the toe, down from foot-flat to toe-off; a
        # heel rises off the belt as the foot rolls, which would read as a tilt)
        b = 0.0
        # (a foot standing still while the other moves: no belt, the floor level)
        if belt_kind is not None and _longest_run(still) < STAND_FRAMES:
            carried = steady & (np.abs(du) >= BELT_PX_PER_FRAME) & (kinds == belt_kind)[:, None]
            b = _belt_tilt(carried, du, u, v, planted_at, most_at_rest)
    # the ground's height: every steady sole point at rest (on a treadmill's belt too)
    planted = planted_at(b, NEAR_FLOOR_PX[-1], steady)
    if planted.sum() < 5:
        planted = ok & (v >= np.quantile(v[ok], 0.9))
    a = float(np.median((v - b * u)[planted]))
    return a, float(b)


def _belt_tilt(carried, du, u, v, planted_at, most_at_rest) -> float:
    """The floor's tilt from the sole points a belt carries (``carried``, ``(k, n)``):
    first the tilt that puts the most of them at rest (a belt under a rolled camera
    carries them on a slope), then, of those moving at the belt's speed, the slope of
    their paths (:func:`_carried_slope`); 0 where too few are carried."""
    b0 = most_at_rest(carried)
    at_rest = planted_at(b0, NEAR_FLOOR_PX[0], carried)
    if at_rest.sum() < 5:
        return 0.0
    # at the belt's speed (a toe scuffing forward in swing moves otherwise)
    speed = float(np.median(du[at_rest]))
    carried = carried & (np.abs(du - speed) < 0.5 + 0.15 * abs(speed))
    fitted = _carried_slope(u, v, planted_at(b0, NEAR_FLOOR_PX[0], carried))
    return fitted if fitted is not None and abs(fitted) <= MAX_TILT else b0


def _longest_run(points: np.ndarray) -> int:
    """The most consecutive frames any row of ``points`` ``(k, n)`` holds."""
    return max((b - a for row in points for a, b in gap_runs(row)), default=0)


def _carried_slope(u: np.ndarray, v: np.ndarray, carried: np.ndarray) -> float | None:
    """The floor's slope from sole points a belt carries: the least-squares slope of
    ``v`` on ``u`` common to every run of consecutive carried frames of a row, each
    run its own intercept (one stance: the far foot rests higher, and a marker's
    height on the shoe differs from stance to stance), so only the direction the
    belt carries them counts. None without a run of ``MIN_RUN`` frames."""
    runs = [(u[row, a:b], v[row, a:b]) for row in range(len(u)) for a, b in gap_runs(carried[row])]
    pooled = _pooled_slope(runs, min_points=MIN_RUN)
    return None if pooled is None else pooled[1]


def _refined_tilt(b, points, planted_at, u, v, kinds, min_spread_px) -> float | None:
    """The least-squares tilt through ``points`` at rest, from ``b``, in turn; None
    where they stand in one place (or nowhere) or the tilt leaves ``MAX_TILT``."""
    for near_px in NEAR_FLOOR_PX:
        planted = planted_at(b, near_px, points)
        spread, fitted = _common_slope(u, v, planted, kinds) if planted.sum() >= 5 else (0, 0)
        if spread < min_spread_px or abs(fitted) > MAX_TILT:
            return None
        b = fitted
    return float(b)


def _common_slope(
    u: np.ndarray, v: np.ndarray, planted: np.ndarray, kinds: np.ndarray
) -> tuple[float, float]:
    """The rms spread of the planted points about their kind's mean ``u``, px, and
    the slope of ``v`` on ``u`` common to all kinds (each its own intercept)."""
    mine = [planted & (kinds == kind)[:, None] for kind in np.unique(kinds)]
    pooled = _pooled_slope([(u[m], v[m]) for m in mine], min_points=3)
    if pooled is None:
        return 0.0, 0.0
    spread, slope = pooled
    return spread, 0.0 if slope is None else slope


def _pooled_slope(groups, *, min_points: int) -> tuple[float, float | None] | None:
    """Of ``groups`` (pairs of ``u, v`` arrays, px) those of ``min_points`` points or
    more, each about its own mean: the rms spread of their ``u`` (px) and the
    least-squares slope of ``v`` on ``u`` common to them (None where ``u`` does not
    vary); None without such a group."""
    kept = [(uu, vv) for uu, vv in groups if len(uu) >= min_points]
    if not kept:
        return None
    du = np.concatenate([uu - uu.mean() for uu, _ in kept])
    dv = np.concatenate([vv - vv.mean() for _, vv in kept])
    ss = float(np.sum(du**2))
    return float(np.sqrt(ss / len(du))), float(np.sum(du * dv) / ss) if ss > 0 else None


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
