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
