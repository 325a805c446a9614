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

import hashlib
from collections import OrderedDict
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


#: The operators kept for re-use (an edit, and the studio's re-solves of one motion, ask
#: for the same knots of the same clip again), bounded by their arrays' total size.
CACHE_BYTES = 32 * 2**20
_CACHE: OrderedDict[tuple, DisplacementOperator] = OrderedDict()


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

    The operator's arrays are read-only: one built for the same times, knots and shape
    is handed out again (:data:`CACHE_BYTES`).
    """
    t = np.ascontiguousarray(time_s, dtype=float)
    knots = np.asarray(knots, dtype=int)
    shape = shape or PulseShape()
    key = (hashlib.blake2b(t.tobytes(), digest_size=16).digest(), len(t), knots.tobytes(), shape)
    op = _CACHE.get(key)
    if op is None:
        op = _build_operator(t, knots, shape)
        _CACHE[key] = op
        while len(_CACHE) > 1 and sum(_nbytes(o) for o in _CACHE.values()) > CACHE_BYTES:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return op


def _nbytes(op: DisplacementOperator) -> int:
    return op.dq.nbytes + op.dv.nbytes + op.du.nbytes + op.amplitudes.nbytes


def _build_operator(t: np.ndarray, knots: np.ndarray, shape: PulseShape) -> DisplacementOperator:
    """:func:`displacement_operator`, every movement and pulse at once."""
    n, k2, npulse = len(t), 2 * len(knots), shape.n_pulses
    dq, dv, du = (np.zeros((n, k2)) for _ in range(3))
    n_moves = len(knots) - 1
    if n_moves < 1:
        return _frozen(knots, dq, dv, du, np.zeros((0, k2)), np.zeros(0))
    a, b = knots[:-1], knots[1:]
    t0, span = t[a], t[b] - t[a]
    width = span / npulse
    ramp = 0.5 * width * shape.ramp_fraction
    starts = t0[:, None] + width[:, None] * np.arange(npulse)  # (n_moves, npulse)
    area = width - ramp
    centre = starts + 0.5 * width[:, None]
    # 2 constraints on the amplitudes: Δv_b - Δv_a and Δq_b - Δq_a - Δv_a T
    constraint = np.stack(
        [np.repeat(area[:, None], npulse, axis=1), area[:, None] * (t[b][:, None] - centre)],
        axis=1,
    )
    pinv = np.linalg.pinv(constraint)  # (n_moves, npulse, 2)
    # amplitudes on the movement's own knot states (q_a, v_a, q_b, v_b)
    local = np.zeros((n_moves, npulse, 4))
    local[:, :, 0] = -pinv[:, :, 1]
    local[:, :, 1] = -pinv[:, :, 0] - pinv[:, :, 1] * span[:, None]
    local[:, :, 2] = pinv[:, :, 1]
    local[:, :, 3] = pinv[:, :, 0]
    amplitudes = np.zeros((n_moves, npulse, k2))
    cols = 2 * np.arange(n_moves)[:, None] + np.arange(4)  # (n_moves, 4)
    amplitudes[
        np.arange(n_moves)[:, None, None], np.arange(npulse)[None, :, None], cols[:, None, :]
    ] = local
    # every frame of the span with its movement (a knot belongs to the movement it starts)
    frames = np.arange(knots[0], knots[-1] + 1)
    move = np.clip(np.searchsorted(knots, frames, side="right") - 1, 0, n_moves - 1)
    ts, m = t[frames], move
    base_q = np.zeros((len(frames), 4))
    base_q[:, 0] = 1.0
    base_q[:, 1] = ts - t0[m]
    base_v = np.zeros((len(frames), 4))
    base_v[:, 1] = 1.0
    base_u = np.zeros((len(frames), 4))
    for j in range(npulse):
        s0 = starts[m, j]
        s1, r = s0 + width[m], ramp[m]
        base_q += trapezoid(ts, s0, s1, r, 2)[:, None] * local[m, j]
        base_v += trapezoid(ts, s0, s1, r, 1)[:, None] * local[m, j]
        base_u += trapezoid(ts, s0, s1, r, 0)[:, None] * local[m, j]
    rows, where = frames[:, None], cols[m]
    dq[rows, where], dv[rows, where], du[rows, where] = base_q, base_v, base_u
    return _frozen(knots, dq, dv, du, amplitudes.reshape(-1, k2), np.repeat(ramp, npulse))


def _frozen(knots, dq, dv, du, amplitudes, ramp_s) -> DisplacementOperator:
    arrays = [np.array(knots), dq, dv, du, amplitudes, ramp_s]
    for x in arrays:
        x.setflags(write=False)
    return DisplacementOperator(*arrays)
