"""Velocities and accelerations of measured angles: a registry of pysindy's methods.

Every method is one of pysindy 2.x's differentiation objects, built from options in
physical units (seconds, radians) so one setting suits any frame rate:

=================  ==========================================================  =========
name               pysindy object                                               options
=================  ==========================================================  =========
finite_difference  ``FiniteDifference(order=2)``                               —
savgol             ``SmoothedFiniteDifference`` (Savitzky–Golay smoother)       window_s, polyorder
spline             ``SINDyDerivative(kind="spline")``, smoothing ``s = n σ²``    noise_rad
kalman             ``SINDyDerivative(kind="kalman")``                           alpha
trend_filtered     ``SINDyDerivative(kind="trend_filtered", order=1)``          alpha
=================  ==========================================================  =========

The default, ``savgol`` with a 0.1 s window, was picked by measured error against the
true swing (``benchmarks/identify.py``, figures in ``benchmarks/RESULTS.md``): on tracked
(already low-passed) angles it ties with finite differences (0.026 rad/s velocity RMS);
on raw angles with 0.3° noise it is 2× better than finite differences (0.10 rad/s);
``kalman`` is better there still (0.043 rad/s) but 25× slower than the 2-s budget of a
10-s clip allows.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pysindy as ps

from .errors import IdentifyRefused

DEFAULT_METHOD = "savgol"


@dataclass(frozen=True)
class DerivativeMethod:
    """How a method is built: its defaults and a factory ``(dt_s, n_frames, **params)``."""

    defaults: Mapping[str, float]
    build: Callable[..., ps.BaseDifferentiation]
    min_frames: int


def _odd_window(window_s: float, dt_s: float, polyorder: int) -> int:
    w = max(round(window_s / dt_s), polyorder + 2)
    return w + 1 if w % 2 == 0 else w


def _savgol(dt_s: float, n: int, *, window_s: float, polyorder: float):
    order = int(polyorder)
    window = _odd_window(window_s, dt_s, order)
    if window > n:
        raise IdentifyRefused(f"savgol needs at least {window} frames, the motion has {n}")
    return ps.SmoothedFiniteDifference(
        smoother_kws={"window_length": window, "polyorder": order}, save_smooth=False
    )


METHODS: Mapping[str, DerivativeMethod] = {
    "finite_difference": DerivativeMethod({}, lambda dt, n: ps.FiniteDifference(order=2), 3),
    "savgol": DerivativeMethod({"window_s": 0.1, "polyorder": 3}, _savgol, 5),
    "spline": DerivativeMethod(
        {"noise_rad": 0.002},
        lambda dt, n, *, noise_rad: ps.SINDyDerivative(
            kind="spline", s=n * noise_rad**2, save_smooth=False
        ),
        6,
    ),
    "kalman": DerivativeMethod(
        {"alpha": 1e-4},
        lambda dt, n, *, alpha: ps.SINDyDerivative(kind="kalman", alpha=alpha, save_smooth=False),
        3,
    ),
    "trend_filtered": DerivativeMethod(
        {"alpha": 1e-4},
        lambda dt, n, *, alpha: ps.SINDyDerivative(
            kind="trend_filtered", order=1, alpha=alpha, save_smooth=False
        ),
        5,
    ),
}


def method_params(method: str, params: Mapping[str, float] | None = None) -> dict[str, float]:
    """The method's full option set: its defaults updated with ``params`` (checked)."""
    if method not in METHODS:
        raise IdentifyRefused(f"unknown derivative method {method!r} (one of {', '.join(METHODS)})")
    spec = METHODS[method]
    given = dict(params or {})
    unknown = set(given) - set(spec.defaults)
    if unknown:
        raise IdentifyRefused(f"derivative {method!r} has no option {', '.join(sorted(unknown))}")
    out = {**spec.defaults, **{k: float(v) for k, v in given.items()}}
    if any(not np.isfinite(v) or v <= 0 for v in out.values()):
        raise IdentifyRefused(f"derivative {method!r}: options must be positive numbers")
    return out


def differentiate(
    angles: np.ndarray,
    time_s: np.ndarray,
    *,
    method: str = DEFAULT_METHOD,
    params: Mapping[str, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives of sampled angles.

    Parameters
    ----------
    angles : (n_frames, n_dof) float, rad
    time_s : (n_frames,) float, s
        Increasing sample times (uniform for every method but ``finite_difference``).
    method, params
        A name of ``METHODS`` and its options (see the module docstring).

    Returns
    -------
    q_dot : (n_frames, n_dof) float, rad/s
    q_ddot : (n_frames, n_dof) float, rad/s²
        The method applied twice.
    """
    q = np.asarray(angles, dtype=float)
    t = np.asarray(time_s, dtype=float)
    if q.ndim != 2 or t.shape != (q.shape[0],):
        raise IdentifyRefused("angles must be (n_frames, n_dof) with one time per frame")
    opts = method_params(method, params)
    spec = METHODS[method]
    if q.shape[0] < spec.min_frames:
        raise IdentifyRefused(f"derivative {method!r} needs at least {spec.min_frames} frames")
    dt_s = float(np.median(np.diff(t)))
    diff = spec.build(dt_s, q.shape[0], **opts)
    q_dot = np.asarray(diff(q, t), dtype=float)
    q_ddot = np.asarray(diff(q_dot, t), dtype=float)
    return q_dot, q_ddot
