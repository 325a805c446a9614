"""Fixed-time shooting of the test-control families (bang-bang, bang-pause-bang,
bang-slope-bang): two learned parameters per DOF, all DOFs together."""

from __future__ import annotations

import math
import time

import numpy as np

from . import newton_kernel
from .integrate import KIND_PULSE, KIND_SLOPE
from .movement import COSTS, FAMILIES, DofGoal, Infeasible, Movement, Solution, final_error
from .shooting import ShootingError, newton
from .simulate import Simulator


def _guess(g: DofGoal, T: float, family: str, pause_ratio: float) -> tuple[float, float]:
    """Double-integrator parameters of the family at time ``T`` (``f = 0``)."""
    dv = g.vf - g.v0
    d_lin = g.qf - g.q0 - g.v0 * T
    if family == "bang-slope-bang":
        # the linear u = a + b t meeting both boundary conditions (u(0), u(T)):
        # [[T, T^2/2], [T^2/2, T^3/6]] [a, b] = [dv, d_lin] solved in closed form
        a = 6.0 * d_lin / T**2 - 2.0 * dv / T
        b = 6.0 * dv / T**2 - 12.0 * d_lin / T**3
        return float(a), float(a + b * T)
    tau = max((1.0 - pause_ratio) * T / 2.0, 1e-6 * T)
    d = g.qf - g.q0 - 0.5 * (g.v0 + g.vf) * T
    a = d / (tau * (T - tau)) if abs(d) > 1e-15 else 1e-9
    # first switch: the symmetric accelerating time, shifted for the net impulse dv
    t1 = tau + (dv / (2.0 * a) if abs(a) > 1e-12 else 0.0)
    return a, float(np.clip(t1, 0.0, T * (1 - pause_ratio)))


def _compensated(mv: Movement, ramps: np.ndarray) -> np.ndarray:
    """The double integrator's ramp values ``(2 n,)`` (each DOF's ``u(0), u(T)``) plus
    ``f / g`` at the boundary states: the drift held against at both ends, a start
    nearer the solution when ``f`` dominates (the suite's Newton: 238 -> 162
    simulations in all, the same solutions)."""
    f0 = mv.model.f(mv.column("q0"), mv.column("v0"))
    f1 = mv.model.f(mv.column("qf"), mv.column("vf"))
    held = np.stack([f0, f1], axis=1) / mv.model.gains[:, None]
    return ramps + held.ravel()


def _rows(
    params: np.ndarray, mv: Movement, T: float, family: str, pause_ratio: float
) -> np.ndarray:
    """Control rows ``(m, n, 5)`` from parameters ``(m, 2 n)``."""
    m = params.shape[0]
    n = mv.model.n_dof
    p = params.reshape(m, n, 2)
    rows = np.zeros((m, n, 5))
    if family == "bang-slope-bang":
        # parameters: the ramp's values at 0 and T (clipped at +-u_max)
        rows[..., 0] = KIND_SLOPE
        rows[..., 1] = mv.column("u_max")[None]
        rows[..., 2] = (p[..., 1] - p[..., 0]) / T
        rows[..., 3] = p[..., 0]
    else:
        rows[..., 0] = KIND_PULSE
        rows[..., 1] = p[..., 0]
        rows[..., 3] = p[..., 1]
        rows[..., 4] = pause_ratio * T if family == "bang-pause-bang" else 0.0
    return rows


def _solve_at(
    mv: Movement,
    sim: Simulator,
    T: float,
    family: str,
    pause_ratio: float,
    p0: np.ndarray,
    *,
    broyden: bool = False,
    sensitivities: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    n = mv.model.n_dof
    target = np.concatenate([mv.column("qf"), mv.column("vf")])
    if mv.model.compiled:
        # the whole iteration in one compiled call (the same steps as shooting.newton)
        ramp = family == "bang-slope-bang"
        found = newton_kernel.learn(
            newton_kernel.FAMILY_RAMP if ramp else newton_kernel.FAMILY_PULSE,
            sim,
            T,
            target,
            p0,
            u_max=mv.column("u_max"),
            pause_s=pause_ratio * T if family == "bang-pause-bang" else 0.0,
            broyden=broyden,
            exact=sensitivities,
        )
        if found is not None:
            return found
    last: list[tuple[np.ndarray, np.ndarray]] = []  # Broyden: the last batch, to reuse

    def residual_many(params: np.ndarray) -> np.ndarray:
        out = sim.final(_rows(params, mv, T, family, pause_ratio), np.full(len(params), T))
        if broyden:
            last[:] = [(params.copy(), out)]
        return out[:, : 2 * n] - target[None]

    p, _, _ = newton(residual_many, p0, broyden=broyden)
    if last:
        hit = np.flatnonzero(np.all(last[0][0] == p[None], axis=1))
        if hit.size:
            return p, last[0][1][hit[0]]
    final = sim.final(_rows(p[None], mv, T, family, pause_ratio), np.array([T]))[0]
    return p, final


def fixed_time_group(
    mv: Movement,
    T: float,
    *,
    family: str = "bang-slope-bang",
    cost: str = "u2",
    pause_ratio: float | None = None,
    broyden: bool = False,
    start_u: np.ndarray | None = None,
    sensitivities: bool = True,
) -> Solution:
    """Energy-efficient controls of ``family`` reaching every goal at time ``T``.

    ``bang-pause-bang`` chooses the (shared) pause ratio minimising ``cost`` by a
    golden-section search unless ``pause_ratio`` is given; the others have no free
    shape parameter. ``broyden``: Newton with Broyden updates after accepted steps
    (fewer simulations; the same solution to the tolerance). ``sensitivities``:
    bang-slope-bang's Newton on the exact Jacobian from one simulation with forward
    sensitivities per iterate (:mod:`synth.control.sensitivity`); False: differenced.
    Raises :class:`Infeasible` when a bound cannot be met.
    """
    if family not in FAMILIES:
        raise ValueError(f"control must be one of {', '.join(FAMILIES)}")
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {', '.join(COSTS)}")
    t0 = time.perf_counter()
    n = mv.model.n_dof
    sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
    col = 2 * n if cost == "u2" else 3 * n

    planned = (
        [np.asarray(start_u, dtype=float).ravel()]
        if start_u is not None and family == "bang-slope-bang"
        else []
    )

    def solve(ratio: float, p0: np.ndarray | None = None):
        return _solve_family(
            mv, sim, T, family, ratio, p0, planned, broyden=broyden, sensitivities=sensitivities
        )

    try:
        if family == "bang-pause-bang" and pause_ratio is None:
            ratio, (p, final) = _golden_pause(
                lambda r, p0=None: solve(r, p0), col, n, mv.column("u_max")
            )
        else:
            ratio = (pause_ratio or 0.0) if family == "bang-pause-bang" else 0.0
            p, final = solve(ratio)
    except ShootingError as exc:
        raise Infeasible(
            mv.model.dofs[0] if n == 1 else "all",
            f"no {family} controls reach the goals at T = {T:g} s ({exc})",
        ) from None
    rows = _rows(p[None], mv, T, family, ratio)[0]
    _check_bounds(mv, rows, T, family)
    err = final_error(mv, final)
    return Solution(
        movement=mv,
        family=family,
        objective="energy",
        T_s=float(T),
        controls=rows,
        energy=float(final[2 * n : 3 * n].sum()),
        work=float(final[3 * n : 4 * n].sum()),
        final_state_error=err,
        solve_time_s=time.perf_counter() - t0,
        evaluations=sim.evaluations,
        extra={"pause_ratio": ratio} if family == "bang-pause-bang" else {},
    )


def _solve_family(
    mv: Movement,
    sim: Simulator,
    T: float,
    family: str,
    ratio: float,
    p0: np.ndarray | None,
    planned: list[np.ndarray],
    *,
    broyden: bool,
    sensitivities: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Parameters ``(2 n,)`` and final state of ``family`` at ``T``: Newton from ``p0``, the
    planned starts and the double integrator's guess, then continuation from ``f = 0``,
    then a coarse grid's best point."""
    guess = np.concatenate([_guess(g, T, family, ratio) for g in mv.goals])
    first = [_compensated(mv, guess)] if family == "bang-slope-bang" else []
    for start in ([p0] if p0 is not None else []) + planned + first + [guess]:
        try:
            return _solve_at(
                mv, sim, T, family, ratio, start, broyden=broyden, sensitivities=sensitivities
            )
        except ShootingError:
            continue
    # continuation: from the double integrator (f = 0) to the full model
    try:
        p = guess
        for factor in np.linspace(0.125, 0.875, 7):
            scaled = Movement(mv.model.with_f_scaled(float(factor)), mv.goals, mv.n_steps)
            s_sim = Simulator(scaled.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
            p, _ = _solve_at(
                scaled, s_sim, T, family, ratio, p, broyden=broyden, sensitivities=sensitivities
            )
            sim.evaluations += s_sim.evaluations
        return _solve_at(mv, sim, T, family, ratio, p, broyden=broyden, sensitivities=sensitivities)
    except ShootingError:
        pass
    # last resort: a coarse grid of each DOF's two parameters picks the basin
    start = _grid_start(mv, sim, T, family, ratio, guess)
    return _solve_at(mv, sim, T, family, ratio, start, broyden=broyden, sensitivities=sensitivities)


def _grid_start(
    mv: Movement,
    sim: Simulator,
    T: float,
    family: str,
    ratio: float,
    p: np.ndarray,
    *,
    size: int = 21,
    sweeps: int = 2,
) -> np.ndarray:
    """The best point of a per-DOF parameter grid (one batched simulation per DOF),
    sweeping the DOFs in turn with the others held: a start for Newton when the
    double-integrator guess lies in the wrong basin."""
    n = mv.model.n_dof
    p = p.copy()
    target = np.concatenate([mv.column("qf"), mv.column("vf")])
    scale = np.concatenate([np.ones(n), np.full(n, T)])
    for _ in range(sweeps):
        for i, g in enumerate(mv.goals):
            a = np.linspace(-g.u_max, g.u_max, size)
            # switch times just inside the movement: at its very ends a switch has no
            # effect on one side, which leaves Newton without a slope
            span = T * (1 - ratio)
            inner = np.clip(np.linspace(0.0, span, size), 1e-5 * span, (1 - 1e-5) * span)
            b = a if family == "bang-slope-bang" else inner
            aa, bb = (x.ravel() for x in np.meshgrid(a, b))
            batch = np.repeat(p[None], aa.size, axis=0)
            batch[:, 2 * i], batch[:, 2 * i + 1] = aa, bb
            out = sim.final(_rows(batch, mv, T, family, ratio), np.full(aa.size, T))
            miss = np.abs(out[:, : 2 * n] - target[None]) * scale[None]
            p = batch[int(np.argmin(np.nan_to_num(miss.sum(axis=1), nan=np.inf)))]
    return p


def _golden_pause(
    solve,
    col: int,
    n: int,
    u_max: np.ndarray,
    *,
    lo: float = 0.0,
    hi: float = 0.9,
    tol: float = 1e-4,
):
    """Golden-section search of the pause ratio minimising the cost column ``col``.

    A longer pause needs larger magnitudes: ratios whose magnitudes exceed ``u_max``
    cost infinity, so the search settles on the bound when it binds.
    """
    phi = (math.sqrt(5) - 1) / 2
    cache: dict[float, tuple] = {}
    warm = [None]

    def cost(r: float) -> float:
        if r not in cache:
            try:
                p, final = solve(r, warm[0])
            except ShootingError:
                cache[r] = (None, None, math.inf)
                return math.inf
            warm[0] = p
            over = np.any(np.abs(p.reshape(n, 2)[:, 0]) > u_max * (1 + 1e-12))
            cache[r] = (p, final, math.inf if over else float(final[col : col + n].sum()))
        return cache[r][2]

    a, b = lo, hi
    c, d = b - phi * (b - a), a + phi * (b - a)
    fc, fd = cost(c), cost(d)
    while b - a > tol:
        if fc < fd or (fc == fd == math.inf):
            b, d, fd = d, c, fc
            c = b - phi * (b - a)
            fc = cost(c)
        else:
            a, c, fc = c, d, fd
            d = a + phi * (b - a)
            fd = cost(d)
    cost(lo)  # a pure bang-bang is the last resort
    best = min(cache, key=lambda r: cache[r][2])
    if not math.isfinite(cache[best][2]):
        raise ShootingError("no pause length meets the magnitude bounds")
    return best, cache[best][:2]


def _check_bounds(mv: Movement, rows: np.ndarray, T: float, family: str) -> None:
    for name, g, row in zip(mv.model.dofs, mv.goals, rows, strict=True):
        if family != "bang-slope-bang" and abs(row[1]) > g.u_max * (1 + 1e-9):
            raise Infeasible(
                name,
                f"T = {T:g} s is too short: needs |u| = {abs(row[1]):.6g} > u_max = {g.u_max:g}",
            )
        if family == "bang-slope-bang":
            if g.du_max is not None and abs(row[2]) > g.du_max * (1 + 1e-9):
                raise Infeasible(
                    name,
                    f"needs |du/dt| = {abs(row[2]):.6g} > du_max = {g.du_max:g} at T = {T:g} s",
                )
        for t_switch in (row[3], row[3] + row[4]):
            if family != "bang-slope-bang" and not -1e-9 * T <= t_switch <= T * (1 + 1e-9):
                raise Infeasible(name, f"T = {T:g} s: the switch time falls outside the movement")
