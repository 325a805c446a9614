"""Minimum time of a coupled chain: the energy extremal's limit, ``T`` learned by bisection.

For coupled DOFs the time-optimal controls are not one bang-bang per DOF with the others
on their own optima: by Pontryagin's principle every DOF's control is
``u_i = -u_max_i sign(g_i lam_v_i)`` with costates coupled through ``da_i/dq_j``, so a DOF
may switch more than once, and the DOFs that are not the slowest spend their slack
helping the slowest through the coupling (its ``sin(q_i - q_j) q_dot_j^2`` terms) until
*all* of them finish together at the smallest ``T``. Per-DOF bang-bang (one switch,
Gauss-Seidel), synchronised afterwards, misses that joint optimum.

The energy extremal (:mod:`synth.control.extremal`, ``u_i = clip(-g_i lam_v_i / 2, +-u_max_i)``)
contains these controls as its limit: as ``T`` falls to the minimum time the reachable
set shrinks onto the goal, the costates grow and the saturated control tends to the
bang-bang extremal, switching wherever ``lam_v_i`` changes sign. The minimum time is
therefore learned by the same scheme as the others: for each trial ``T`` the paired
Newton solve ``(lam_q(0), lam_v(0)) -> (q(T), q_dot(T))`` (warm-started from the
costates of the nearest feasible ``T``, extrapolated linearly in ``T``, then from
those costates themselves) decides feasibility, and ``T`` is bisected between the
shortest feasible and the longest infeasible time. When the bracket has closed, its
infeasible end is tried once more from the costates next to it (a trial that failed
from far away may converge from there), and the search goes on below it if it does. A trial that does not converge
counts as infeasible, so the learned ``T`` is an upper bound of the minimum time of the
integrated model: its controls reach the goals.
"""

from __future__ import annotations

import time

import numpy as np

from . import newton_kernel
from .costate import CostateSimulator
from .extremal import extremal_solution, learned_extremal
from .movement import Infeasible, Movement, Solution
from .shooting import ShootingError, newton

STEP_DOWN = 0.02  # relative decrease of T while every trial stays feasible
T_RTOL = 1e-5  # the bisection's final bracket, relative to T
MAX_REOPEN = 4  # times a closed bracket's infeasible end is tried again
TRIAL_SIMULATIONS = 12  # a trial's budget, in Jacobians' worth of simulations


def _trial(
    sim: CostateSimulator,
    mv: Movement,
    T: float,
    lam0: np.ndarray,
    *,
    budget: int = TRIAL_SIMULATIONS,
):
    """Initial costates ``(2 n,)`` meeting the goals at ``T`` and the final state there.

    Newton with Broyden updates from ``lam0``; near the minimum time a warm start
    converges in a few steps, so a trial that spends more than ``budget`` Jacobians'
    worth of simulations is counted infeasible (:class:`ShootingError`).
    """
    n = mv.model.n_dof
    target = np.concatenate([mv.column("qf"), mv.column("vf")])
    limit = sim.evaluations + budget * (2 * n + 1)
    message = f"no convergence within the trial's simulations at T = {T:g} s"
    found = newton_kernel.learn(
        newton_kernel.FAMILY_COSTATE,
        sim,
        T,
        target,
        lam0,
        budget=limit - sim.evaluations,
        over_budget=message,
    )
    if found is not None:
        return found
    limit = sim.evaluations + budget * (2 * n + 1)  # a singular Jacobian: in Python, anew
    last: list = []

    def residual_many(lams: np.ndarray) -> np.ndarray:
        if sim.evaluations > limit:
            raise ShootingError(message)
        out = sim.final(lams, T)
        last[:] = [(lams.copy(), out)]
        return out[:, : 2 * n] - target[None]

    lam, _, _ = newton(residual_many, lam0, broyden=True)
    hit = np.flatnonzero(np.all(last[0][0] == lam[None], axis=1))
    return lam, (last[0][1][hit[0]] if hit.size else sim.final(lam[None], T)[0])


def _predict(history: list[tuple[float, np.ndarray]], T: float) -> np.ndarray:
    """Initial costates at ``T``: linear in ``T`` through the two nearest feasible ones."""
    if len(history) == 1:
        return history[0][1]
    (t1, l1), (t2, l2) = sorted(history, key=lambda h: abs(h[0] - T))[:2]
    return l1 + (T - t1) / (t2 - t1) * (l2 - l1)


def coupled_min_time(
    mv: Movement, T_start: float, *, rtol: float = T_RTOL, max_grow: int = 30
) -> Solution:
    """The minimum-time movement of one coupling group of several DOFs.

    ``T_start`` (s): a first trial time, e.g. the largest per-DOF bang-bang time; it is
    grown by 5 % until the extremal converges, then ``T`` is decreased by
    :data:`STEP_DOWN` while it stays feasible and bisected to ``rtol``. Returns the
    extremal at the shortest feasible ``T`` (``objective="time"``, ``T_min_s = T_s``).
    Raises :class:`Infeasible` when no trial converges and :class:`ValueError` when
    ``f`` cannot be differentiated (see :mod:`synth.control.derivative`).
    """
    t0 = time.perf_counter()
    q0, v0, u_max = mv.column("q0"), mv.column("v0"), mv.column("u_max")
    sim = CostateSimulator(mv.model, q0, v0, u_max, n_steps=mv.n_steps)
    T_hi, first = float(T_start), None
    for _ in range(max_grow):
        try:
            first = learned_extremal(mv, T_hi)
            break
        except Infeasible:
            T_hi *= 1.05
    if first is None:
        raise Infeasible("all", f"no extremal reaches the goals below T = {T_hi:g} s")
    lam_hi = np.concatenate([first.controls[:, 2], first.controls[:, 3]])
    lam_hi, final_hi = _trial(sim, mv, T_hi, lam_hi)
    history = [(T_hi, lam_hi)]
    T_lo, step, reopened = None, STEP_DOWN, 0
    while True:
        if T_lo is not None and T_hi - T_lo <= rtol * T_hi:
            # T_lo failed from costates far from its own: tried again from the nearest
            # feasible ones, it may converge, and the search goes on below it
            if reopened >= MAX_REOPEN:
                break
            reopened += 1
            try:
                lam_hi, final_hi = _trial(sim, mv, T_lo, lam_hi)
            except ShootingError:
                break
            T_hi, T_lo, step = T_lo, None, step / 4
            history = [*history[-3:], (T_hi, lam_hi)]
            continue
        T = T_hi * (1.0 - step) if T_lo is None else 0.5 * (T_lo + T_hi)
        try:
            lam, final = _trial(sim, mv, T, _predict(history, T))
        except ShootingError:
            if len(history) == 1:
                T_lo = T
                continue
            try:  # the extrapolation may overshoot: the nearest feasible costates
                lam, final = _trial(sim, mv, T, lam_hi, budget=2 * TRIAL_SIMULATIONS)
            except ShootingError:
                T_lo = T
                continue
        T_hi, lam_hi, final_hi = T, lam, final
        history = [*history[-3:], (T, lam)]
    return extremal_solution(
        mv,
        lam_hi,
        final_hi,
        T_hi,
        "time",
        t0=t0,
        evaluations=sim.evaluations + first.evaluations,
        T_min_s=T_hi,
        extra={"T_infeasible_s": T_lo},
    )
