"""Learning control vs direct collocation (CasADi + IPOPT), the same problems, same run.

Energy-optimal point-to-point movements (``sum int u^2 dt`` at a prescribed time,
``|u| <= u_max``), a suite drawn by seed (issue 17):

* gravity pendulums ``q_ddot = u - (g/l) cos q - c q_dot``: strokes 0.2-1.2 rad up or
  down from starts between hanging and horizontal, ``g/l`` 5-30 1/s^2, drag ``c`` 0-2
  1/s, ``u_max`` 1.5-3 times the largest gravity torque, ``T`` 1.1-3 x ``T_min``;
* coupled 2- and 3-DOF chains (gravity, ``sin(q_i - q_j) q_dot_j^2`` coupling, drag);
* the 7-DOF swing (trunk and both legs, Winter's gravity terms, the walk_clean sample's
  right swing), and the pendulum of issue 17 (``q_ddot = u - 15 cos q``, up 0.6 rad from
  hanging in 1 s, ``|u| <= 40``).

The learner runs ``control="auto"`` (bang-slope-bang and the extremal, the lesser
energy); "bsb" is bang-slope-bang alone (the default family), timed in the same run. The
baseline is trapezoidal collocation (states and controls at ``N + 1``
nodes, the cost by the trapezoid rule) solved by IPOPT: "ipopt ms" times the solve on
the pre-built NLP from straight-line states, "warm ms" from the learner's solution,
"build ms" building the NLP and solving it once; "cpu ms" and "warm cpu" are the
learner's and the warm IPOPT's median process CPU times (the wall times on a shared
machine count other processes' time slices too); "sims" the learner's simulations
(one with sensitivities counts as one). Each learned movement is solved once more with
differenced Jacobians (``sensitivities=False``), the check of the exact ones: the
largest energy and final-state differences are printed under the table. Energies: the learner's is the RK4
integral of its own control; "E fine" re-integrates the learned control with 8 x the
steps. Errors: the learner's final state under its integrator and under the 8 x finer
one; the collocation's control (piecewise linear) re-simulated by RK4, 16 steps per
interval. A second table checks time-optimal movements: the learner's ``T_min`` against
minimum-time collocation (free ``T``, same scheme) with ``--intervals`` and, to check
that it has converged, ``--fine-intervals``; each the lesser ``T`` of the solves from
straight lines and from the learner's movement.

    .venv/bin/python benchmarks/learner.py [--seed 17] [--pendulums 12] [--chains 3]
        [--intervals 200] [--fine-intervals 800] [--repeats 5] [--only-time | --only-energy]
        [--compile]   # the first solve's compile in a fresh process with an empty numba cache
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from pipeline.core.rk4 import rk4_step
from pipeline.core.skeleton import SEGMENTS
from pipeline.core.terms import parse_term
from pipeline.formats.motion_io import read_motion
from synth.control.anthropometry import gravity_terms
from synth.control.costate import CostateSimulator
from synth.control.integrate import KIND_EXTREMAL
from synth.control.learner import (
    DofGoal,
    Infeasible,
    Movement,
    Solution,
    solve_energy_optimal,
    solve_time_optimal,
    time_optimal,
)
from synth.control.model import ReducedModel
from synth.control.simulate import Simulator

REPO = Path(__file__).resolve().parents[1]
HANG = -math.pi / 2
FINE = 8  # the re-integration's step refinement


# -- the suite ---------------------------------------------------------------------------


def _pendulum(rng: np.random.Generator) -> tuple[str, Movement, float]:
    k = rng.uniform(5.0, 30.0)
    drag = rng.uniform(0.0, 2.0)
    while True:
        q0 = rng.uniform(HANG, 0.0)
        stroke = rng.uniform(0.2, 1.2) * rng.choice([-1.0, 1.0])
        if HANG - 0.3 <= q0 + stroke <= 0.3:  # ends near the hanging..horizontal range
            break
    # enough torque to hold the pendulum anywhere on its way, with a drawn margin
    hold = k * max(abs(math.cos(q)) for q in np.linspace(q0, q0 + stroke, 50))
    u_max = rng.uniform(1.5, 3.0) * max(hold, 0.2 * k)
    model = ReducedModel.from_terms({"x": [("cos(x)", k), ("x_dot", drag)]})
    mv = Movement(model, (DofGoal(q0, q0 + stroke, u_max=u_max),))
    T_min = time_optimal(mv)[0]
    stretch = rng.uniform(1.1, 3.0)
    name = f"pendulum k={k:.1f} c={drag:.2f} q0={q0:+.2f} d={stroke:+.2f} {stretch:.2f}Tmin"
    return name, mv, stretch * T_min


def _chain(rng: np.random.Generator, k: int) -> tuple[str, Movement, float]:
    names = "abc"[:k]
    while True:
        grav = rng.uniform(3.0, 15.0, k)
        terms = {}
        for i, a in enumerate(names):
            t = [(f"cos({a})", grav[i]), (f"{a}_dot", rng.uniform(0.0, 1.0))]
            for j in (i - 1, i + 1):
                if 0 <= j < k:
                    t.append((f"sin({a} - {names[j]})*{names[j]}_dot**2", rng.uniform(0.05, 0.3)))
            terms[a] = t
        model = ReducedModel.from_terms(terms)
        q0 = rng.uniform(HANG - 0.2, HANG + 0.6, k)
        stroke = rng.uniform(0.2, 0.8, k) * rng.choice([-1.0, 1.0], k)
        goals = tuple(
            DofGoal(q0[i], q0[i] + stroke[i], u_max=rng.uniform(1.5, 3.0) * grav[i])
            for i in range(k)
        )
        mv = Movement(model, goals)
        try:
            T_min = time_optimal(mv)[0]
        except Infeasible:
            continue
        stretch = rng.uniform(1.1, 3.0)
        return f"{k}-DOF chain {stretch:.2f}Tmin", mv, stretch * T_min


def swing_problem() -> tuple[Movement, float]:
    """The right leg's first full swing of walk_clean, every segment a DOF."""
    motion = read_motion(REPO / "sample_videos" / "walk_clean_motion.csv")
    t0 = motion.events["toe_off_r"][0]
    t1 = next(t for t in motion.events["heel_strike_r"] if t > t0)
    i0, i1 = (int(np.argmin(np.abs(motion.time_s - t))) for t in (t0, t1))
    vel = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    model = ReducedModel.from_terms(gravity_terms(dict(motion.skeleton.segment_lengths_m)))
    goals = tuple(
        DofGoal(
            q0=float(motion.angles_rad[i0, k]),
            qf=float(motion.angles_rad[i1, k]),
            v0=float(vel[i0, k]),
            vf=float(vel[i1, k]),
            u_max=300.0,
        )
        for k in range(len(SEGMENTS))
    )
    return Movement(model, goals), float(motion.time_s[i1] - motion.time_s[i0])


def issue_pendulum() -> tuple[Movement, float]:
    """Issue 17's pendulum: up 0.6 rad from hanging in 1 s against 15 cos q, |u| <= 40."""
    model = ReducedModel.from_terms({"x": "15*cos(x)"})
    return Movement(model, (DofGoal(HANG, HANG + 0.6, u_max=40.0),)), 1.0


def suite(seed: int, *, pendulums: int = 12, chains: int = 3) -> list[tuple[str, Movement, float]]:
    """The problems ``(name, movement, T)`` drawn by ``seed``."""
    rng = np.random.default_rng(seed)
    out = [("issue-17 pendulum", *issue_pendulum())]
    out += [_pendulum(rng) for _ in range(pendulums)]
    out += [_chain(rng, 2) for _ in range(chains)]
    out += [_chain(rng, 3) for _ in range(chains)]
    out.append(("7-DOF swing", *swing_problem()))
    return out


# -- the collocation baseline ------------------------------------------------------------


def _accel(mv: Movement, q, v, u):
    """``g u - f(q, q_dot)`` on CasADi symbols."""
    import casadi as ca

    env = {}
    for i, d in enumerate(mv.model.dofs):
        env[d], env[f"{d}_dot"] = q[i], v[i]
    rows = []
    for i, terms in enumerate(mv.model.f_terms):
        f = 0
        for text, coef in terms:
            f += coef * _casadi_term(text, env)
        rows.append(mv.model.gains[i] * u[i] - f)
    return ca.vertcat(*rows)


def collocation(mv: Movement, T: float | None, n_intervals: int):
    """Trapezoidal collocation NLP, built once.

    ``T`` given: minimum energy at that time; ``None``: minimum time (``T`` a variable).
    Returns ``solve(x0) -> (cost, T, u_nodes (N + 1, n), x, success)``; ``x0=None``
    starts from straight lines.
    """
    import casadi as ca

    n, N = mv.model.n_dof, n_intervals
    q = ca.SX.sym("q", n, N + 1)
    v = ca.SX.sym("v", n, N + 1)
    u = ca.SX.sym("u", n, N + 1)
    tf = ca.SX.sym("T") if T is None else T
    h = tf / N
    acc = [_accel(mv, q[:, k], v[:, k], u[:, k]) for k in range(N + 1)]
    g = []
    for k in range(N):
        g += [
            q[:, k + 1] - q[:, k] - h / 2 * (v[:, k] + v[:, k + 1]),
            v[:, k + 1] - v[:, k] - h / 2 * (acc[k] + acc[k + 1]),
        ]
    g += [
        q[:, 0] - mv.column("q0"),
        v[:, 0] - mv.column("v0"),
        q[:, N] - mv.column("qf"),
        v[:, N] - mv.column("vf"),
    ]
    w = ca.vertcat(ca.vec(q), ca.vec(v), ca.vec(u), *([] if T is not None else [tf]))
    if T is None:
        cost = tf
    else:
        cost = ca.sum1(sum(h / 2 * (u[:, k] ** 2 + u[:, k + 1] ** 2) for k in range(N)))
    solver = ca.nlpsol(
        "s",
        "ipopt",
        {"x": w, "f": cost, "g": ca.vertcat(*g)},
        {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10},
    )
    size = n * (N + 1)
    big = 1e6
    # the variables are node-major (every DOF of node 0, then of node 1, ...)
    lbx = np.concatenate([-big * np.ones(2 * size), -np.tile(mv.column("u_max"), N + 1)])
    ubx = -lbx
    if T is None:
        lbx, ubx = np.append(lbx, 1e-3), np.append(ubx, big)
    s = np.linspace(0, 1, N + 1)
    q_line = mv.column("q0")[:, None] + (mv.column("qf") - mv.column("q0"))[:, None] * s
    T_line = T if T is not None else 1.0
    v_line = np.repeat(((mv.column("qf") - mv.column("q0")) / T_line)[:, None], N + 1, axis=1)
    line = np.concatenate([q_line.T.ravel(), v_line.T.ravel(), np.zeros(size)])
    if T is None:
        line = np.append(line, T_line)

    def solve(x0=None):
        res = solver(x0=line if x0 is None else x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        x = np.asarray(res["x"]).ravel()
        T_opt = float(x[-1]) if T is None else T
        u_nodes = x[2 * size : 3 * size].reshape(N + 1, n)
        return float(res["f"]), T_opt, u_nodes, x, bool(solver.stats()["success"])

    return solve


def guess_from(sol: Solution, n_intervals: int) -> np.ndarray:
    """Collocation variables from a learned solution (its samples at the nodes)."""
    _, q, v, u = sol.sample(n_intervals + 1)
    x = np.concatenate([q.ravel(), v.ravel(), u.ravel()])
    return x if sol.objective == "energy" else np.append(x, sol.T_s)


def _casadi_term(text, env):
    """Evaluate a checked term on CasADi symbols (same grammar as pipeline.core.terms)."""
    import ast

    import casadi as ca

    funcs = {"sin": ca.sin, "cos": ca.cos, "abs": ca.fabs, "sign": ca.sign}
    ops = {
        ast.Add: lambda a, b: a + b,
        ast.Sub: lambda a, b: a - b,
        ast.Mult: lambda a, b: a * b,
        ast.Div: lambda a, b: a / b,
        ast.Pow: lambda a, b: a**b,
    }

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return env[node.id]
        if isinstance(node, ast.UnaryOp):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        if isinstance(node, ast.BinOp):
            return ops[type(node.op)](ev(node.left), ev(node.right))
        return funcs[node.func.id](ev(node.args[0]))

    return ev(parse_term(text)._tree)


# -- independent checks ------------------------------------------------------------------


def resimulate_collocation(mv: Movement, T: float, u_nodes: np.ndarray, *, per: int = 16):
    """Final-state error of the collocation's (piecewise-linear) control under RK4."""
    n, N = mv.model.n_dof, u_nodes.shape[0] - 1
    terms = [[(parse_term(t), c) for t, c in dof] for dof in mv.model.f_terms]
    names = mv.model.dofs

    def acc(q, v, u):
        env = {d: q[i] for i, d in enumerate(names)} | {
            f"{d}_dot": v[i] for i, d in enumerate(names)
        }
        f = np.array([sum(c * float(t(env)) for t, c in dof) for dof in terms])
        return mv.model.gains * u - f

    t_nodes = np.linspace(0, T, N + 1)
    fine = np.linspace(0, T, per * N + 1)
    u_fine = np.stack([np.interp(fine, t_nodes, u_nodes[:, i]) for i in range(n)], -1)
    y = np.concatenate([mv.column("q0"), mv.column("v0")])
    h = T / (len(fine) - 1)

    def rate(ys, u):  # the stages read the control (linear in time) at their times
        return np.concatenate([ys[n:], acc(ys[:n], ys[n:], u)])

    for k in range(len(fine) - 1):
        u0, u1 = u_fine[k], u_fine[k + 1]
        y = rk4_step(rate, y, u0, h, clock=(0.5 * (u0 + u1), u1))
    q, v = y[:n], y[n:]
    return float(max(np.max(np.abs(q - mv.column("qf"))), np.max(np.abs(v - mv.column("vf")))))


def refined(sol: Solution) -> tuple[float, float]:
    """``(energy, final-state error)`` of the learned control re-integrated with ``FINE`` x
    the steps (each coupling group with its family's integrator)."""
    mv = sol.movement
    groups = mv.model.coupling_groups()
    energy, err = 0.0, 0.0
    for index in groups:
        idx = list(index)
        model = mv.model if len(groups) == 1 else mv.model.subset(index)
        q0, v0, rows = mv.column("q0")[idx], mv.column("v0")[idx], sol.controls[idx]
        k = len(idx)
        steps = FINE * mv.n_steps
        if rows[0, 0] == KIND_EXTREMAL:
            sim = CostateSimulator(model, q0, v0, rows[:, 1], n_steps=steps)
            final = sim.final(np.concatenate([rows[:, 2], rows[:, 3]])[None], sol.T_s)[0]
            e = final[4 * k : 5 * k].sum()
        else:
            final = Simulator(model, q0, v0, n_steps=steps).final(rows[None], sol.T_s)[0]
            e = final[2 * k : 3 * k].sum()
        energy += e
        miss = np.concatenate(
            [final[:k] - mv.column("qf")[idx], final[k : 2 * k] - mv.column("vf")[idx]]
        )
        err = max(err, float(np.max(np.abs(miss))))
    return energy, err


# -- the run -----------------------------------------------------------------------------


def _median_time(fn, repeats: int, *, cpu: list | None = None):
    """The median wall time of ``repeats`` calls and the last result; the median
    process CPU time appended to ``cpu`` when given (on a shared machine the wall time
    also counts other processes' time slices)."""
    times, cpus, out = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    if cpu is not None:
        cpu.append(statistics.median(cpus))
    return statistics.median(times), out


def _check_gap(sol: Solution, check: Solution) -> tuple[float, float]:
    """``(relative energy difference, largest final-state difference)`` of two solves."""
    ends = [np.concatenate([s.sample(2)[1][-1], s.sample(2)[2][-1]]) for s in (sol, check)]
    return abs(sol.energy / check.energy - 1.0), float(np.max(np.abs(ends[0] - ends[1])))


def energy_table(problems, *, intervals: int, repeats: int) -> list[dict]:
    rows = []
    print(
        f"{'problem':44s} {'family':15s} {'learn ms':>8s} {'ipopt ms':>8s} {'warm ms':>8s} "
        f"{'build ms':>8s} {'÷ warm':>8s} {'cpu ms':>7s} {'warm cpu':>8s} {'sims':>5s} "
        f"{'bsb ms':>7s} {'E bsb':>10s} {'E learner':>10s} {'E fine':>10s} "
        f"{'E colloc':>10s} {'ratio':>7s} {'err':>8s} {'err fine':>8s} {'err coll':>8s}"
    )
    for name, mv, T in problems:
        solve_energy_optimal(mv, T, family="auto")  # compile / warm up
        cpu: list[float] = []
        ml, sol = _median_time(
            lambda mv=mv, T=T: solve_energy_optimal(mv, T, family="auto"), repeats, cpu=cpu
        )
        # the check of the sensitivities: Newton on differenced Jacobians
        check = solve_energy_optimal(mv, T, family="auto", sensitivities=False)
        d_energy, d_final = _check_gap(sol, check)
        e_fine, err_fine = refined(sol)
        mb, bsb = _median_time(lambda mv=mv, T=T: solve_energy_optimal(mv, T), repeats)
        t0 = time.perf_counter()
        colloc = collocation(mv, T, intervals)
        colloc()
        build = time.perf_counter() - t0
        mc, (e_c, _, u_nodes, _, ok) = _median_time(colloc, repeats)
        x_warm = guess_from(sol, intervals)
        mw, (e_w, _, u_w, _, ok_w) = _median_time(lambda x=x_warm, c=colloc: c(x), repeats, cpu=cpu)
        if ok_w and (not ok or e_w < e_c):
            e_c, u_nodes, ok = e_w, u_w, True
        err_c = resimulate_collocation(mv, T, u_nodes)
        row = dict(
            problem=name,
            family=sol.family,
            learn_ms=1e3 * ml,
            bsb_ms=1e3 * mb,
            energy_bsb=bsb.energy,
            ipopt_ms=1e3 * mc,
            warm_ms=1e3 * mw,
            build_ms=1e3 * build,
            energy=sol.energy,
            energy_fine=e_fine,
            energy_colloc=e_c,
            ratio=sol.energy / e_c,
            err=sol.final_state_error,
            err_fine=err_fine,
            err_colloc=err_c,
            ok=ok,
            cpu_ms=1e3 * cpu[0],
            warm_cpu_ms=1e3 * cpu[1],
            sims=sol.evaluations,
            sims_check=check.evaluations,
            d_energy=d_energy,
            d_final=d_final,
        )
        rows.append(row)
        print(
            f"{name:44s} {sol.family:15s} {row['learn_ms']:8.2f} {row['ipopt_ms']:8.1f} "
            f"{row['warm_ms']:8.1f} {row['build_ms']:8.0f} {mw / ml:7.1f}x {row['cpu_ms']:7.2f} "
            f"{row['warm_cpu_ms']:8.1f} {sol.evaluations:5d} {1e3 * mb:7.2f} "
            f"{bsb.energy:10.5g} {sol.energy:10.5g} "
            f"{e_fine:10.5g} {e_c:10.5g} {row['ratio']:7.4f} {sol.final_state_error:8.1e} "
            f"{err_fine:8.1e} {err_c:8.1e}{'' if ok else '  (IPOPT failed)'}",
            flush=True,
        )
    ratios = [r["ratio"] for r in rows]
    worst = max(rows, key=lambda r: r["ratio"])
    print(
        f"energy ratio: median {statistics.median(ratios):.5f}, worst {worst['ratio']:.5f} "
        f"({worst['problem']}); largest final-state error "
        f"{max(r['err'] for r in rows):.1e} (own RK4), {max(r['err_fine'] for r in rows):.1e} "
        f"({FINE}x steps)"
    )
    print(
        "sensitivities vs differenced Jacobians (the check): largest energy difference "
        f"{max(r['d_energy'] for r in rows):.1e} (relative), final states "
        f"{max(r['d_final'] for r in rows):.1e}; simulations {sum(r['sims'] for r in rows)} "
        f"vs {sum(r['sims_check'] for r in rows)} in all"
    )
    return rows


def _min_time_colloc(mv: Movement, sol: Solution, intervals: int) -> tuple[float, bool]:
    """Minimum-time collocation: the lesser ``T`` of the solves from straight lines and
    from the learner's movement (IPOPT may stop in either's local optimum)."""
    colloc = collocation(mv, None, intervals)
    found = [colloc(), colloc(guess_from(sol, intervals))]
    good = [T for _, T, _, _, ok in found if ok]
    return (min(good), True) if good else (found[1][1], False)


def time_table(problems, *, intervals: int, fine_intervals: int, repeats: int) -> None:
    print(
        f"\n{'time-optimal':44s} {'family':9s} {'T learner':>10s} {'T colloc':>10s} "
        f"{'T col fine':>10s} {'diff':>8s} {'diff fine':>9s} {'learn ms':>8s} {'err':>8s} "
        f"{'err fine':>8s}"
    )
    diffs, diffs_fine = [], []
    failed = []
    for name, mv, _ in problems:
        try:
            solve_time_optimal(mv)
        except Infeasible as exc:  # the synchronisation found no T near T_min
            failed.append(name)
            print(f"{name:44s} learner failed: {exc}", flush=True)
            continue
        ml, sol = _median_time(lambda mv=mv: solve_time_optimal(mv), repeats)
        _, err_fine = refined(sol)
        T_c, ok = _min_time_colloc(mv, sol, intervals)
        T_f, ok_f = _min_time_colloc(mv, sol, fine_intervals)
        diff, diff_f = sol.T_s / T_c - 1.0, sol.T_s / T_f - 1.0
        diffs.append(abs(diff))
        diffs_fine.append(abs(diff_f))
        print(
            f"{name:44s} {sol.family:9s} {sol.T_s:10.6f} {T_c:10.6f} {T_f:10.6f} "
            f"{100 * diff:+7.3f}% {100 * diff_f:+8.3f}% {1e3 * ml:8.2f} "
            f"{sol.final_state_error:8.1e} {err_fine:8.1e}"
            f"{'' if ok and ok_f else '  (IPOPT failed)'}",
            flush=True,
        )
    print(
        f"time-optimal T: largest |learner / collocation - 1| = {100 * max(diffs):.3f} % "
        f"({intervals} intervals), {100 * max(diffs_fine):.3f} % ({fine_intervals})"
        + (f"; the learner failed on {len(failed)}" if failed else "")
    )


COLD = """
import time
c0 = time.process_time()
from synth.control.learner import DofGoal, Movement, solve_energy_optimal
from synth.control.model import ReducedModel
c1 = time.process_time()
mv = Movement(ReducedModel.from_terms({"x": "15*cos(x)"}), (DofGoal(-1.5707963, -0.9707963, u_max=40.0),))
solve_energy_optimal(mv, 1.0, family="auto")
print(f"{c1 - c0:.2f} {time.process_time() - c1:.2f}")
"""


def cold_compile() -> None:
    """The first ``auto`` solve of issue 17's pendulum in a fresh process with an empty
    numba cache (``NUMBA_CACHE_DIR`` a new folder): the compile a fresh clone pays once."""
    import os
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(REPO)}
        for label in ("cold (empty cache)", "warm (cached)"):
            t0 = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-P", "-c", COLD], env=env, capture_output=True, text=True
            )
            if out.returncode:
                raise SystemExit(out.stderr.strip().splitlines()[-1])
            imp, first = out.stdout.split()
            print(
                f"{label}: import {imp} s CPU, first auto solve {first} s CPU, "
                f"process {time.perf_counter() - t0:.1f} s wall"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=17)
    parser.add_argument("--pendulums", type=int, default=12)
    parser.add_argument("--chains", type=int, default=3, help="of each of 2 and 3 DOFs")
    parser.add_argument("--intervals", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--fine-intervals", type=int, default=800, help="the minimum-time collocation's check"
    )
    parser.add_argument("--only-time", action="store_true", help="the time-optimal table alone")
    parser.add_argument(
        "--only-energy", action="store_true", help="the energy table alone (no time-optimal)"
    )
    parser.add_argument(
        "--compile", action="store_true", help="the cold compile in a fresh process alone"
    )
    args = parser.parse_args()
    if args.compile:
        cold_compile()
        return
    problems = suite(args.seed, pendulums=args.pendulums, chains=args.chains)
    print(
        f"learner (auto: bang-slope-bang | extremal, RK4 200 steps) vs CasADi/IPOPT "
        f"trapezoidal collocation ({args.intervals} intervals), seed {args.seed}, "
        f"median of {args.repeats}"
    )
    if not args.only_time:
        energy_table(problems, intervals=args.intervals, repeats=args.repeats)
    if args.only_energy:
        return
    chains = [p for p in problems if p[1].model.n_dof <= 3]
    time_table(
        chains,
        intervals=args.intervals,
        fine_intervals=args.fine_intervals,
        repeats=args.repeats,
    )


if __name__ == "__main__":
    main()
