"""The weak (integral) form of ``q̈ = Θ(q, q̇) ξ``: no second derivative of ``q`` needed.

Each test function ``φ(t) = (1 − s²)^p``, ``s = (t − c)/h``, is a bump that vanishes
with its first ``p − 1`` derivatives at ``c ± h``. Integrating by parts twice,
``∫ φ q̈ dt = ∫ φ'' q dt``, so one row of the regression is

``∫ φ'' (q − q(c)) dt  =  Σ_k ξ_k ∫ φ Θ_k dt``

(subtracting ``q(c)`` changes nothing exactly, since ``∫ φ'' = 0``, but removes the
quadrature's error on the mean of ``q``). Smooth columns are summed at the samples
(the rule is spectrally accurate for a bump); *held* columns (a control given per
frame and held until the next frame, the indicator of a control level) are
integrated exactly over every frame interval with Gauss–Legendre nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)


@dataclass(frozen=True)
class TestFunctions:
    """Bumps placed inside contiguous runs of frames.

    Parameters
    ----------
    centres : (n_rows,) int
        Frame index of each bump's centre.
    half_width : (n_rows,) int
        Half support in frames.
    power : int
        ``p`` of ``(1 − s²)^p``.
    """

    centres: np.ndarray
    half_width: np.ndarray
    power: int = 6

    def __len__(self) -> int:
        return len(self.centres)


def place_test_functions(
    runs: list[tuple[int, int]],
    *,
    half_width_frames: int,
    min_half_width_frames: int = 3,
    stride_frames: int = 1,
    power: int = 6,
) -> TestFunctions:
    """Bumps inside each run ``[a, b)`` of frames, none crossing a run's ends.

    A bump's half width is ``half_width_frames``, or a quarter of a shorter run (so a
    short run still gives about half its length in rows), but at least
    ``min_half_width_frames``; runs shorter than ``2 * min_half_width_frames + 1``
    frames get none.
    """
    centres, widths = [], []
    for a, b in runs:
        h = max(min(half_width_frames, (b - a - 1) // 4), min_half_width_frames)
        h = min(h, (b - a - 1) // 2)
        if h < min_half_width_frames:
            continue
        c = np.arange(a + h, b - h, stride_frames)
        if len(c) and c[-1] != b - h - 1:
            c = np.append(c, b - h - 1)
        centres.append(c)
        widths.append(np.full(len(c), h))
    if not centres:
        return TestFunctions(np.zeros(0, int), np.zeros(0, int), power)
    return TestFunctions(np.concatenate(centres), np.concatenate(widths), power)


def weak_operators(
    tests: TestFunctions, n_frames: int, *, dt_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quadrature weights of the weak form over ``n_frames`` uniform samples.

    Returns
    -------
    lhs_w : (n_rows, n_frames) float
        ``lhs_w @ q`` = ``∫ φ'' (q − q(c)) dt``.
    smooth_w : (n_rows, n_frames) float
        ``smooth_w @ g`` = ``∫ φ g dt`` for a column sampled at the frames.
    held_w : (n_rows, n_frames) float
        ``held_w @ g`` = ``∫ φ g dt`` for a column held from each frame to the next.
    """
    bump = P.polypow([1.0, 0.0, -1.0], tests.power)
    bump_dd = P.polyder(bump, 2)
    n_rows = len(tests)
    lhs_w = np.zeros((n_rows, n_frames))
    smooth_w = np.zeros((n_rows, n_frames))
    held_w = np.zeros((n_rows, n_frames))
    for r, (c, h) in enumerate(zip(tests.centres, tests.half_width, strict=True)):
        k = np.arange(c - h, c + h + 1)
        s = (k - c) / h
        lhs_w[r, k] = P.polyval(s, bump_dd) * dt_s / (h * dt_s) ** 2
        lhs_w[r, c] -= lhs_w[r, k].sum()
        smooth_w[r, k] = P.polyval(s, bump) * dt_s
        # ∫ of φ over each frame interval [t_m, t_m+1) of the support
        m = k[:-1]
        nodes = (m[:, None] + 0.5 + 0.5 * _GAUSS_X[None, :] - c) / h
        held_w[r, m] = (P.polyval(nodes, bump) @ (0.5 * _GAUSS_W)) * dt_s
    return lhs_w, smooth_w, held_w
