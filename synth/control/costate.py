"""Compiled (numba) RK4 of the state and costates of the energy-optimal movement.

For ``min sum_i int u_i^2 dt`` under ``q_ddot = g u + a(q, q_dot)`` (``a = -f``,
``|u_i| <= u_max_i``) Pontryagin's principle gives, with the Hamiltonian
``H = |u|^2 + lam_q . q_dot + lam_v . (g u + a)``:

* the control ``u_i = clip(-g_i lam_v_i / 2, -u_max_i, u_max_i)`` (``H`` is convex in u);
* the costates ``lam_q_dot_j = -sum_i lam_v_i da_i/dq_j`` and
  ``lam_v_dot_j = -lam_q_j - sum_i lam_v_i da_i/dq_dot_j``, the partial derivatives
  exact (:mod:`synth.control.derivative`), coupling the DOFs through ``da_i/dq_j``.

State per DOF: ``q, q_dot, lam_q, lam_v`` and the running integrals ``u^2``, ``|u q_dot|``
(layout ``[q (n), q_dot (n), lam_q (n), lam_v (n), int u^2 (n), int |u q_dot| (n)]``).
A candidate is the initial costates ``[lam_q (n), lam_v (n)]``; steps are ``T / n_steps``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pipeline.core.rk4 import rk4_advance_rows, rk4_stage_row

from .derivative import JacobianProgram, model_derivatives
from .integrate import _run, _scratch
from .model import ReducedModel

MAX_SPLITS = 8  # pieces of one step at most, split where a control meets its bound
AT_BOUND = 1e-9  # a crossing this close to a piece's start (a fraction of it): its start
TRY, PART, LAST = 0, 1, 2  # a step tried whole, the piece before a kink, the last after splits


@njit(cache=True, inline="always")
def _mode(w, bound):
    return 1 if w > bound else (-1 if w < -bound else 0)


@njit(cache=True)
def _saturation_crossing(y0, y1, gain, u_max):
    """The fraction of a step where the first control enters or leaves its bound (the
    unclipped control ``-g lam_v / 2`` interpolated linearly), or 1 when none does.

    A crossing within :data:`AT_BOUND` of the step's start is the one the step starts
    on (a piece split there begins at the bound, to rounding) and is passed over."""
    n = gain.shape[0]
    first = 1.0
    for i in range(n):
        w0 = -0.5 * gain[i] * y0[3 * n + i]
        w1 = -0.5 * gain[i] * y1[3 * n + i]
        if _mode(w0, u_max[i]) == _mode(w1, u_max[i]):
            continue
        for bound in (u_max[i], -u_max[i]):
            if (w0 - bound) * (w1 - bound) < 0.0:
                theta = (bound - w0) / (w1 - w0)
                if theta > AT_BOUND:
                    first = min(first, theta)
    return first


@njit(cache=True)
def _integrate(
    ops, args, starts, dops, dargs, dstarts, pairs, gain, u_max, y, t_end, n_steps, nodes, hess
):
    """RK4 from ``y`` (overwritten, the final state) over ``[0, t_end]``; the states at the
    nodes into ``nodes : (n_steps + 1, 6 n)`` unless it has no rows.

    ``y`` longer than ``6 n``: the sensitivities ``S : (4 n, k)`` of ``[q, q_dot, lam_q,
    lam_v]`` follow, row-major (:func:`_sensitivity_rates`; ``hess``: the second
    derivatives' program and pairs); the state stays the plain simulation's to the bit.

    A step in which a control enters or leaves its bound is taken again as two, split
    where it does, and the rest of it likewise (up to :data:`MAX_SPLITS` pieces), so
    that no piece straddles a kink: near the minimum time a control crosses its whole
    range, both kinks, within one step. The step is written out once here (a step
    function called at three places, with inlined rate helpers, was about 4 x slower).
    """
    n, m = gain.shape[0], y.shape[0]
    kp = (m - 6 * n) // (4 * n)
    x, stack, k, tmp = _scratch(n, m)
    hops, hargs, hstarts, hpairs = hess
    n_d = pairs.shape[0]
    vals = np.zeros(n + n_d + hpairs.shape[0])  # a, da/dx, d^2a/dx^2 at a stage
    y0 = np.zeros(m)
    if nodes.shape[0] > 0:
        nodes[0] = y
    h = t_end / n_steps
    for s in range(n_steps):
        rest, theta, mode, tries = h, 1.0, TRY, 0
        while True:
            if mode == TRY:
                for j in range(m):
                    y0[j] = y[j]
            hs = theta * rest if mode == PART else rest
            for st in range(4):  # one RK4 step of length hs
                src = y if st == 0 else tmp
                for i in range(n):
                    u = -0.5 * gain[i] * src[3 * n + i]
                    x[2 * n + i] = min(max(u, -u_max[i]), u_max[i])
                    x[i] = src[i]
                    x[n + i] = src[n + i]
                for e in range(vals.shape[0]):  # one call site: each inlined copy costs
                    if e < n:
                        o, a, s0, s1 = ops, args, starts[e], starts[e + 1]
                    elif e < n + n_d:
                        o, a, s0, s1 = dops, dargs, dstarts[e - n], dstarts[e - n + 1]
                    else:
                        o, a, s0, s1 = hops, hargs, hstarts[e - n - n_d], hstarts[e - n - n_d + 1]
                    vals[e] = _run(o, a, s0, s1, x, stack)
                for i in range(n):
                    u, v = x[2 * n + i], src[n + i]
                    k[st, i] = v
                    k[st, n + i] = gain[i] * u + vals[i]
                    k[st, 2 * n + i] = 0.0
                    k[st, 3 * n + i] = -src[2 * n + i]
                    k[st, 4 * n + i] = u * u
                    k[st, 5 * n + i] = abs(u * v)
                for e in range(pairs.shape[0]):  # -lam_v . da/dx into lam_q_dot, lam_v_dot
                    i, j = pairs[e, 0], pairs[e, 1]
                    k[st, 2 * n + j] -= src[3 * n + i] * vals[n + e]
                if kp > 0:
                    _sensitivity_rates(k, st, src, vals, pairs, hpairs, gain, u_max, kp)
                if st < 3:
                    rk4_stage_row(tmp, y, hs if st == 2 else 0.5 * hs, k, st)
            rk4_advance_rows(y, hs, k)
            if mode == TRY:
                theta = _saturation_crossing(y0, y, gain, u_max)
                if theta >= 1.0:
                    break
                for j in range(m):
                    y[j] = y0[j]
                mode, tries = PART, tries + 1
            elif mode == PART:
                rest *= 1.0 - theta
                mode = TRY if tries < MAX_SPLITS else LAST
            else:
                break
        if nodes.shape[0] > 0:
            for j in range(m):
                nodes[s + 1, j] = y[j]


@njit(cache=True, inline="always")
def _sensitivity_rates(k, st, src, vals, pairs, hpairs, gain, u_max, kp):
    """The rates of ``S = d[q, q_dot, lam_q, lam_v]/dp`` (rows ``kp`` wide after the
    ``6 n`` state entries) into row ``st`` of ``k``: the state's equations differentiated, ``du/dp =
    -g/2 dlam_v/dp`` where the control is inside its bound, 0 where clipped (the clip is
    continuous, so its kinks add no jump); ``vals``: this stage's ``a``, its ``n_d`` first
    and then its second derivatives."""
    n, n_d = gain.shape[0], pairs.shape[0]
    base = 6 * n
    for r in range(n):
        q_row, v_row = base + r * kp, base + (n + r) * kp
        lq_row, lv_row = base + (2 * n + r) * kp, base + (3 * n + r) * kp
        inside = abs(-0.5 * gain[r] * src[3 * n + r]) < u_max[r]
        c = -0.5 * gain[r] * gain[r] if inside else 0.0
        for b in range(kp):
            k[st, q_row + b] = src[v_row + b]
            k[st, v_row + b] = c * src[lv_row + b]
            k[st, lq_row + b] = 0.0
            k[st, lv_row + b] = -src[lq_row + b]
    for e in range(pairs.shape[0]):  # da_i/dx_j: in q_dot_dot_i, and lam_v_i's costate term
        i, j = pairs[e, 0], pairs[e, 1]
        v_row, dest, lv_row = base + (n + i) * kp, base + (2 * n + j) * kp, base + (3 * n + i) * kp
        for b in range(kp):
            k[st, v_row + b] += vals[n + e] * src[base + j * kp + b]
            k[st, dest + b] -= vals[n + e] * src[lv_row + b]
    for h in range(hpairs.shape[0]):  # lam_v_i d^2a_i/dx_j dx_l
        e, col = hpairs[h, 0], hpairs[h, 1]
        i, j = pairs[e, 0], pairs[e, 1]
        c = src[3 * n + i] * vals[n + n_d + h]
        dest = base + (2 * n + j) * kp
        for b in range(kp):
            k[st, dest + b] -= c * src[base + col * kp + b]


@njit(cache=True)
def final_jac(system, hess, u_max, q0, v0, lam0, t_end, n_steps):
    """The final state ``(6 n,)`` of initial costates ``lam0 : (2 n,)`` and the Jacobian
    ``d[q(T), q_dot(T)] / dlam0 : (2 n, 2 n)``, from one simulation with forward
    sensitivities; ``system``: the first eight arguments of :func:`final_states`,
    ``hess``: :func:`synth.control.derivative.hessian_program`'s ``(ops, args, starts,
    pairs)``."""
    ops, args, starts, dops, dargs, dstarts, pairs, gain = system
    n = q0.shape[0]
    kp = 2 * n
    y = np.zeros(6 * n + 4 * n * kp)
    y[:n] = q0
    y[n : 2 * n] = v0
    y[2 * n : 4 * n] = lam0
    for b in range(kp):
        y[6 * n + (2 * n + b) * kp + b] = 1.0
    nodes = np.zeros((0, y.shape[0]))
    _integrate(
        ops, args, starts, dops, dargs, dstarts, pairs, gain, u_max, y, t_end, n_steps, nodes, hess
    )
    return y[: 6 * n].copy(), y[6 * n : 6 * n + 2 * n * kp].reshape(2 * n, kp).copy()


@njit(cache=True)
def _no_hessian():
    return np.zeros(0, np.int64), np.zeros(0), np.zeros(1, np.int64), np.zeros((0, 2), np.int64)


@njit(cache=True)
def final_states(
    ops, args, starts, dops, dargs, dstarts, pairs, gain, u_max, q0, v0, lam0, t_end, n_steps
):
    """Final ``[q, q_dot, lam_q, lam_v, int u^2, int |u q_dot|]`` per candidate, ``(m, 6 n)``."""
    cands, n = lam0.shape[0], q0.shape[0]
    res = np.zeros((cands, 6 * n))
    y = np.zeros(6 * n)
    none = np.zeros((0, 6 * n))
    hess = _no_hessian()
    for c in range(cands):
        y[:] = 0.0
        y[:n] = q0
        y[n : 2 * n] = v0
        y[2 * n : 4 * n] = lam0[c]
        _integrate(
            ops,
            args,
            starts,
            dops,
            dargs,
            dstarts,
            pairs,
            gain,
            u_max,
            y,
            t_end,
            n_steps,
            none,
            hess,
        )
        res[c] = y
    return res


class CostateSimulator:
    """Forward simulation of state and costates for ``model`` from ``(q0, v0)``.

    ``u_max : (n_dof,)`` bounds the controls; ``n_steps`` RK4 steps span the movement.
    """

    def __init__(
        self,
        model: ReducedModel,
        q0: np.ndarray,
        v0: np.ndarray,
        u_max: np.ndarray,
        *,
        n_steps: int = 200,
        jacobian: JacobianProgram | None = None,
    ) -> None:
        if not model.compiled:
            raise ValueError("extremal controls need f in the term language (not a callable)")
        jac = jacobian or model_derivatives(model, 1)
        self.model = model
        p, d = model.program, jac.program
        self._args = (
            p.ops,
            p.args,
            p.starts,
            d.ops,
            d.args,
            d.starts,
            jac.pairs,
            np.ascontiguousarray(model.gains, np.float64),
            np.ascontiguousarray(u_max, np.float64),
        )
        self.jacobian = jac
        self.q0 = np.ascontiguousarray(q0, dtype=float)
        self.v0 = np.ascontiguousarray(v0, dtype=float)
        self.n = model.n_dof
        self.n_steps = int(n_steps)
        self.evaluations = 0

    def final(self, lam0: np.ndarray, t_end: float) -> np.ndarray:
        """Final states of every candidate ``lam0 : (m, 2 n)``: ``(m, 6 n)``."""
        lam0 = np.ascontiguousarray(lam0, dtype=float)
        self.evaluations += lam0.shape[0]
        return final_states(*self._args, self.q0, self.v0, lam0, float(t_end), self.n_steps)

    def nodes(self, lam0: np.ndarray, t_end: float) -> np.ndarray:
        """States at the ``n_steps + 1`` RK4 nodes of ``[0, t_end]``, ``(n_steps + 1, 6 n)``."""
        n = self.n
        y = np.zeros(6 * n)
        y[:n], y[n : 2 * n], y[2 * n : 4 * n] = self.q0, self.v0, lam0
        nodes = np.zeros((self.n_steps + 1, 6 * n))
        _integrate(*self._args, y, float(t_end), self.n_steps, nodes, _no_hessian())
        return nodes

    def controls(self, states: np.ndarray) -> np.ndarray:
        """The extremal control ``(m, n)`` of states ``(m, 6 n)``."""
        n = self.n
        gain, u_max = self._args[7], self._args[8]
        return np.clip(-0.5 * gain * states[:, 3 * n : 4 * n], -u_max, u_max)


def extremal_path(
    model: ReducedModel,
    q0: np.ndarray,
    v0: np.ndarray,
    rows: np.ndarray,
    t_end: float,
    n: int,
    *,
    n_steps: int = 200,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q, q_dot, u`` ``(n, n_dof)`` at ``n`` even times over ``[0, t_end]`` of extremal rows.

    ``rows : (n_dof, 5)`` hold ``[kind, u_max, lam_q(0), lam_v(0), 0]``; the RK4 takes
    at least ``n_steps`` steps, a whole number between samples.
    """
    per = max(1, -(-n_steps // max(n - 1, 1)))
    sim = CostateSimulator(model, q0, v0, rows[:, 1], n_steps=per * max(n - 1, 1))
    states = sim.nodes(np.concatenate([rows[:, 2], rows[:, 3]]), t_end)[::per][:n]
    k = model.n_dof
    return states[:, :k], states[:, k : 2 * k], sim.controls(states)
