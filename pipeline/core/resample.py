"""Re-sampling: a motion at other times, and filling the gaps of a sampled series.

One resampler (:func:`states_at`, :func:`frames_at`, :func:`resampled`) serves the
renderer, the film maker and the editor; one gap filler (:func:`fill_gaps`) serves
the tracker, the lab-file importer and the rough complete series of the skeleton
estimate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline

from .filters import even_grid
from .motion import Motion

Interpolation = Literal["linear", "cubic"]


def states_at(
    motion: Motion, at_s: np.ndarray, *, kind: Interpolation = "linear"
) -> tuple[np.ndarray, np.ndarray]:
    """The motion's hip ``(m, 2)`` m and angles ``(m, 7)`` rad at the times ``at_s``.

    ``kind="linear"`` interpolates each column linearly, holding the first / last frame
    outside the motion's span; ``"cubic"`` evaluates a cubic spline through the frames.

    Parameters
    ----------
    at_s : (m,) float, s
        Times on the motion's own clock.
    """
    t = motion.time_s
    if kind == "cubic":
        return (
            CubicSpline(t, motion.hip_xy_m, axis=0)(at_s),
            CubicSpline(t, motion.angles_rad, axis=0)(at_s),
        )
    at = np.clip(at_s, t[0], t[-1])

    def linear(values: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(at, t, values[:, k]) for k in range(values.shape[1])], -1)

    return linear(motion.hip_xy_m), linear(motion.angles_rad)


def frames_at(time_s: np.ndarray, at_s: np.ndarray, *, lead_s: float) -> np.ndarray:
    """Index ``(m,)`` of the first frame at or after ``at_s - lead_s`` (clipped to the clip).

    With ``lead_s`` half a frame, the frame nearest each time (ties to the later);
    with a tiny ``lead_s``, the frame at or just after it. Used for the per-frame labels
    (contacts, phases) of a re-sampled motion.

    Parameters
    ----------
    time_s : (n,) float, s
        The frames' times, increasing.
    at_s : (m,) float, s
    """
    return np.clip(np.searchsorted(time_s, np.asarray(at_s) - lead_s), 0, len(time_s) - 1)


def resampled(motion: Motion, source_time_s: np.ndarray, *, time_s: np.ndarray) -> Motion:
    """``motion`` sampled at ``source_time_s`` (its own times) and stamped ``time_s``.

    Hip and angles by cubic splines; contacts and phases of the frame nearest each
    sample (:func:`frames_at` with half a frame's lead); events as they were.

    Parameters
    ----------
    source_time_s, time_s : (n,) float, s
    """
    hip, angles = states_at(motion, source_time_s, kind="cubic")
    nearest = frames_at(motion.time_s, source_time_s, lead_s=0.5 / motion.fps)
    return motion.with_(
        time_s=time_s,
        hip_xy_m=hip,
        angles_rad=angles,
        contact=np.asarray(motion.contact)[nearest],
        phase=np.asarray(motion.phase)[nearest],
    )


def evenly_resampled(motion: Motion) -> Motion:
    """``motion`` on an even grid at its median step, from its first frame to its last
    (:func:`resampled`): a variable frame rate's frames for the stages that need an
    even one."""
    grid = even_grid(motion.time_s)
    return resampled(motion, grid, time_s=grid)


@dataclass(frozen=True)
class GapFill:
    """What :func:`fill_gaps` did.

    Attributes
    ----------
    values : (n, k) float
        The series with its filled gaps.
    filled : (n,) bool
        True at the frames it filled.
    open_runs : list of (start, stop)
        The frame ranges ``[start, stop)`` of the gaps it left open.
    """

    values: np.ndarray
    filled: np.ndarray
    open_runs: list[tuple[int, int]]


def gap_runs(missing: np.ndarray) -> list[tuple[int, int]]:
    """The ``[start, stop)`` frame ranges of the runs of True in ``missing`` ``(n,)``."""
    d = np.diff(np.r_[0, np.asarray(missing, dtype=int), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def fill_gaps(
    values: np.ndarray,
    time_s: np.ndarray,
    *,
    kind: Interpolation = "cubic",
    min_known: int = 2,
    max_gap_s: float = np.inf,
    max_end_gap_s: float = np.inf,
    end_fit_samples: int | None = None,
) -> GapFill:
    """Fill the gaps (rows with a NaN) of a series through its known rows.

    A gap between known rows spanning at most ``max_gap_s`` (from the known row before
    it to the one after) is filled by the interpolant (``kind``: a cubic spline, or
    straight lines) through all the known rows. A gap at the start or end shorter than
    ``max_end_gap_s`` holds the nearest known value, or, with ``end_fit_samples``,
    follows the straight line fitted to that many nearest known rows (a spline's end
    piece would amplify their noise). Longer gaps stay NaN and are reported; with fewer
    than ``min_known`` known rows nothing is filled and the whole series is one open run.

    Parameters
    ----------
    values : (n, k) float
    time_s : (n,) float, s
        Increasing sample times (or any increasing abscissa, e.g. frame numbers).

    Returns
    -------
    GapFill
    """
    out = np.array(values, dtype=float)
    n = len(time_s)
    known = np.isfinite(out).all(axis=1)
    filled = np.zeros(n, dtype=bool)
    if known.sum() < min_known:
        return GapFill(out, filled, [(0, n)] if n else [])
    t_known = time_s[known]
    at = _interpolant(t_known, out[known], kind)
    rows = np.flatnonzero(known)
    open_runs = []
    for a, b in gap_runs(~known):
        if 0 < a and b < n:
            if time_s[b] - time_s[a - 1] > max_gap_s + 1e-9:
                open_runs.append((a, b))
                continue
            out[a:b] = at(time_s[a:b])
        else:  # from the first frame on, or to the last
            if time_s[b - 1] - time_s[a] >= max_end_gap_s - 1e-9:
                open_runs.append((a, b))
                continue
            if end_fit_samples is None:
                out[a:b] = at(np.clip(time_s[a:b], t_known[0], t_known[-1]))
            else:
                near = rows[:end_fit_samples] if a == 0 else rows[-end_fit_samples:]
                for c in range(out.shape[1]):
                    slope, icpt = np.polyfit(time_s[near], out[near, c], 1)
                    out[a:b, c] = icpt + slope * time_s[a:b]
        filled[a:b] = True
    return GapFill(out, filled, open_runs)


def _interpolant(t: np.ndarray, values: np.ndarray, kind: Interpolation):
    """``f(at) -> (m, k)``: the cubic spline or the broken line through ``values`` (n, k)."""
    if kind == "cubic":
        return CubicSpline(t, values, axis=0)
    return lambda at: np.stack([np.interp(at, t, values[:, c]) for c in range(values.shape[1])], -1)
