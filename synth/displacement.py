"""Motion displacement (the paper's eq. 4-6): ``Δq̈ = Δu`` between displaced knots.

Inside each primitive movement ``[t_k, t_k+1]`` the control change ``Δu`` is a train
of ``n_pulses`` equal, non-overlapping trapezoid pulses (the bounded test function of
the paper's Fig. 1: magnitude ``|c|``, slope ``|c| / ramp``), zero at the knots, so
``Δq`` is twice continuously differentiable across movements. The pulse amplitudes
are the minimum-norm ones (``min Σ c²``, i.e. ``min ∫ Δu²`` in this family) that
carry the displacement from ``(Δq_k, Δv_k)`` to ``(Δq_k+1, Δv_k+1)``. Everything is
closed form and linear in the knot states, so an edit can be designed with linear
algebra and then scaled.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np


class EditInfeasible(ValueError):
    """An edit that no displacement within the declared bounds can give."""


@dataclass(frozen=True)
class PulseShape:
    """The trapezoid pulse train of one movement.

    ``ramp_fraction`` is the ramp's share of half a pulse (1 gives triangles).
    """

    n_pulses: int = 2
    ramp_fraction: float = 0.8

    def __post_init__(self) -> None:
        if self.n_pulses < 2:
            raise ValueError("n_pulses must be at least 2")
        if not 0.0 < self.ramp_fraction <= 1.0:
            raise ValueError("ramp_fraction must be in (0, 1]")


def _ramp_power(x: np.ndarray, order: int) -> np.ndarray:
    """``order``-fold integral of the unit ramp ``max(x, 0)``."""
    return np.maximum(x, 0.0) ** (order + 1) / factorial(order + 1)


def trapezoid(t: np.ndarray, start: float, stop: float, ramp: float, order: int) -> np.ndarray:
    """Unit trapezoid on ``[start, stop]`` (``order`` 0) or its first/second integral."""
    return (
        _ramp_power(t - start, order)
        - _ramp_power(t - start - ramp, order)
        - _ramp_power(t - stop + ramp, order)
        + _ramp_power(t - stop, order)
    ) / ramp


@dataclass(frozen=True)
class DisplacementOperator:
    """Linear maps from one DOF's knot states to its displacement on the frames.

    The knot-state vector is ``x = [Δq_0, Δv_0, Δq_1, Δv_1, ...]`` (rad, rad/s).

    Attributes
    ----------
    dq, dv, du : (n_frames, 2 n_knots) float
        ``Δq = dq @ x`` (rad), ``Δq̇ = dv @ x`` (rad/s), ``Δu = du @ x`` (rad/s²).
    amplitudes : (n_movements * n_pulses, 2 n_knots) float
        Pulse amplitudes ``c = amplitudes @ x`` (rad/s²).
    ramp_s : (n_movements * n_pulses,) float
        Ramp time of each pulse, so ``max |Δu̇| = max |c| / ramp_s``.
    """

    knots: np.ndarray
    dq: np.ndarray
    dv: np.ndarray
    du: np.ndarray
    amplitudes: np.ndarray
    ramp_s: np.ndarray

    def apply(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Δq, Δq̇, Δu)`` on the frames for knot states ``x``."""
        return self.dq @ x, self.dv @ x, self.du @ x

    def bounds_used(self, x: np.ndarray) -> tuple[float, float]:
        """``(max |Δu|, max |Δu̇|)`` for knot states ``x``."""
        c = np.abs(self.amplitudes @ x)
        return (float(c.max(initial=0.0)), float((c / self.ramp_s).max(initial=0.0)))


def displacement_operator(
    time_s: np.ndarray, knots: np.ndarray, *, shape: PulseShape | None = None
) -> DisplacementOperator:
    """The displacement of one DOF as a linear function of its knot states.

    Parameters
    ----------
    time_s : (n_frames,) float, s
    knots : (n_knots,) int
        Increasing frame indices; the first and last bound the displaced span.
    shape : PulseShape
    """
    t = np.asarray(time_s, dtype=float)
    knots = np.asarray(knots, dtype=int)
    n, k2 = len(t), 2 * len(knots)
    dq, dv, du = (np.zeros((n, k2)) for _ in range(3))
    amplitudes, ramps = [], []
    shape = shape or PulseShape()
    npulse = shape.n_pulses
    for m in range(len(knots) - 1):
        a, b = knots[m], knots[m + 1]
        t0, span = t[a], t[b] - t[a]
        width = span / npulse
        ramp = 0.5 * width * shape.ramp_fraction
        starts = t0 + width * np.arange(npulse)
        area = width - ramp
        centre = starts + 0.5 * width
        # 2 constraints on the amplitudes: Δv_b - Δv_a and Δq_b - Δq_a - Δv_a T
        constraint = np.stack([np.full(npulse, area), area * (t[b] - centre)])
        pinv = np.linalg.pinv(constraint)
        # rhs = R @ x, with x the knot states of this movement (q_a, v_a, q_b, v_b)
        r = np.zeros((2, k2))
        ia, ib = 2 * m, 2 * m + 2
        r[0, ia + 1], r[0, ib + 1] = -1.0, 1.0
        r[1, ia], r[1, ia + 1], r[1, ib] = -1.0, -span, 1.0
        amp = pinv @ r  # (npulse, k2)
        amplitudes.append(amp)
        ramps.append(np.full(npulse, ramp))
        sel = slice(a, b + 1) if m == len(knots) - 2 else slice(a, b)
        ts = t[sel]
        base_q = np.zeros((len(ts), k2))
        base_q[:, ia] = 1.0
        base_q[:, ia + 1] = ts - t0
        base_v = np.zeros((len(ts), k2))
        base_v[:, ia + 1] = 1.0
        for j in range(npulse):
            s0, s1 = starts[j], starts[j] + width
            dq_j = trapezoid(ts, s0, s1, ramp, 2)
            dv_j = trapezoid(ts, s0, s1, ramp, 1)
            du_j = trapezoid(ts, s0, s1, ramp, 0)
            base_q += dq_j[:, None] * amp[j]
            base_v += dv_j[:, None] * amp[j]
            du[sel] += du_j[:, None] * amp[j]
        dq[sel] = base_q
        dv[sel] = base_v
    return DisplacementOperator(
        knots=knots,
        dq=dq,
        dv=dv,
        du=du,
        amplitudes=np.concatenate(amplitudes) if amplitudes else np.zeros((0, k2)),
        ramp_s=np.concatenate(ramps) if ramps else np.zeros(0),
    )
