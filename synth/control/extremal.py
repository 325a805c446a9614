"""Extremal test controls: the energy optimum's own shape when the drift ``f`` dominates.

For the cost ``sum_i int u_i^2 dt`` at a prescribed time ``T`` every optimal movement
is an *extremal*: ``u_i = clip(-g_i lam_v_i / 2, +-u_max_i)`` with the costates
integrated beside the state (:mod:`synth.control.costate`). Its parameters are the two initial
costates per DOF, ``lam_q_i(0)`` and ``lam_v_i(0)``, learned like the other families'
by repeated forward simulation: a safeguarded Newton step on the paired system
``(lam_q(0), lam_v(0)) -> (q(T), q_dot(T))``, all DOFs together so they finish together.

The start is the bang-slope-bang solution: for the double integrator the extremal is
a saturated ramp ``u = c + s t`` with ``lam_v(0) = -2 c / g`` and ``lam_q(0) = 2 s / g``,
so the learned ramp gives the initial costates. Fall-backs: the double integrator's
ramp, then continuation from ``f = 0`` to the full model.

``control = "auto"`` learns bang-slope-bang and the extremal and keeps, per coupling
group, the one of least cost that converged. The pulse families (bang-bang,
bang-pause-bang) are not candidates for ``u2``: when the extremal converges it meets
the optimality conditions, which a pulse with its jumps never does. For the ``work``
cost (``int |u q_dot| dt``, whose Hamiltonian is not smooth in ``u``) no extremal
family is learned: ``auto`` then picks between bang-slope-bang and bang-pause-bang.
"""

from __future__ import annotations

import time

import numpy as np

from . import newton_kernel
from .costate import CostateSimulator
from .families import _guess, fixed_time_group
from .integrate import KIND_EXTREMAL, KIND_SLOPE
from .movement import Infeasible, Movement, Solution, final_error
from .shooting import ShootingError, newton

CONTINUATION = np.linspace(0.125, 0.875, 7)  # fractions of f on the way from f = 0


def costates_from_ramp(rows: np.ndarray, gains: np.ndarray) -> np.ndarray:
    """Initial costates ``[lam_q (n), lam_v (n)]`` of bang-slope-bang rows ``(n, 5)``."""
    return np.concatenate([2.0 * rows[:, 2] / gains, -2.0 * rows[:, 3] / gains])


def _ramp_guess(mv: Movement, T: float) -> np.ndarray:
    """The double integrator's ramps (``f = 0``) as rows."""
    rows = np.zeros((mv.model.n_dof, 5))
    for i, g in enumerate(mv.goals):
        u0, u1 = _guess(g, T, "bang-slope-bang", 0.0)
        rows[i] = [KIND_SLOPE, g.u_max, (u1 - u0) / T, u0, 0.0]
    return rows


def _learn(sim: CostateSimulator, mv: Movement, T: float, lam0: np.ndarray, *, sensitivities: bool):
    """Initial costates meeting the goals (Newton on the exact Jacobian of forward
    sensitivities, or with differences and Broyden updates; one compiled call; in Python
    where a Jacobian is singular), and the final states there."""
    n = mv.model.n_dof
    target = np.concatenate([mv.column("qf"), mv.column("vf")])
    found = newton_kernel.learn(
        newton_kernel.FAMILY_COSTATE, sim, T, target, lam0, exact=sensitivities
    )
    if found is not None:
        return found
    seen: list[tuple[np.ndarray, np.ndarray]] = []  # the last batches, to reuse a final

    def residual_many(lams: np.ndarray) -> np.ndarray:
        out = sim.final(lams, T)
        seen[:] = [*seen[-2:], (lams.copy(), out)]
        return out[:, : 2 * n] - target[None]

    lam, _, _ = newton(residual_many, lam0, broyden=True)
    for lams, out in reversed(seen):
        hit = np.flatnonzero(np.all(lams == lam[None], axis=1))
        if hit.size:
            return lam, out[hit[0]]
    return lam, sim.final(lam[None], T)[0]


def extremal_group(
    mv: Movement, T: float, *, start: np.ndarray | None = None, sensitivities: bool = True
) -> Solution:
    """The extremal movement of one coupling group at time ``T``.

    ``start``: bang-slope-bang rows ``(n_dof, 5)`` whose ramps give the first guess;
    ``sensitivities`` False: Newton on differenced Jacobians (the check of the exact).
    Raises :class:`Infeasible` when no start converges.
    """
    if any(g.du_max is not None for g in mv.goals):
        raise ValueError("extremal controls do not bound du/dt: use bang-slope-bang")
    t0 = time.perf_counter()
    n = mv.model.n_dof
    q0, v0, u_max = mv.column("q0"), mv.column("v0"), mv.column("u_max")
    sim = CostateSimulator(mv.model, q0, v0, u_max, n_steps=mv.n_steps)
    gains = mv.model.gains
    starts = [] if start is None else [costates_from_ramp(start, gains)]
    starts.append(costates_from_ramp(_ramp_guess(mv, T), gains))
    found = None
    for lam0 in starts:
        try:
            found = _learn(sim, mv, T, lam0, sensitivities=sensitivities)
            break
        except ShootingError:
            continue
    if found is None:
        # continuation: from the double integrator (f = 0) to the full model
        lam = starts[-1]
        try:
            for factor in CONTINUATION:
                scaled = mv.model.with_f_scaled(float(factor))
                s_sim = CostateSimulator(scaled, q0, v0, u_max, n_steps=mv.n_steps)
                lam, _ = _learn(
                    s_sim,
                    Movement(scaled, mv.goals, mv.n_steps),
                    T,
                    lam,
                    sensitivities=sensitivities,
                )
                sim.evaluations += s_sim.evaluations
            found = _learn(sim, mv, T, lam, sensitivities=sensitivities)
        except ShootingError as exc:
            raise Infeasible(
                mv.model.dofs[0] if n == 1 else "all",
                f"no extremal controls reach the goals at T = {T:g} s ({exc})",
            ) from None
    lam, final = found
    return extremal_solution(mv, lam, final, T, "energy", t0=t0, evaluations=sim.evaluations)


def extremal_solution(
    mv: Movement,
    lam: np.ndarray,
    final: np.ndarray,
    T: float,
    objective: str,
    *,
    t0: float,
    evaluations: int,
    **more,
) -> Solution:
    """The extremal controls of the initial costates ``lam = [lam_q (n), lam_v (n)]``
    (rows ``[KIND_EXTREMAL, u_max, lam_q(0), lam_v(0), 0]``), costed by the ``final``
    state ``(6 n,)`` of :class:`CostateSimulator`; ``t0``: when the solve began."""
    n = mv.model.n_dof
    rows = np.zeros((n, 5))
    rows[:, 0] = KIND_EXTREMAL
    rows[:, 1] = mv.column("u_max")
    rows[:, 2] = lam[:n]
    rows[:, 3] = lam[n:]
    return Solution(
        movement=mv,
        family="extremal",
        objective=objective,
        T_s=float(T),
        controls=rows,
        energy=float(final[4 * n : 5 * n].sum()),
        work=float(final[5 * n : 6 * n].sum()),
        final_state_error=final_error(mv, final),
        solve_time_s=time.perf_counter() - t0,
        evaluations=evaluations,
        **more,
    )


def learned_extremal(mv: Movement, T: float, *, sensitivities: bool = True) -> Solution:
    """The extremal of one coupling group, started from its bang-slope-bang solution
    (from the double integrator's ramp when bang-slope-bang does not converge)."""
    t0 = time.perf_counter()
    try:
        bsb = fixed_time_group(
            mv, T, family="bang-slope-bang", broyden=True, sensitivities=sensitivities
        )
    except Infeasible:
        bsb = None
    start = None if bsb is None else bsb.controls
    sol = extremal_group(mv, T, start=start, sensitivities=sensitivities)
    spent = sol.evaluations + (0 if bsb is None else bsb.evaluations)
    return Solution(
        **{**sol.__dict__, "solve_time_s": time.perf_counter() - t0, "evaluations": spent}
    )


def auto_group(mv: Movement, T: float, *, cost: str = "u2", sensitivities: bool = True) -> Solution:
    """The least-cost family of one coupling group at time ``T`` among those that converge.

    ``u2``: bang-slope-bang, then the extremal started from it (the extremal alone when
    bang-slope-bang fails; bang-slope-bang alone under a ``du_max`` bound). ``work``:
    bang-slope-bang and bang-pause-bang. ``extra["candidates"]`` holds each family's
    cost (``None``: it did not converge).
    """
    t0 = time.perf_counter()
    col = "energy" if cost == "u2" else "work"
    found: dict[str, Solution | None] = {}
    errors = []
    families = ["bang-slope-bang"] + (["extremal"] if cost == "u2" else ["bang-pause-bang"])
    for family in families:
        try:
            if family == "extremal":
                if any(g.du_max is not None for g in mv.goals):
                    continue
                bsb = found.get("bang-slope-bang")
                found[family] = extremal_group(
                    mv, T, start=bsb.controls if bsb else None, sensitivities=sensitivities
                )
            else:
                found[family] = fixed_time_group(
                    mv, T, family=family, cost=cost, broyden=True, sensitivities=sensitivities
                )
        except Infeasible as exc:
            found[family] = None
            errors.append(str(exc))
        except ValueError as exc:  # f outside what the costates can differentiate
            if family != "extremal":
                raise
            found[family] = None
            errors.append(f"extremal: {exc}")
    done = {k: s for k, s in found.items() if s is not None}
    if not done:
        raise Infeasible(
            mv.model.dofs[0] if mv.model.n_dof == 1 else "all",
            f"no family reaches the goals at T = {T:g} s ({'; '.join(errors)})",
        )
    best = min(done.values(), key=lambda s: getattr(s, col))
    candidates = {k: (None if s is None else getattr(s, col)) for k, s in found.items()}
    return Solution(
        **{
            **best.__dict__,
            "solve_time_s": time.perf_counter() - t0,
            "evaluations": sum(s.evaluations for s in done.values()),
            "extra": {**best.extra, "candidates": candidates},
        }
    )
