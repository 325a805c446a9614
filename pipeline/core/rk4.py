"""The one classical Runge–Kutta (RK4) step every integrator of the project takes.

The step's arithmetic, a stage's state ``y + c k`` and the weighted sum
``y + h/6 (k1 + 2 k2 + 2 k3 + k4)``, lives in two compiled (numba) kernels:

* the compiled integrators (:mod:`synth.control.integrate`, :mod:`synth.control.costate`) call them from
  their own compiled loops, with the model's rates written into the rows of one work
  array (:func:`rk4_stage_row`, :func:`rk4_advance_rows`);
* :func:`rk4_step` drives them for a rate given as a Python callable: the simulated
  swing sample, identification's re-simulation and the learner's path for models
  given as callables.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

__all__ = ["rk4_advance", "rk4_advance_rows", "rk4_stage", "rk4_stage_row", "rk4_step"]


@njit(cache=True, inline="always")
def rk4_stage(tmp, y, c, k):
    """An RK4 stage's state: ``tmp = y + c k`` (all ``(m,)``)."""
    for j in range(y.shape[0]):
        tmp[j] = y[j] + c * k[j]


@njit(cache=True, inline="always")
def rk4_advance(y, h, k1, k2, k3, k4):
    """The RK4 step of length ``h`` from its four stages' rates (``y`` overwritten)."""
    for j in range(y.shape[0]):
        y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, inline="always")
def rk4_stage_row(tmp, y, c, k, st):
    """:func:`rk4_stage` with the rates in row ``st`` of ``k : (4, m)``."""
    for j in range(y.shape[0]):
        tmp[j] = y[j] + c * k[st, j]


@njit(cache=True, inline="always")
def rk4_advance_rows(y, h, k):
    """:func:`rk4_advance` with the four stages' rates as the rows of ``k : (4, m)``
    (a compiled loop over the stages writes them there: cheaper than choosing one of
    four arrays per stage)."""
    for j in range(y.shape[0]):
        y[j] += h / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])


def rk4_step(
    rate: Callable[[np.ndarray, float], np.ndarray],
    y: np.ndarray,
    t,
    h: float,
    *,
    clock: tuple | None = None,
) -> np.ndarray:
    """One RK4 step of ``dy/dt = rate(y, t)`` of length ``h`` from ``y`` (not modified).

    Parameters
    ----------
    rate : callable ``(y, t) -> (m,)``
        The rates at a state ``(m,)`` and a time.
    y : (m,) float
    t : float or array
        The time the first stage reads.
    h : float
        The step, in the unit of ``y``'s rates.
    clock : (t_mid, t_end), optional
        The times the two middle stages and the last stage read (default ``t + h/2``,
        ``t + h``): for a rate whose clock counts in another unit (frames), or whose
        input is piecewise in time and is read just inside the step.

    Returns
    -------
    (m,) float
        The state after the step.
    """
    t_mid, t_end = (t + 0.5 * h, t + h) if clock is None else clock
    y = np.ascontiguousarray(y, dtype=float)
    k1 = np.ascontiguousarray(rate(y, t), dtype=float)
    s2, s3, s4 = np.empty_like(y), np.empty_like(y), np.empty_like(y)
    rk4_stage(s2, y, 0.5 * h, k1)
    k2 = np.ascontiguousarray(rate(s2, t_mid), dtype=float)
    rk4_stage(s3, y, 0.5 * h, k2)
    k3 = np.ascontiguousarray(rate(s3, t_mid), dtype=float)
    rk4_stage(s4, y, h, k3)
    k4 = np.ascontiguousarray(rate(s4, t_end), dtype=float)
    out = y.copy()
    rk4_advance(out, h, k1, k2, k3, k4)
    return out
