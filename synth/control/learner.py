"""Learning control of point-to-point movements (the paper's Section 4).

A movement takes each DOF from ``(q0, v0)`` to ``(qf, vf)``. Its controls are *test
control functions* with few parameters, learned by repeated forward simulation:

1. **time-optimal** (maximal magnitudes): bang-bang at ``+-u_max``; for each DOF the
   reached position is paired with the switch time and the shooting equation is
   solved by bisection, the movement ending when the DOF's velocity is back to
   ``vf`` (an event); coupled DOFs iterate these per-DOF solves;
2. **energy-optimal at a prescribed time** ``T >= T_min``: per DOF two parameters
   (magnitude or slope, and the switch time) meet ``q(T) = qf`` and
   ``q_dot(T) = vf`` (a safeguarded Newton step on the paired system, all DOFs
   together, so they finish together); bang-pause-bang chooses the pause length
   that minimises the cost, bang-slope-bang uses the slope (the double
   integrator's optimum, a saturated ramp, is in that family); ``extremal`` learns the
   two initial costates per DOF of the energy optimum's own shape
   (:mod:`synth.control.extremal`) and ``auto`` keeps the least-cost family that converges.
"""

from __future__ import annotations

import time

import numpy as np

from .extremal import auto_group, learned_extremal
from .families import fixed_time_group
from .movement import (
    CONTROLS,
    COSTS,
    FAMILIES,
    MIN_MOVEMENT_S,
    DofGoal,
    Infeasible,
    Movement,
    Solution,
)
from .timeopt import solve_time_optimal, time_optimal

__all__ = [
    "CONTROLS",
    "COSTS",
    "FAMILIES",
    "MIN_MOVEMENT_S",
    "DofGoal",
    "Infeasible",
    "Movement",
    "Solution",
    "fixed_time",
    "solve_energy_optimal",
    "solve_time_optimal",
    "time_optimal",
]


def fixed_time(
    mv: Movement,
    T: float,
    *,
    family: str = "bang-slope-bang",
    cost: str = "u2",
    pause_ratio: float | None = None,
    start_u: np.ndarray | None = None,
    sensitivities: bool = True,
) -> Solution:
    """Energy-efficient controls of ``family`` (one of :data:`CONTROLS`) reaching every
    goal at time ``T``.

    ``start_u`` : (n_dof, 2) float, optional
        For ``bang-slope-bang``: the ramp's values at 0 and ``T`` that Newton starts from
        before the double integrator's (e.g. the inverse dynamics of a planned path).

    DOFs that no ``f`` term links are learned separately (the cost is a sum, so the
    parts' optima make the whole's); see :func:`fixed_time_group` and, for
    ``extremal`` and ``auto``, :mod:`synth.control.extremal`. With ``auto`` each group keeps
    its own least-cost family (``extra["families"]`` per DOF). ``sensitivities``: Newton
    on exact Jacobians from forward sensitivities (bang-slope-bang, extremal); False:
    differenced Jacobians (the check).
    """
    solve_group = _group_solver(family, cost, pause_ratio, sensitivities)
    groups = mv.model.coupling_groups()
    if len(groups) == 1:
        return solve_group(mv, T, start_u)
    t0 = time.perf_counter()
    parts = []
    for index in groups:
        sub = Movement(mv.model.subset(index), tuple(mv.goals[i] for i in index), mv.n_steps)
        start = None if start_u is None else np.asarray(start_u)[list(index)]
        parts.append((index, solve_group(sub, T, start)))
    rows = np.zeros((mv.model.n_dof, 5))
    for index, sol in parts:
        rows[list(index)] = sol.controls
    extra = {}
    if any("pause_ratio" in sol.extra for _, sol in parts):
        extra["pause_ratio"] = {
            mv.model.dofs[i]: sol.extra["pause_ratio"]
            for index, sol in parts
            if "pause_ratio" in sol.extra
            for i in index
        }
    if family == "auto":
        chosen = {mv.model.dofs[i]: sol.family for index, sol in parts for i in index}
        extra["families"] = chosen
        kinds = set(chosen.values())
        family = kinds.pop() if len(kinds) == 1 else "auto"
    return Solution(
        movement=mv,
        family=family,
        objective="energy",
        T_s=float(T),
        controls=rows,
        energy=sum(s.energy for _, s in parts),
        work=sum(s.work for _, s in parts),
        final_state_error=max(s.final_state_error for _, s in parts),
        solve_time_s=time.perf_counter() - t0,
        evaluations=sum(s.evaluations for _, s in parts),
        extra=extra,
    )


def _group_solver(family: str, cost: str, pause_ratio: float | None, sensitivities: bool):
    """``(movement, T) -> Solution`` for one coupling group learned with ``family``."""
    if family not in CONTROLS:
        raise ValueError(f"control must be one of {', '.join(CONTROLS)}")
    if family in ("extremal", "auto"):
        if family == "auto":
            return lambda mv, T, start=None: auto_group(
                mv, T, cost=cost, sensitivities=sensitivities
            )
        if cost != "u2":
            raise ValueError("extremal controls minimise int u^2 dt (cost 'u2')")
        return lambda mv, T, start=None: learned_extremal(mv, T, sensitivities=sensitivities)

    def solve(mv: Movement, T: float, start=None) -> Solution:
        return fixed_time_group(
            mv,
            T,
            family=family,
            cost=cost,
            pause_ratio=pause_ratio,
            start_u=start,
            sensitivities=sensitivities,
        )

    return solve


def solve_energy_optimal(
    mv: Movement,
    T: float,
    *,
    family: str = "bang-slope-bang",
    cost: str = "u2",
    sensitivities: bool = True,
) -> Solution:
    """Energy-efficient movement at the prescribed time ``T``; checks ``T >= T_min`` first
    (``sensitivities``: as :func:`fixed_time`)."""
    t0 = time.perf_counter()
    try:
        sol = fixed_time(mv, T, family=family, cost=cost, sensitivities=sensitivities)
    except Infeasible:
        T_min, _, times = time_optimal(mv)
        if T < T_min:
            slow = mv.model.dofs[int(np.argmax(times))]
            raise Infeasible(
                slow, f"T = {T:g} s is shorter than the minimal time T_min = {T_min:.6g} s"
            ) from None
        raise
    return Solution(**{**sol.__dict__, "solve_time_s": time.perf_counter() - t0})
