"""Time-optimal movements: bang-bang at full magnitude, switch times learned by bisection."""

from __future__ import annotations

import math
import time

import numpy as np

from .integrate import KIND_PULSE
from .movement import MIN_MOVEMENT_S, Infeasible, Movement, Solution, final_error
from .shooting import ShootingError, bisect, check_monotonic, expand_bracket
from .simulate import Simulator
from .timeopt_coupled import coupled_min_time


def _pulse_rows(
    ctrls: np.ndarray, i: int, sign: float, u_max: float, t_switch: np.ndarray
) -> np.ndarray:
    batch = np.repeat(ctrls[None], len(t_switch), axis=0)
    batch[:, i] = [KIND_PULSE, sign * u_max, 0.0, 0.0, 0.0]
    batch[:, i, 3] = t_switch
    return batch


def _dof_time_optimal(sim: Simulator, mv: Movement, ctrls: np.ndarray, i: int) -> tuple:
    """Bang-bang at ``+-u_max`` for DOF ``i`` (others as in ``ctrls``): ``(T, t_switch, sign)``.

    The reached position (when the velocity is back to ``vf``) is paired with the
    switch time and solved by bisection.
    """
    g = mv.goals[i]
    name = mv.model.dofs[i]
    d = g.qf - g.q0
    t_guess = math.sqrt(max(abs(d), 1e-9) / g.u_max) + (abs(g.v0) + abs(g.vf)) / g.u_max
    # a DOF that hardly moves has a vanishing double-integrator time: its steps (a
    # fraction of it) would be too many for the search horizon
    t_guess = max(t_guess, MIN_MOVEMENT_S)
    t_max = 40.0 * t_guess + 0.5
    best = None
    signs = [1.0 if d >= 0 else -1.0]
    if g.v0 != 0 or g.vf != 0:
        signs.append(-signs[0])
    errors = []
    reach: list[float] = []
    for s in signs:

        def reached(ts: np.ndarray, s=s) -> np.ndarray:
            ev = sim.event(
                _pulse_rows(ctrls, i, s, g.u_max, ts), i, g.vf, ts, t_max, t_scale=2 * t_guess
            )
            return s * (ev[:, 1 + i] - g.q0)

        try:
            lo, hi, _, values = expand_bracket(reached, s * d, t_guess)
            check_monotonic(values)
            ts, _ = bisect(lambda x: float(reached(np.array([x]))[0]), s * d, lo, hi)
        except ShootingError as exc:
            errors.append(str(exc))
            if exc.reached is not None:
                reach += [g.q0 + s * exc.reached[0], g.q0 + s * exc.reached[1]]
            continue
        ev = sim.event(
            _pulse_rows(ctrls, i, s, g.u_max, np.array([ts])),
            i,
            g.vf,
            np.array([ts]),
            t_max,
            t_scale=2 * t_guess,
        )[0]
        if math.isfinite(ev[0]) and (best is None or ev[0] < best[0]):
            best = (float(ev[0]), float(ts), s)
    if best is None:
        raise Infeasible(
            name,
            reachable=(min(reach), max(reach)) if reach else None,
            message=f"no bang-bang movement with |u| <= {g.u_max:g} reaches "
            f"q = {g.qf:g}, q_dot = {g.vf:g} ({'; '.join(errors)})",
        )
    return best


def time_optimal(mv: Movement, *, max_sweeps: int = 30) -> tuple[float, np.ndarray, list]:
    """Per-DOF minimal times with the other DOFs on their own time-optimal controls.

    Returns ``(T_min, controls, per-DOF times)``; coupled DOFs converge by
    iterating the per-DOF solves (Gauss-Seidel) until the times settle.
    """
    n = mv.model.n_dof
    sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
    ctrls = np.zeros((n, 5))
    times = np.zeros(n)
    for _ in range(max_sweeps):
        previous = times.copy()
        for i in range(n):
            times[i], ts, s = _dof_time_optimal(sim, mv, ctrls, i)
            ctrls[i] = [KIND_PULSE, s * mv.goals[i].u_max, 0.0, ts, 0.0]
        if n == 1 or np.max(np.abs(times - previous)) <= 1e-12 * max(1.0, times.max()):
            break
    return float(times.max()), ctrls, times.tolist()


def solve_time_optimal(mv: Movement, *, family: str = "bang-bang") -> Solution:
    """The time-optimal movement, all DOFs synchronised to finish at ``T_min``.

    One DOF: its bang-bang at full magnitude. A coupling group of several DOFs (``f`` in
    the term language, no ``du_max``): the joint minimum time learned on the energy
    extremal's limit (:mod:`synth.control.timeopt_coupled`), its controls extremal. The other
    groups are re-solved with ``family`` at that ``T`` (:func:`_synchronised`). Without
    the extremal (a callable ``f``, a ``du_max`` bound) every DOF is re-solved with
    ``family`` at the smallest ``T >= T_min`` of the per-DOF bang-bang times where all
    bounds hold.
    """
    t0 = time.perf_counter()
    T_min, ctrls, times = time_optimal(mv)
    if mv.model.n_dof == 1:
        sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
        final = sim.final(ctrls[None], np.array([T_min]))[0]
        return Solution(
            movement=mv,
            family="bang-bang",
            objective="time",
            T_s=T_min,
            controls=ctrls,
            energy=float(final[2]),
            work=float(final[3]),
            final_state_error=final_error(mv, final),
            solve_time_s=time.perf_counter() - t0,
            evaluations=sim.evaluations,
            T_min_s=T_min,
            extra={"dof_times_s": times},
        )
    groups = mv.model.coupling_groups()
    joint = mv.model.compiled and all(g.du_max is None for g in mv.goals)
    if joint and any(len(index) > 1 for index in groups):
        try:
            sol = _joint_time_optimal(mv, groups, times, family)
            extra = {"dof_times_s": times, **sol.extra}
            return Solution(
                **{**sol.__dict__, "solve_time_s": time.perf_counter() - t0, "extra": extra}
            )
        except (Infeasible, ValueError):
            pass  # the synchronised per-DOF bang-bang below
    from .learner import fixed_time  # which builds on this module

    # synchronise: smallest T >= T_min at which the family meets every bound
    T = T_min
    for _ in range(60):
        try:
            sol = fixed_time(mv, T, family=family)
            break
        except Infeasible:
            T *= 1.0 + 1e-3
    else:
        raise Infeasible("all", f"cannot synchronise the DOFs near T_min = {T_min:g} s")
    return Solution(
        movement=mv,
        family=sol.family,
        objective="time",
        T_s=sol.T_s,
        controls=sol.controls,
        energy=sol.energy,
        work=sol.work,
        final_state_error=sol.final_state_error,
        solve_time_s=time.perf_counter() - t0,
        evaluations=sol.evaluations,
        T_min_s=T_min,
        extra={"dof_times_s": times, **sol.extra},
    )


def _sub(mv: Movement, index: tuple[int, ...], whole: bool) -> Movement:
    if whole:
        return mv
    return Movement(mv.model.subset(index), tuple(mv.goals[i] for i in index), mv.n_steps)


def _joint_time_optimal(mv: Movement, groups: list, times: list, family: str) -> Solution:
    """Each coupling group's minimum time (bang-bang for one DOF, the extremal's limit for
    several), the largest the movement's; the other groups synchronised to it."""
    whole = len(groups) == 1
    own: list[tuple[float, Solution | None]] = []
    for index in groups:
        start = max(times[i] for i in index)
        if len(index) == 1:
            own.append((times[index[0]], None))
        else:
            sol = coupled_min_time(_sub(mv, index, whole), start)
            own.append((sol.T_s, sol))
    T = max(t for t, _ in own)
    parts = []
    for index, (t_own, sol) in zip(groups, own, strict=True):
        sub = _sub(mv, index, whole)
        if t_own == T:
            parts.append(sol if sol is not None else solve_time_optimal(sub))
        else:
            parts.append(_synchronised(sub, T, family))
    if whole:
        return parts[0]
    rows = np.zeros((mv.model.n_dof, 5))
    chosen = {}
    for index, sol in zip(groups, parts, strict=True):
        rows[list(index)] = sol.controls
        chosen |= {mv.model.dofs[i]: sol.family for i in index}
    kinds = set(chosen.values())
    return Solution(
        movement=mv,
        family=kinds.pop() if len(kinds) == 1 else "auto",
        objective="time",
        T_s=T,
        controls=rows,
        energy=sum(s.energy for s in parts),
        work=sum(s.work for s in parts),
        final_state_error=max(s.final_state_error for s in parts),
        solve_time_s=0.0,
        evaluations=sum(s.evaluations for s in parts),
        T_min_s=T,
        extra={"families": chosen},
    )


def _synchronised(sub: Movement, T: float, family: str) -> Solution:
    """A group that is faster than the movement, moved with ``family`` in time ``T`` (the
    extremal, when ``family`` does not reach the goals then)."""
    from .learner import fixed_time  # which builds on this module

    try:
        return fixed_time(sub, T, family=family)
    except Infeasible:
        return fixed_time(sub, T, family="extremal")
