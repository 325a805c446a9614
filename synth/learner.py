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
   (:mod:`synth.extremal`) and ``auto`` keeps the least-cost family that converges.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .costate import extremal_path
from .integrate import KIND_EXTREMAL, KIND_PULSE, KIND_SLOPE
from .model import ReducedModel
from .shooting import ShootingError, bisect, check_monotonic, expand_bracket, newton
from .simulate import Simulator, control_values

FAMILIES = ("bang-bang", "bang-pause-bang", "bang-slope-bang")
CONTROLS = (*FAMILIES, "extremal", "auto")  # what fixed_time / solve_energy_optimal take
MIN_MOVEMENT_S = 0.01  # the time scale of the shortest movement searched for
COSTS = ("u2", "work")  # sum of int u^2 dt, or of int |u q_dot| dt


class Infeasible(ValueError):
    """A target out of reach within the bounds and time; names the DOF."""

    def __init__(self, dof: str, message: str, *, reachable: tuple[float, float] | None = None):
        self.dof = dof
        self.reachable = reachable
        extra = f" (reachable: {reachable[0]:.6g} .. {reachable[1]:.6g})" if reachable else ""
        super().__init__(f"DOF {dof}: {message}{extra}")


@dataclass(frozen=True)
class DofGoal:
    """Boundary states and bounds of one DOF (``du_max``: bound on ``|du/dt|``)."""

    q0: float
    qf: float
    v0: float = 0.0
    vf: float = 0.0
    u_max: float = 1.0
    du_max: float | None = None

    def __post_init__(self) -> None:
        values = [self.q0, self.qf, self.v0, self.vf, self.u_max]
        if not all(math.isfinite(v) for v in values):
            raise ValueError("boundary states and bounds must be finite")
        if self.u_max <= 0 or (self.du_max is not None and not self.du_max > 0):
            raise ValueError("u_max and du_max must be positive")


@dataclass(frozen=True, eq=False)
class Movement:
    """A point-to-point movement of every DOF of ``model``."""

    model: ReducedModel
    goals: tuple[DofGoal, ...]
    n_steps: int = 200

    def __post_init__(self) -> None:
        if len(self.goals) != self.model.n_dof:
            raise ValueError("one goal per DOF of the model")

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(g, name) for g in self.goals], dtype=float)


@dataclass(frozen=True, eq=False)
class Solution:
    """A learned movement: controls ``(n_dof, 5)`` rows (see :mod:`synth.integrate`)."""

    movement: Movement
    family: str
    objective: str
    T_s: float
    controls: np.ndarray
    energy: float
    work: float
    final_state_error: float
    solve_time_s: float
    evaluations: int
    T_min_s: float | None = None
    extra: dict = field(default_factory=dict)

    def sample(self, n: int = 201) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``t (n,)``, ``q (n, n_dof)``, ``q_dot (n, n_dof)``, ``u (n, n_dof)``."""
        mv = self.movement
        if np.any(self.controls[:, 0] == KIND_EXTREMAL):
            return self._sample_groups(n)
        sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
        t = np.linspace(0.0, self.T_s, n)
        states = sim.path(self.controls, self.T_s, t)
        k = mv.model.n_dof
        u = np.array([control_values(self.controls, ti) for ti in t])
        return t, states[:, :k], states[:, k : 2 * k], u

    def _sample_groups(self, n: int):
        """Each coupling group with its own integrator (extremal rows: the costates')."""
        mv = self.movement
        k = mv.model.n_dof
        t = np.linspace(0.0, self.T_s, n)
        q, v, u = np.zeros((n, k)), np.zeros((n, k)), np.zeros((n, k))
        groups = mv.model.coupling_groups()
        for index in groups:
            idx = list(index)
            model = mv.model if len(groups) == 1 else mv.model.subset(index)
            q0, v0, rows = mv.column("q0")[idx], mv.column("v0")[idx], self.controls[idx]
            if rows[0, 0] == KIND_EXTREMAL:
                q[:, idx], v[:, idx], u[:, idx] = extremal_path(
                    model, q0, v0, rows, self.T_s, n, n_steps=mv.n_steps
                )
                continue
            states = Simulator(model, q0, v0, n_steps=mv.n_steps).path(rows, self.T_s, t)
            q[:, idx], v[:, idx] = states[:, : len(idx)], states[:, len(idx) : 2 * len(idx)]
            u[:, idx] = np.array([control_values(rows, ti) for ti in t])
        return t, q, v, u

    def params(self) -> dict[str, dict]:
        """The learned parameters per DOF, in words."""
        out = {}
        families = self.extra.get("families", {})
        model = self.movement.model
        for name, row, gain in zip(model.dofs, self.controls, model.gains, strict=True):
            if row[0] == KIND_EXTREMAL:
                p = {
                    "u_max": float(row[1]),
                    "costate_q0": float(row[2]),
                    "costate_v0": float(row[3]),
                    "u_start": float(np.clip(-0.5 * gain * row[3], -row[1], row[1])),
                }
            elif row[0] == KIND_PULSE:
                a, b = row[3], row[3] + row[4]
                p = {
                    "magnitude": float(row[1]),
                    "switch_times_s": [float(a), float(b)],
                    "pause_s": float(row[4]),
                }
            else:
                T = self.T_s
                ends = [float(np.clip(row[3] + row[2] * t, -row[1], row[1])) for t in (0.0, T)]
                clip_times = (
                    []
                    if row[2] == 0
                    else sorted(
                        float(t)
                        for t in ((-row[1] - row[3]) / row[2], (row[1] - row[3]) / row[2])
                        if 0.0 < t < T
                    )
                )
                p = {
                    "level": float(row[1]),
                    "slope": float(row[2]),
                    "u_start": ends[0],
                    "u_end": ends[1],
                    "switch_times_s": clip_times,
                }
            out[name] = {"family": families.get(name, self.family), **p}
        return out


# -- the time-optimal stage ---------------------------------------------------------------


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


# -- fixed-time shooting ------------------------------------------------------------------


def _guess(g: DofGoal, T: float, family: str, pause_ratio: float) -> tuple[float, float]:
    """Double-integrator parameters of the family at time ``T`` (``f = 0``)."""
    dv = g.vf - g.v0
    d_lin = g.qf - g.q0 - g.v0 * T
    if family == "bang-slope-bang":
        # the linear u = a + b t meeting both boundary conditions (u(0), u(T))
        a, b = np.linalg.solve([[T, T**2 / 2], [T**2 / 2, T**3 / 6]], [dv, d_lin])
        return float(a), float(a + b * T)
    tau = max((1.0 - pause_ratio) * T / 2.0, 1e-6 * T)
    d = g.qf - g.q0 - 0.5 * (g.v0 + g.vf) * T
    a = d / (tau * (T - tau)) if abs(d) > 1e-15 else 1e-9
    # first switch: the symmetric accelerating time, shifted for the net impulse dv
    t1 = tau + (dv / (2.0 * a) if abs(a) > 1e-12 else 0.0)
    return a, float(np.clip(t1, 0.0, T * (1 - pause_ratio)))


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
) -> tuple[np.ndarray, np.ndarray]:
    n = mv.model.n_dof
    target = np.concatenate([mv.column("qf"), mv.column("vf")])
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


def fixed_time(
    mv: Movement,
    T: float,
    *,
    family: str = "bang-slope-bang",
    cost: str = "u2",
    pause_ratio: float | None = None,
    start_u: np.ndarray | None = None,
) -> Solution:
    """Energy-efficient controls of ``family`` (one of :data:`CONTROLS`) reaching every
    goal at time ``T``.

    ``start_u`` : (n_dof, 2) float, optional
        For ``bang-slope-bang``: the ramp's values at 0 and ``T`` that Newton starts from
        before the double integrator's (e.g. the inverse dynamics of a planned path).

    DOFs that no ``f`` term links are learned separately (the cost is a sum, so the
    parts' optima make the whole's); see :func:`_fixed_time_group` and, for
    ``extremal`` and ``auto``, :mod:`synth.extremal`. With ``auto`` each group keeps
    its own least-cost family (``extra["families"]`` per DOF).
    """
    solve_group = _group_solver(family, cost, pause_ratio)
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


def _group_solver(family: str, cost: str, pause_ratio: float | None):
    """``(movement, T) -> Solution`` for one coupling group learned with ``family``."""
    if family not in CONTROLS:
        raise ValueError(f"control must be one of {', '.join(CONTROLS)}")
    if family in ("extremal", "auto"):
        from .extremal import auto_group, learned_extremal  # they build on this module

        if family == "auto":
            return lambda mv, T, start=None: auto_group(mv, T, cost=cost)
        if cost != "u2":
            raise ValueError("extremal controls minimise int u^2 dt (cost 'u2')")
        return lambda mv, T, start=None: learned_extremal(mv, T)

    def solve(mv: Movement, T: float, start=None) -> Solution:
        return _fixed_time_group(
            mv, T, family=family, cost=cost, pause_ratio=pause_ratio, start_u=start
        )

    return solve


def _fixed_time_group(
    mv: Movement,
    T: float,
    *,
    family: str = "bang-slope-bang",
    cost: str = "u2",
    pause_ratio: float | None = None,
    broyden: bool = False,
    start_u: np.ndarray | None = None,
) -> Solution:
    """Energy-efficient controls of ``family`` reaching every goal at time ``T``.

    ``bang-pause-bang`` chooses the (shared) pause ratio minimising ``cost`` by a
    golden-section search unless ``pause_ratio`` is given; the others have no free
    shape parameter. ``broyden``: Newton with Broyden updates after accepted steps
    (fewer simulations; the same solution to the tolerance). Raises :class:`Infeasible`
    when a bound cannot be met.
    """
    if family not in FAMILIES:
        raise ValueError(f"control must be one of {', '.join(FAMILIES)}")
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {', '.join(COSTS)}")
    t0 = time.perf_counter()
    n = mv.model.n_dof
    sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
    col = 2 * n if cost == "u2" else 3 * n

    def guess(ratio: float) -> np.ndarray:
        return np.concatenate([_guess(g, T, family, ratio) for g in mv.goals])

    planned = (
        [np.asarray(start_u, dtype=float).ravel()]
        if start_u is not None and family == "bang-slope-bang"
        else []
    )

    def solve(ratio: float, p0: np.ndarray | None = None):
        for start in ([p0] if p0 is not None else []) + planned + [guess(ratio)]:
            try:
                return _solve_at(mv, sim, T, family, ratio, start, broyden=broyden)
            except ShootingError:
                continue
        # continuation: from the double integrator (f = 0) to the full model
        try:
            p = guess(ratio)
            for factor in np.linspace(0.125, 0.875, 7):
                scaled = Movement(mv.model.with_f_scaled(float(factor)), mv.goals, mv.n_steps)
                s_sim = Simulator(
                    scaled.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps
                )
                p, _ = _solve_at(scaled, s_sim, T, family, ratio, p, broyden=broyden)
                sim.evaluations += s_sim.evaluations
            return _solve_at(mv, sim, T, family, ratio, p, broyden=broyden)
        except ShootingError:
            pass
        # last resort: a coarse grid of each DOF's two parameters picks the basin
        start = _grid_start(mv, sim, T, family, ratio, guess(ratio))
        return _solve_at(mv, sim, T, family, ratio, start, broyden=broyden)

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
    err = _final_error(mv, final)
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


def _final_error(mv: Movement, final: np.ndarray) -> float:
    n = mv.model.n_dof
    return float(
        max(
            np.max(np.abs(final[:n] - mv.column("qf"))),
            np.max(np.abs(final[n : 2 * n] - mv.column("vf"))),
        )
    )


# -- the two objectives -------------------------------------------------------------------


def solve_time_optimal(mv: Movement, *, family: str = "bang-bang") -> Solution:
    """The time-optimal movement, all DOFs synchronised to finish at ``T_min``.

    One DOF: its bang-bang at full magnitude. Several: every DOF is re-solved with
    ``family`` at the smallest ``T >= T_min`` where all bounds hold (the slowest DOF
    then runs at full magnitude), so all finish together.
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
            final_state_error=_final_error(mv, final),
            solve_time_s=time.perf_counter() - t0,
            evaluations=sim.evaluations,
            T_min_s=T_min,
            extra={"dof_times_s": times},
        )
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


def solve_energy_optimal(
    mv: Movement, T: float, *, family: str = "bang-slope-bang", cost: str = "u2"
) -> Solution:
    """Energy-efficient movement at the prescribed time ``T``; checks ``T >= T_min`` first."""
    t0 = time.perf_counter()
    try:
        sol = fixed_time(mv, T, family=family, cost=cost)
    except Infeasible:
        T_min, _, times = time_optimal(mv)
        if T < T_min:
            slow = mv.model.dofs[int(np.argmax(times))]
            raise Infeasible(
                slow, f"T = {T:g} s is shorter than the minimal time T_min = {T_min:.6g} s"
            ) from None
        raise
    return Solution(**{**sol.__dict__, "solve_time_s": time.perf_counter() - t0})
