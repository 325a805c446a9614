"""One interface over the compiled (numba) and the Python-callable integrators.

Candidates are control sets ``ctrls : (m, n_dof, 5)`` (rows of
:mod:`synth.control.integrate`) with end times ``t_end : (m,)``; results are per candidate
``[q (n), q_dot (n), int u^2 (n), int |u q_dot| (n)]``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from pipeline.core.rk4 import rk4_step

from . import integrate as k
from .model import ReducedModel


def control_values(ctrl: np.ndarray, t: float) -> np.ndarray:
    """Every DOF's control ``(n_dof,)`` at time ``t`` from its rows ``(n_dof, 5)``."""
    out = np.empty(ctrl.shape[0])
    for i, row in enumerate(ctrl):
        out[i] = k._control.py_func(row, t)
    return out


class Simulator:
    """Forward simulation of ``model`` from ``(q0, v0)`` with at most ``T / n_steps`` steps."""

    def __init__(
        self, model: ReducedModel, q0: np.ndarray, v0: np.ndarray, *, n_steps: int = 200
    ) -> None:
        self.model = model
        self.q0 = np.ascontiguousarray(q0, dtype=float)
        self.v0 = np.ascontiguousarray(v0, dtype=float)
        self.n_steps = int(n_steps)
        self.n = model.n_dof
        if model.compiled:
            self._args = k.program_args(model.program, model.gains)
        self.evaluations = 0

    # -- compiled or Python -------------------------------------------------------------
    def final(self, ctrls: np.ndarray, t_end: np.ndarray) -> np.ndarray:
        """Final states of every candidate, ``(m, 4 n)``."""
        ctrls = np.ascontiguousarray(ctrls, dtype=float)
        t_end = np.ascontiguousarray(np.broadcast_to(t_end, (ctrls.shape[0],)), dtype=float)
        self.evaluations += ctrls.shape[0]
        if self.model.compiled:
            return k.final_states(*self._args, self.q0, self.v0, ctrls, t_end, self.n_steps)
        return np.stack(
            [self._py_path(c, t, np.array([t]))[-1] for c, t in zip(ctrls, t_end, strict=True)]
        )

    def path(self, ctrl: np.ndarray, t_end: float, t_out: np.ndarray) -> np.ndarray:
        """States at ``t_out`` (sorted, in [0, T]), ``(len(t_out), 4 n)``."""
        ctrl = np.ascontiguousarray(ctrl, dtype=float)
        t_out = np.ascontiguousarray(t_out, dtype=float)
        if self.model.compiled:
            return k.trajectory(
                *self._args, self.q0, self.v0, ctrl, float(t_end), self.n_steps, t_out
            )
        return self._py_path(ctrl, float(t_end), t_out)

    def event(
        self,
        ctrls: np.ndarray,
        dof: int,
        v_target: float,
        t_min: np.ndarray,
        t_max: float,
        *,
        t_scale: float,
    ) -> np.ndarray:
        """First time after ``t_min`` that DOF ``dof`` reaches ``v_target``: ``(m, 1 + 4 n)``.

        Steps are at most ``t_scale / n_steps`` (``t_scale``: the expected duration).
        """
        ctrls = np.ascontiguousarray(ctrls, dtype=float)
        t_min = np.ascontiguousarray(np.broadcast_to(t_min, (ctrls.shape[0],)), dtype=float)
        self.evaluations += ctrls.shape[0]
        if self.model.compiled:
            return k.velocity_event(
                *self._args,
                self.q0,
                self.v0,
                ctrls,
                dof,
                float(v_target),
                t_min,
                float(t_max),
                t_scale / self.n_steps,
            )
        return np.stack(
            [
                self._py_event(c, dof, v_target, tm, t_max, t_scale)
                for c, tm in zip(ctrls, t_min, strict=True)
            ]
        )

    # -- the Python integrator for callables ---------------------------------------------
    def _deriv(self, y: np.ndarray, t: float, ctrl: np.ndarray, lo: float, hi: float):
        n = self.n
        u = control_values(ctrl, min(max(t, lo), hi))
        q, v = y[:n], y[n : 2 * n]
        a = self.model.gains * u - self.model.f(q, v)
        return np.concatenate([v, a, u * u, np.abs(u * v)])

    def _step(self, y, t, h, ctrl):
        eps = 1e-9 * h
        lo, hi = t + eps, t + h - eps
        return rk4_step(lambda ys, ts: self._deriv(ys, ts, ctrl, lo, hi), y, t, h)

    def _pieces(self, ctrl, t_end, extra, h_max=None):
        pts = k._breaks.py_func(ctrl, self.n, t_end, np.asarray(extra, float))
        h_max = h_max or t_end / self.n_steps
        for a, b in itertools.pairwise(pts):
            steps = max(1, math.ceil((b - a) / h_max - 1e-9))
            h = (b - a) / steps
            for j in range(steps):
                yield a + j * h, h

    def _py_path(self, ctrl, t_end, t_out):
        y = np.concatenate([self.q0, self.v0, np.zeros(2 * self.n)])
        out = np.zeros((len(t_out), 4 * self.n))
        j = 0
        for t, h in self._pieces(ctrl, t_end, t_out):
            while j < len(t_out) and t_out[j] <= t + 1e-15:
                out[j] = y
                j += 1
            y = self._step(y, t, h, ctrl)
        out[j:] = y
        return out

    def _py_event(self, ctrl, dof, v_target, t_min, t_max, t_scale):
        n = self.n
        y = np.concatenate([self.q0, self.v0, np.zeros(2 * n)])
        for t, h in self._pieces(ctrl, t_max, [], t_scale / self.n_steps):
            y0 = y
            y = self._step(y0, t, h, ctrl)
            if t + h <= t_min:
                continue
            g0, g1 = y0[n + dof] - v_target, y[n + dof] - v_target
            if g0 * g1 < 0 or g1 == 0:
                lo, hi = 0.0, h
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    trial = self._step(y0, t, mid, ctrl)
                    lo, hi = (mid, hi) if (trial[n + dof] - v_target) * g0 > 0 else (lo, mid)
                return np.concatenate([[t + hi], self._step(y0, t, hi, ctrl)])
        return np.full(1 + 4 * n, np.nan)
