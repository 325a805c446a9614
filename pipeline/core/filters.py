"""The zero-lag Butterworth low-pass the tracker applies, reusable wherever it is undone
or matched (identification filters its regressors the same way)."""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, filtfilt


def lowpass_record(cutoff_hz: float, *, order: int = 4) -> dict:
    """How a motion was smoothed, as ``motion.json`` records it (``filter``)."""
    return {"kind": "butterworth", "order": order, "cutoff_hz": float(cutoff_hz)}


def zero_lag_lowpass(x: np.ndarray, *, fps: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """``x`` low-passed along axis 0 forwards and backwards (no lag).

    Parameters
    ----------
    x : (n_frames, ...) float
    fps, cutoff_hz : float
        Sampling and cut-off frequency (the cut-off is clamped below Nyquist).
    order : int
        Order of the Butterworth design (the two passes square its response).

    Returns ``x`` unchanged when it has too few frames for the filter's padding
    (``3 * (order + 1)`` or fewer).
    """
    x = np.asarray(x, dtype=float)
    if len(x) <= 3 * (order + 1):
        return x
    b, a = butter(order, min(cutoff_hz / (fps / 2), 0.99))
    return filtfilt(b, a, x, axis=0)


#: frame steps within this share of their median are one rate (a clock's rounding)
EVEN_STEP_SHARE = 0.01


def even_grid(time_s: np.ndarray) -> np.ndarray:
    """An even grid ``(m,)`` s at the median step of ``time_s`` ``(n,)`` s (the camera's
    own rate, where a variable rate slowed it), from the first time to the last."""
    t = np.asarray(time_s, dtype=float)
    step = float(np.median(np.diff(t)))
    return t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1)


def evenly_timed(time_s: np.ndarray) -> bool:
    """Whether frames at ``time_s`` ``(n,)`` s are evenly spaced (within
    :data:`EVEN_STEP_SHARE` of their median step)."""
    dt = np.diff(np.asarray(time_s, dtype=float))
    if not dt.size:
        return True
    step = float(np.median(dt))
    return bool(np.max(np.abs(dt - step)) <= EVEN_STEP_SHARE * step)


def zero_lag_lowpass_at(
    x: np.ndarray, *, time_s: np.ndarray, cutoff_hz: float, order: int = 4
) -> np.ndarray:
    """:func:`zero_lag_lowpass` of samples ``x`` ``(n_frames, ...)`` taken at ``time_s``
    ``(n_frames,)`` s, evenly spaced or not (a phone's variable frame rate).

    Evenly spaced samples are filtered as they are. Others are interpolated linearly
    onto an even grid at their shortest common step (the median, the camera's own
    rate), filtered there, and read back at ``time_s``: a filter run over the samples
    as if evenly spaced would cut a slower stretch off at a lower frequency.
    """
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(x, dtype=float)
    step = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    if evenly_timed(t):
        return zero_lag_lowpass(x, fps=1.0 / step, cutoff_hz=cutoff_hz, order=order)
    grid = even_grid(t)
    flat = x.reshape(len(t), -1)
    on_grid = np.column_stack([np.interp(grid, t, col) for col in flat.T])
    smooth = zero_lag_lowpass(on_grid, fps=1.0 / step, cutoff_hz=cutoff_hz, order=order)
    back = np.column_stack([np.interp(t, grid, col) for col in smooth.T])
    return back.reshape(x.shape)
