"""Compiled (numba) RK4 integration of model (3) under test control functions.

State per DOF: ``q, q_dot`` and two running integrals, ``u^2`` and ``|u q_dot|``.
Controls are rows ``[kind, A, k, t_c, w]`` per DOF:

* ``KIND_PULSE`` (bang-bang, bang-pause-bang): ``u = A`` before ``t_1 = row[3]``, 0 in
  the pause ``[t_1, t_1 + w)`` (``w = row[4]``), ``-A`` after it (``w = 0``: bang-bang
  switching at ``t_1``);
* ``KIND_SLOPE`` (bang-slope-bang): ``u = clip(c + s t, -A, A)`` with ``c = row[3]``,
  ``s = row[2]``: a ramp of slope ``s`` clipped at the levels ``+-A``;
* ``KIND_EXTREMAL`` (extremal controls): ``[kind, u_max, lam_q(0), lam_v(0), 0]``, a
  control fed back from costates; integrated by :mod:`synth.control.costate`, not here.

Every switch of every DOF is a step boundary, so each RK4 step sees a smooth control
(RK4 is then exact for the double integrator). Steps are at most ``T / n_steps``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pipeline.core.rk4 import rk4_advance_rows, rk4_stage_row

from .program import (
    OP_ABS,
    OP_ADD,
    OP_CONST,
    OP_COS,
    OP_COSV,
    OP_DIV,
    OP_MUL,
    OP_MULADD,
    OP_MULC,
    OP_NEG,
    OP_POWC,
    OP_SIGN,
    OP_SIN,
    OP_SINV,
    OP_SUB,
    OP_VAR,
    Program,
)

KIND_PULSE, KIND_SLOPE, KIND_EXTREMAL = 0.0, 1.0, 2.0
MAX_SPEED_RADPS = 1e6  # a velocity past this (or not finite): the model has diverged
_STACK = 64


@njit(cache=True, inline="always")
def _run(ops, args, start, end, x, stack):
    # inlined into synth.control.costate's kernels too: numba's cache keys each file's kernels by
    # that file alone, so after a change here costate's cached kernels must be dropped
    sp = 0
    for k in range(start, end):
        op = ops[k]
        if op == OP_MULADD:
            sp -= 1
            stack[sp - 1] = stack[sp - 1] + stack[sp] * args[k]
        elif op == OP_MULC:
            stack[sp - 1] = stack[sp - 1] * args[k]
        elif op == OP_COSV:
            stack[sp] = math.cos(x[int(args[k])])
            sp += 1
        elif op == OP_SINV:
            stack[sp] = math.sin(x[int(args[k])])
            sp += 1
        elif op == OP_POWC:
            stack[sp - 1] = stack[sp - 1] ** args[k]
        elif op == OP_CONST:
            stack[sp] = args[k]
            sp += 1
        elif op == OP_VAR:
            stack[sp] = x[int(args[k])]
            sp += 1
        elif op == OP_NEG:
            stack[sp - 1] = -stack[sp - 1]
        elif op == OP_SIN:
            stack[sp - 1] = math.sin(stack[sp - 1])
        elif op == OP_COS:
            stack[sp - 1] = math.cos(stack[sp - 1])
        elif op == OP_ABS:
            stack[sp - 1] = abs(stack[sp - 1])
        elif op == OP_SIGN:
            a = stack[sp - 1]
            stack[sp - 1] = 1.0 if a > 0 else (-1.0 if a < 0 else 0.0)
        else:
            b = stack[sp - 1]
            sp -= 1
            a = stack[sp - 1]
            if op == OP_ADD:
                stack[sp - 1] = a + b
            elif op == OP_SUB:
                stack[sp - 1] = a - b
            elif op == OP_MUL:
                stack[sp - 1] = a * b
            elif op == OP_DIV:
                stack[sp - 1] = a / b
            else:
                stack[sp - 1] = a**b
    return stack[0]


@njit(cache=True, inline="always")
def _control_at(kind, level, slope, c, w, t):
    """The control of a row ``[kind, level, slope, c, w]`` at ``t``."""
    if kind == KIND_PULSE:
        if t < c:
            return level
        if t < c + w:
            return 0.0
        return -level
    value = c + slope * t
    return min(max(value, -level), level)


@njit(cache=True)
def _control(row, t):
    """The control of one row at time ``t`` (for Python-side sampling)."""
    return _control_at(row[0], row[1], row[2], row[3], row[4], t)


@njit(cache=True, inline="always")
def _stage_inputs(x, src, ctrl, n, t, h, st):
    """The term variables ``[q, q_dot, u]`` of RK4 stage ``st`` of the step ``[t, t + h]``
    into ``x``; returns the stage's time, kept inside the step (the control's one-sided
    limit at a switch)."""
    eps = 1e-9 * h
    tc = min(max(t if st == 0 else (t + h if st == 3 else t + 0.5 * h), t + eps), t + h - eps)
    for i in range(n):
        x[i] = src[i]
        x[n + i] = src[n + i]
        x[2 * n + i] = _control_at(ctrl[i, 0], ctrl[i, 1], ctrl[i, 2], ctrl[i, 3], ctrl[i, 4], tc)
    return tc


@njit(cache=True)
def _rk4(ops, args, starts, gain, n, y, t, h, ctrl, x, stack, k, tmp):
    """One RK4 step of length ``h`` from ``(t, y)`` (``y`` overwritten); ``k : (4, 4 n)``
    the stages' rates. The control is read inside the current smooth piece (its one-sided
    limit at a switch), so a step ending on a switch never sees the next level.

    The rates are written out once, in a loop over the four stages: four inlined copies
    of nested rate helpers (one per stage) made a step about twice as slow."""
    for st in range(4):
        src = y if st == 0 else tmp
        _stage_inputs(x, src, ctrl, n, t, h, st)
        for i in range(n):
            u, v = x[2 * n + i], src[n + i]
            k[st, i] = v
            k[st, n + i] = gain[i] * u + _run(ops, args, starts[i], starts[i + 1], x, stack)
            k[st, 2 * n + i] = u * u
            k[st, 3 * n + i] = abs(u * v)
        if st < 3:
            rk4_stage_row(tmp, y, h if st == 2 else 0.5 * h, k, st)
    rk4_advance_rows(y, h, k)


@njit(cache=True)
def _breaks(ctrl, n, t_end, extra):
    pts = np.empty(2 * n + extra.shape[0] + 2)
    c = 0
    pts[c] = 0.0
    c += 1
    pts[c] = t_end
    c += 1
    for i in range(n):
        row = ctrl[i]
        if row[0] == KIND_PULSE:
            a, b = row[3], row[3] + row[4]
        elif row[2] != 0.0:
            a, b = (-row[1] - row[3]) / row[2], (row[1] - row[3]) / row[2]
        else:
            continue
        if 0.0 < a < t_end:
            pts[c] = a
            c += 1
        if 0.0 < b < t_end:
            pts[c] = b
            c += 1
    for p in extra:
        if 0.0 < p < t_end:
            pts[c] = p
            c += 1
    return np.unique(pts[:c])


@njit(cache=True)
def _scratch(n, m):
    """Work arrays of an integrator of ``n`` DOFs and ``m`` states: term variables,
    bytecode stack, the four RK4 stages' rates ``(4, m)`` and a stage's state."""
    return np.zeros(3 * n), np.zeros(_STACK), np.zeros((4, m)), np.zeros(m)


@njit(cache=True)
def _integrate(ops, args, starts, gain, q0, v0, ctrl, t_end, n_steps, t_out, out):
    n = q0.shape[0]
    y = np.zeros(4 * n)
    y[:n] = q0
    y[n : 2 * n] = v0
    x, stack, k, tmp = _scratch(n, 4 * n)
    h_max = t_end / n_steps
    pts = _breaks(ctrl, n, t_end, t_out)
    j = 0
    for s in range(pts.shape[0] - 1):
        while j < t_out.shape[0] and t_out[j] <= pts[s] + 1e-15:
            out[j, :] = y
            j += 1
        a, b = pts[s], pts[s + 1]
        steps = max(1, math.ceil((b - a) / h_max - 1e-9))
        h = (b - a) / steps
        for j_step in range(steps):
            _rk4(
                ops,
                args,
                starts,
                gain,
                n,
                y,
                a + j_step * h,
                h,
                ctrl,
                x,
                stack,
                k,
                tmp,
            )
    while j < t_out.shape[0]:
        out[j, :] = y
        j += 1
    return y


@njit(cache=True)
def final_states(ops, args, starts, gain, q0, v0, ctrls, t_end, n_steps):
    """Final ``[q, q_dot, int u^2, int |u q_dot|]`` per candidate: ``(m, 4 n)``."""
    m, n = ctrls.shape[0], q0.shape[0]
    res = np.zeros((m, 4 * n))
    none = np.zeros(0)
    dummy = np.zeros((0, 4 * n))
    for c in range(m):
        res[c] = _integrate(
            ops, args, starts, gain, q0, v0, ctrls[c], t_end[c], n_steps, none, dummy
        )
    return res


@njit(cache=True)
def trajectory(ops, args, starts, gain, q0, v0, ctrl, t_end, n_steps, t_out):
    """States at the times ``t_out`` (sorted, within [0, T]): ``(len(t_out), 4 n)``."""
    out = np.zeros((t_out.shape[0], 4 * q0.shape[0]))
    _integrate(ops, args, starts, gain, q0, v0, ctrl, t_end, n_steps, t_out, out)
    return out


@njit(cache=True)
def velocity_event(ops, args, starts, gain, q0, v0, ctrls, dof, v_target, t_min, t_max, h_max):
    """First time after ``t_min[c]`` where DOF ``dof``'s velocity reaches ``v_target``.

    Returns ``(m, 1 + 4 n)``: the event time (NaN if none before ``t_max``) and the
    state there; steps are at most ``h_max``. The crossing inside a step is refined
    by bisection on the length of a single RK4 step from the step's start.
    """
    m, n = ctrls.shape[0], q0.shape[0]
    res = np.full((m, 1 + 4 * n), np.nan)
    x, stack, k, tmp = _scratch(n, 4 * n)
    y0 = np.zeros(4 * n)
    trial = np.zeros(4 * n)
    none = np.zeros(0)
    for c in range(m):
        ctrl = ctrls[c]
        y = np.zeros(4 * n)
        y[:n] = q0
        y[n : 2 * n] = v0
        pts = _breaks(ctrl, n, t_max, none)
        done = False
        for s in range(pts.shape[0] - 1):
            if done:
                break
            a, b = pts[s], pts[s + 1]
            steps = max(1, math.ceil((b - a) / h_max - 1e-9))
            h = (b - a) / steps
            for j_step in range(steps):
                t = a + j_step * h
                y0[:] = y
                _rk4(ops, args, starts, gain, n, y, t, h, ctrl, x, stack, k, tmp)
                if not abs(y[n + dof]) < MAX_SPEED_RADPS:
                    done = True  # the model diverged: no event (NaN)
                    break
                if t + h <= t_min[c]:
                    continue
                g0 = y0[n + dof] - v_target
                g1 = y[n + dof] - v_target
                if t < t_min[c]:
                    g0 = 0.0 if g1 == 0.0 else g0
                if g0 == 0.0 and t >= t_min[c]:
                    res[c, 0] = t
                    res[c, 1:] = y0
                    done = True
                    break
                if g0 * g1 < 0.0 or g1 == 0.0:
                    # bisection on the step length; the last pass integrates to hi
                    lo, hi = 0.0, h
                    for it in range(61):
                        step = hi if it == 60 else 0.5 * (lo + hi)
                        trial[:] = y0
                        _rk4(
                            ops,
                            args,
                            starts,
                            gain,
                            n,
                            trial,
                            t,
                            step,
                            ctrl,
                            x,
                            stack,
                            k,
                            tmp,
                        )
                        if it < 60:
                            if (trial[n + dof] - v_target) * g0 > 0.0:
                                lo = step
                            else:
                                hi = step
                    res[c, 0] = t + hi
                    res[c, 1:] = trial
                    done = True
                    break
    return res


def program_args(program: Program, gain: np.ndarray) -> tuple:
    """The first four arguments of the kernels for a compiled system."""
    return (program.ops, program.args, program.starts, np.ascontiguousarray(gain, np.float64))
