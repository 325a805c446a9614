"""Forward sensitivities of the final state to the learned parameters, integrated with
the state in the same compiled RK4 (the forward variational equations).

For bang-slope-bang ramps ``u_i = clip(p_2i (1 - t/T) + p_2i+1 t/T, -A_i, A_i)`` and
``q_ddot = g u + a(q, q_dot)`` the sensitivities ``S = d[q, q_dot]/dp`` obey
``S_q' = S_v`` and ``S_v' = g du/dp + da/dx S`` with the exact partial derivatives
``da/dx`` of :mod:`synth.control.derivative`; ``du/dp`` is ``(1 - t/T, t/T)`` where the
ramp is inside its bounds and 0 where it is clipped. The clipped ramp is continuous,
so its kinks add no jump. Every switch is a step boundary as in
:mod:`synth.control.integrate`, and the state's part of each step is computed with the
very operations of :func:`synth.control.integrate._rk4`: the final state is that of
the plain simulation, and one augmented simulation replaces the ``2 n`` differenced
ones of a Jacobian.

Layout: ``[q (n), q_dot (n), int u^2 (n), int |u q_dot| (n), S (2 n x 2 n, row-major)]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pipeline.core.rk4 import rk4_advance_rows, rk4_stage_row

from .integrate import _breaks, _run, _scratch, _stage_inputs


@njit(cache=True)
def _ramp_step(system, n, y, t, h, ctrl, t_end, x, stack, k, tmp, vals):
    """One RK4 step of state and sensitivities (``y`` overwritten), as
    :func:`synth.control.integrate._rk4` for the state; ``vals : (n + n_pairs,)`` work
    space for ``a`` and ``da/dx`` at a stage (one interpreter call site: each inlined
    copy of it slows the step)."""
    ops, args, starts, dops, dargs, dstarts, pairs, gain = system
    kp, base = 2 * n, 4 * n
    for st in range(4):
        src = y if st == 0 else tmp
        tc = _stage_inputs(x, src, ctrl, n, t, h, st)
        for e in range(vals.shape[0]):
            if e < n:
                o, a, s0, s1 = ops, args, starts[e], starts[e + 1]
            else:
                o, a, s0, s1 = dops, dargs, dstarts[e - n], dstarts[e - n + 1]
            vals[e] = _run(o, a, s0, s1, x, stack)
        for i in range(n):
            u, v = x[2 * n + i], src[n + i]
            k[st, i] = v
            k[st, n + i] = gain[i] * u + vals[i]
            k[st, 2 * n + i] = u * u
            k[st, 3 * n + i] = abs(u * v)
        for r in range(n):  # S_q' = S_v; S_v' starts from g du/dp
            for b in range(kp):
                k[st, base + r * kp + b] = src[base + (n + r) * kp + b]
                k[st, base + (n + r) * kp + b] = 0.0
            value = ctrl[r, 3] + ctrl[r, 2] * tc
            if -ctrl[r, 1] < value < ctrl[r, 1]:
                w = tc / t_end
                k[st, base + (n + r) * kp + 2 * r] = gain[r] * (1.0 - w)
                k[st, base + (n + r) * kp + 2 * r + 1] = gain[r] * w
        for e in range(pairs.shape[0]):  # + da_i/dx_j S_j
            i, j = pairs[e, 0], pairs[e, 1]
            da = vals[n + e]
            for b in range(kp):
                k[st, base + (n + i) * kp + b] += da * src[base + j * kp + b]
        if st < 3:
            rk4_stage_row(tmp, y, h if st == 2 else 0.5 * h, k, st)
    rk4_advance_rows(y, h, k)


@njit(cache=True)
def ramp_final(system, q0, v0, ctrl, t_end, n_steps):
    """The final state ``(4 n,)`` of ramp rows ``ctrl : (n, 5)`` and its Jacobian
    ``d[q(T), q_dot(T)] / dp : (2 n, 2 n)``, ``p``: each DOF's ramp values at 0 and ``T``.

    ``system``: ``(ops, args, starts, dops, dargs, dstarts, pairs, gain)``, the model's
    bytecode and its exact Jacobian's (:class:`synth.control.derivative.JacobianProgram`).
    """
    n = q0.shape[0]
    kp, base = 2 * n, 4 * n
    y = np.zeros(base + 2 * n * kp)
    y[:n] = q0
    y[n : 2 * n] = v0
    x, stack, k, tmp = _scratch(n, y.shape[0])
    vals = np.zeros(n + system[6].shape[0])
    h_max = t_end / n_steps
    pts = _breaks(ctrl, n, t_end, np.zeros(0))
    for s in range(pts.shape[0] - 1):
        a, b = pts[s], pts[s + 1]
        steps = max(1, math.ceil((b - a) / h_max - 1e-9))
        h = (b - a) / steps
        for j_step in range(steps):
            _ramp_step(system, n, y, a + j_step * h, h, ctrl, t_end, x, stack, k, tmp, vals)
    return y[:base].copy(), y[base:].reshape(2 * n, kp).copy()
