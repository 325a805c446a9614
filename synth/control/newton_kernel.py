"""The paired Newton step of :func:`synth.control.shooting.newton` as one compiled call, for the
families whose shooting map is a compiled simulation: bang-slope-bang ramps and
bang-bang / bang-pause-bang pulses (:mod:`synth.control.integrate`), extremal costates
(:mod:`synth.control.costate`).

The iteration is the same as the Python one, step for step: a fresh Jacobian at the
start and after a failed step, Broyden's rank-one update after an accepted full step,
eight halvings in one batch when a fresh Jacobian's step fails. A fresh Jacobian is
differenced (``k`` simulations), or, for ramps and costates with ``exact``, taken from
one simulation with forward sensitivities (:mod:`synth.control.sensitivity`,
:func:`synth.control.costate.final_jac`), the same iteration on the exact Jacobian. The linear algebra is written out (numba's LAPACK bindings take seconds to
compile), so the iterates may differ from numpy's in the last bits; the solutions agree
to the tolerance. A singular Jacobian (whose step numpy takes by least squares) hands
the solve back to the caller's Python Newton.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import costate, integrate, sensitivity
from .derivative import model_derivatives
from .integrate import KIND_PULSE, KIND_SLOPE
from .shooting import ShootingError

FAMILY_RAMP, FAMILY_COSTATE, FAMILY_PULSE = 0, 1, 2
OK, DIVERGED, NO_PROGRESS, NOT_CONVERGED, SINGULAR, OVER_BUDGET = 0, 1, 2, 3, 4, 5
MESSAGES = {
    DIVERGED: "the simulation diverged",
    NO_PROGRESS: "Newton made no progress",
    NOT_CONVERGED: "Newton did not converge",
}


@njit(cache=True)
def _rows_into(ctrl, family, p, u_max, T, pause):
    """Control rows ``(n, 5)`` of a ramp or pulse family's parameters ``p : (2 n,)``."""
    for i in range(ctrl.shape[0]):
        if family == FAMILY_RAMP:
            ctrl[i, 0] = KIND_SLOPE
            ctrl[i, 1] = u_max[i]
            ctrl[i, 2] = (p[2 * i + 1] - p[2 * i]) / T
            ctrl[i, 3] = p[2 * i]
        else:
            ctrl[i, 0] = KIND_PULSE
            ctrl[i, 1] = p[2 * i]
            ctrl[i, 3] = p[2 * i + 1]
            ctrl[i, 4] = pause


@njit(cache=True)
def _final_jac(shoot, p):
    """The final state of parameters ``p : (k,)`` and the exact Jacobian of its first ``k``
    entries, from one simulation with sensitivities (:mod:`synth.control.sensitivity`)."""
    family, system, q0, v0, u_max, T, n_steps, pause, hess = shoot
    if family == FAMILY_COSTATE:
        return costate.final_jac(system, hess, u_max, q0, v0, p, T, n_steps)
    ctrl = np.zeros((q0.shape[0], 5))
    _rows_into(ctrl, family, p, u_max, T, pause)
    return sensitivity.ramp_final(system, q0, v0, ctrl, T, n_steps)


@njit(cache=True)
def _finals(shoot, batch):
    """Final states of a batch of parameters ``(m, 2 n)``: ``(m, 4 n)`` ramps (the ramp's
    values at 0 and ``T`` per DOF) or pulses (magnitude, first switch; the pause
    ``pause`` s), ``(m, 6 n)`` costates (``[lam_q, lam_v]``)."""
    family, system, q0, v0, u_max, T, n_steps, pause, _ = shoot
    ops, args, starts, dops, dargs, dstarts, pairs, gain = system
    m, n = batch.shape[0], q0.shape[0]
    if family != FAMILY_COSTATE:
        ctrls = np.zeros((m, n, 5))
        for c in range(m):
            _rows_into(ctrls[c], family, batch[c], u_max, T, pause)
        t_end = np.full(m, T)
        return integrate.final_states(ops, args, starts, gain, q0, v0, ctrls, t_end, n_steps)
    return costate.final_states(
        ops, args, starts, dops, dargs, dstarts, pairs, gain, u_max, q0, v0, batch, T, n_steps
    )


@njit(cache=True)
def _max_abs(r):
    """``max |r|``, NaN when ``r`` is not all finite."""
    top = 0.0
    for v in r:
        if not np.isfinite(v):
            return np.nan
        top = max(top, abs(v))
    return top


@njit(cache=True)
def _direction(jac, r):
    """``(ok, jac^-1 (-r))`` by Gaussian elimination with partial pivoting (LAPACK's
    ``gesv`` by hand: numba's bindings cost seconds to compile); ``ok`` is False on a
    zero pivot (a singular ``jac``). A ``jac`` not all finite gives NaN."""
    k = r.shape[0]
    a = jac.copy()
    x = -r
    if not np.all(np.isfinite(a)):
        return True, np.full(k, np.nan)
    for c in range(k):
        piv = c
        for i in range(c + 1, k):
            if abs(a[i, c]) > abs(a[piv, c]):
                piv = i
        if a[piv, c] == 0.0:
            return False, x
        if piv != c:
            for j in range(k):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
            x[c], x[piv] = x[piv], x[c]
        for i in range(c + 1, k):
            f = a[i, c] / a[c, c]
            for j in range(c + 1, k):
                a[i, j] -= f * a[c, j]
            x[i] -= f * x[c]
    for c in range(k - 1, -1, -1):
        for j in range(c + 1, k):
            x[c] -= a[c, j] * x[j]
        x[c] /= a[c, c]
    return True, x


@njit(cache=True)
def _broyden(jac, delta, dr):
    """Broyden's update ``jac + (dr - jac delta) delta^T / (delta . delta)`` (in place)."""
    k = delta.shape[0]
    dd = 0.0
    for j in range(k):
        dd += delta[j] * delta[j]
    for i in range(k):
        jd = 0.0
        for j in range(k):
            jd += jac[i, j] * delta[j]
        w = dr[i] - jd
        for j in range(k):
            jac[i, j] += w * delta[j] / dd


@njit(cache=True)
def _jacobian(shoot, p, r, target, rel_step, jac):
    """The forward-difference Jacobian at ``p`` (``r``: the residual there) into ``jac``,
    from one batch of ``k`` simulations."""
    k = p.shape[0]
    steps = rel_step * np.maximum(1.0, np.abs(p))
    batch = np.empty((k, k))
    for a in range(k):
        batch[a] = p
        batch[a, a] = p[a] + steps[a]
    outs = _finals(shoot, batch)
    for a in range(k):
        for b in range(k):
            jac[a, b] = (outs[b, a] - target[a] - r[a]) / steps[b]


@njit(cache=True)
def _halvings(shoot, p, delta, target):
    """The best of ``p + delta / 2^j``, ``j = 1..8``, from one batch: ``(j, max |r|, final)``
    (``j = -1`` when none is finite)."""
    k = p.shape[0]
    trials = np.empty((8, k))
    for j in range(8):
        trials[j] = p + 0.5 ** (j + 1) * delta
    outs = _finals(shoot, trials)
    best, best_norm = -1, np.inf
    for j in range(8):
        nj = _max_abs(outs[j, :k] - target)
        if not np.isnan(nj) and nj < best_norm:
            best, best_norm = j, nj
    return best, best_norm, trials[max(best, 0)].copy(), outs[max(best, 0)].copy()


@njit(cache=True)
def newton(shoot, target, p0, tol, max_iter, rel_step, budget, broyden, exact):
    """Newton with Broyden updates for ``final(p)[:2n] = target``; ``shoot``: the
    arguments of :func:`_finals` but the batch.

    Returns ``(status, p, final(p), simulations)``: status :data:`OK` or the failure
    (:data:`MESSAGES`); :data:`OVER_BUDGET` when a batch would start after more than
    ``budget`` simulations. ``broyden`` False: a fresh Jacobian at every step. ``exact``:
    each fresh Jacobian exact, from one simulation with forward sensitivities
    (:func:`_final_jac`, which also gives the state there) instead of ``k`` differenced
    ones; without Broyden updates every accepted step is that simulation."""
    k = p0.shape[0]
    p = p0.copy()
    jac = np.zeros((k, k))
    if exact:
        final, jac = _final_jac(shoot, p)
    else:
        final = _finals(shoot, p.reshape(1, k))[0].copy()
    sims = 1
    r = final[:k] - target
    need, fresh = not exact, exact  # a Jacobian to make; the one held is fresh at p
    for _ in range(max_iter):
        current = _max_abs(r)
        if np.isnan(current):
            return DIVERGED, p, final, sims
        if current <= tol:
            return OK, p, final, sims
        if need:
            if sims > budget:
                return OVER_BUDGET, p, final, sims
            if exact:
                final, jac = _final_jac(shoot, p)
                sims += 1
            else:
                _jacobian(shoot, p, r, target, rel_step, jac)
                sims += k
            need, fresh = False, True
        ok, delta = _direction(jac, r)
        if not ok:
            return SINGULAR, p, final, sims
        trial = p + delta
        if sims > budget:
            return OVER_BUDGET, p, final, sims
        jac_trial = jac
        if exact and not broyden:
            out_t, jac_trial = _final_jac(shoot, trial)
        else:
            out_t = _finals(shoot, trial.reshape(1, k))[0].copy()
        sims += 1
        r_trial = out_t[:k] - target
        norm = _max_abs(r_trial)
        if not np.isnan(norm) and norm < current:
            if broyden:
                _broyden(jac, delta, r_trial - r)
                fresh = False
            elif exact:
                jac = jac_trial
            else:
                need = True
            p, r, final = trial, r_trial, out_t
            continue
        need = True
        if not fresh:
            continue  # an updated Jacobian failed: a fresh one at the same point
        if sims > budget:
            return OVER_BUDGET, p, final, sims
        best, best_norm, p_best, out_best = _halvings(shoot, p, delta, target)
        sims += 8
        if best < 0 or best_norm >= current:
            return NO_PROGRESS, p, final, sims
        p, r, final = p_best, out_best[:k] - target, out_best
    if _max_abs(r) <= tol * 1e3:
        return OK, p, final, sims
    return NOT_CONVERGED, p, final, sims


def _code(program):
    return program.ops, program.args, program.starts


def _derivatives(model, order):
    """The exact first or second derivatives of a compiled model's ``a = -f``
    (:func:`synth.control.derivative.model_derivatives`); None where a term has no
    derivative in the language."""
    try:
        return model_derivatives(model, order)
    except ValueError:
        return None


_NO_JACOBIAN = (
    np.zeros(0, np.int64),
    np.zeros(0, np.float64),
    np.zeros(1, np.int64),
    np.zeros((0, 2), np.int64),
)


def learn(
    family: int,
    sim,
    T: float,
    target: np.ndarray,
    p0: np.ndarray,
    *,
    u_max: np.ndarray | None = None,
    tol: float = 1e-11,
    max_iter: int = 40,
    rel_step: float = 1e-7,
    budget: int | None = None,
    over_budget: str = "",
    pause_s: float = 0.0,
    broyden: bool = True,
    exact: bool = False,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Parameters meeting ``target`` and the final state there, the simulations added to
    ``sim.evaluations``; None when a Jacobian is singular (the caller's Python Newton,
    with its least-squares step, takes over).

    ``sim``: a compiled :class:`synth.control.simulate.Simulator` (ramps bounded by ``u_max``;
    pulses with the pause ``pause_s``) or a :class:`synth.control.costate.CostateSimulator`
    (costates, bounded by its own). ``broyden`` False: a differenced Jacobian at every
    step, as :func:`synth.control.shooting.newton` without Broyden updates. Raises
    :class:`ShootingError` as :func:`synth.control.shooting.newton` does, and with the message
    ``over_budget`` when a batch would start after more than ``budget`` simulations.
    ``exact``: ramps and costates, each fresh Jacobian exact from one simulation with
    forward sensitivities (:func:`newton`) where ``f`` has the derivatives in the term
    language (differences otherwise).
    """
    hess = _NO_JACOBIAN
    if family == FAMILY_COSTATE:
        system, u_max = tuple(sim._args[:8]), sim._args[8]
        second = _derivatives(sim.model, 2) if exact else None
        exact = second is not None
        hess = hess if second is None else (*_code(second.program), second.pairs)
    else:
        ops, args, starts, gain = sim._args
        jac = _derivatives(sim.model, 1) if exact and family == FAMILY_RAMP else None
        exact = jac is not None
        d = _NO_JACOBIAN if jac is None else (*_code(jac.program), jac.pairs)
        system = (ops, args, starts, *d, gain)
        u_max = np.zeros(len(sim.q0)) if u_max is None else u_max
    u_max = np.ascontiguousarray(u_max, np.float64)
    shoot = (
        int(family),
        system,
        sim.q0,
        sim.v0,
        u_max,
        float(T),
        sim.n_steps,
        float(pause_s),
        hess,
    )
    target = np.ascontiguousarray(target, np.float64)
    p0 = np.ascontiguousarray(p0, np.float64)
    budget = np.iinfo(np.int64).max if budget is None else int(budget)
    status, p, final, sims = newton(
        shoot, target, p0, float(tol), int(max_iter), float(rel_step), budget, bool(broyden), exact
    )
    sim.evaluations += int(sims)
    if status == SINGULAR:
        return None
    if status == OVER_BUDGET:
        raise ShootingError(over_budget)
    if status != OK:
        raise ShootingError(MESSAGES[status])
    return p, final
