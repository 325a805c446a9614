"""Learning control vs direct collocation (CasADi + IPOPT), the same problems, same run.

Energy-optimal point-to-point movements (``sum int u^2 dt`` at a prescribed time,
``|u| <= u_max``): a double integrator, a gravity pendulum, a coupled 3-DOF chain, and
a 7-DOF swing phase (trunk, both legs) with Winter's anthropometric gravity terms and
boundary states taken from the walk_clean sample's right swing. The learner uses
bang-slope-bang test controls; the baseline is trapezoidal collocation with 50
intervals solved by IPOPT: "colloc ms" times the solve alone (NLP built once, warm),
"colloc+build ms" building the NLP for the movement and solving it once.

Prints per problem: median solve times, both energies and their ratio, the final-state
errors (the collocation's control re-simulated with the same RK4 integrator).

    .venv/bin/python benchmarks/learner.py [--repeats 9]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from pipeline.motion_io import read_motion
from pipeline.skeleton import SEGMENTS
from synth.anthropometry import gravity_terms
from synth.learner import DofGoal, Movement, solve_energy_optimal
from synth.model import ReducedModel

REPO = Path(__file__).resolve().parents[1]
HANG = -math.pi / 2


def problems() -> dict[str, tuple[Movement, float]]:
    chain = ReducedModel.from_terms(
        {
            "a": [("cos(a)", 5.0), ("sin(a - b)*b_dot**2", 0.2), ("a_dot", 0.1)],
            "b": [("cos(b)", 4.0), ("sin(b - a)*a_dot**2", 0.2), ("sin(b - c)*c_dot**2", 0.1)],
            "c": [("cos(c)", 3.0), ("sin(c - b)*b_dot**2", 0.1)],
        }
    )
    out = {
        "double integrator": (
            Movement(ReducedModel.from_terms({"x": "0"}), (DofGoal(0.0, 1.0, u_max=4.0),)),
            1.5,
        ),
        "gravity pendulum": (
            Movement(
                ReducedModel.from_terms(
                    {"thigh_r": [("cos(thigh_r)", 9.81), ("thigh_r_dot", 0.3)]}
                ),
                (DofGoal(HANG, HANG + 0.8, u_max=40.0),),
            ),
            0.8,
        ),
        "coupled 3-DOF chain": (
            Movement(
                chain,
                tuple(
                    DofGoal(HANG + a, HANG + b, u_max=40.0)
                    for a, b in ((0.0, 0.5), (0.1, -0.4), (-0.2, 0.3))
                ),
            ),
            0.6,
        ),
    }
    out["7-DOF swing (anthropometric gravity)"] = swing_problem()
    return out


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


def collocation(mv: Movement, T: float, n_intervals: int = 50):
    """Trapezoidal collocation NLP; returns ``solve() -> (energy, u_nodes (N+1, n))``."""
    import casadi as ca

    n = mv.model.n_dof
    N = n_intervals
    h = T / N
    q = ca.SX.sym("q", n, N + 1)
    v = ca.SX.sym("v", n, N + 1)
    u = ca.SX.sym("u", n, N + 1)

    def accel(qk, vk, uk):
        env = {}
        for i, d in enumerate(mv.model.dofs):
            env[d], env[f"{d}_dot"] = qk[i], vk[i]
        rows = []
        for i, terms in enumerate(mv.model.f_terms):
            f = 0
            for text, coef in terms:
                f += coef * _casadi_term(text, env)
            rows.append(mv.model.gains[i] * uk[i] - f)
        return ca.vertcat(*rows)

    g = []
    for k in range(N):
        ak, ak1 = accel(q[:, k], v[:, k], u[:, k]), accel(q[:, k + 1], v[:, k + 1], u[:, k + 1])
        g += [
            q[:, k + 1] - q[:, k] - h / 2 * (v[:, k] + v[:, k + 1]),
            v[:, k + 1] - v[:, k] - h / 2 * (ak + ak1),
        ]
    g += [
        q[:, 0] - mv.column("q0"),
        v[:, 0] - mv.column("v0"),
        q[:, N] - mv.column("qf"),
        v[:, N] - mv.column("vf"),
    ]
    w = ca.vertcat(ca.vec(q), ca.vec(v), ca.vec(u))
    energy = sum(h / 2 * (u[:, k] ** 2 + u[:, k + 1] ** 2) for k in range(N))
    energy = ca.sum1(energy)
    solver = ca.nlpsol(
        "s",
        "ipopt",
        {"x": w, "f": energy, "g": ca.vertcat(*g)},
        {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes"},
    )
    size = n * (N + 1)
    big = 1e6
    lbx = np.concatenate([-big * np.ones(2 * size), -np.repeat(mv.column("u_max"), N + 1)])
    ubx = -lbx
    ubx[: 2 * size] = big
    # initial guess: straight lines
    s = np.linspace(0, 1, N + 1)
    q_init = mv.column("q0")[:, None] + (mv.column("qf") - mv.column("q0"))[:, None] * s
    v_init = np.repeat(((mv.column("qf") - mv.column("q0")) / T)[:, None], N + 1, axis=1)
    x0 = np.concatenate([q_init.T.ravel(), v_init.T.ravel(), np.zeros(size)])
    ng = int(ca.vertcat(*g).shape[0])

    def solve():
        res = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.zeros(ng))
        x = np.asarray(res["x"]).ravel()
        u_nodes = x[2 * size :].reshape(N + 1, n)
        return float(res["f"]), u_nodes, solver.stats()["success"]

    return solve


def _casadi_term(text, env):
    """Evaluate a checked term on CasADi symbols (same grammar as pipeline.terms)."""
    import ast

    import casadi as ca

    from pipeline.terms import parse_term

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


def resimulate_collocation(mv: Movement, T: float, u_nodes: np.ndarray) -> float:
    """Final-state error of the collocation's (piecewise-linear) control under RK4."""
    n = mv.model.n_dof
    N = u_nodes.shape[0] - 1
    t_nodes = np.linspace(0, T, N + 1)
    # piecewise-linear u as a fine piecewise-constant sequence: 20 steps per interval
    fine = np.linspace(0, T, 20 * N + 1)
    u_fine = np.stack([np.interp(fine, t_nodes, u_nodes[:, i]) for i in range(n)], -1)
    q, v = mv.column("q0"), mv.column("v0")
    h = T / (len(fine) - 1)
    for k in range(len(fine) - 1):

        def acc(qq, vv, uu):
            return mv.model.gains * uu - mv.model.f(qq, vv)

        u0, u1 = u_fine[k], u_fine[k + 1]
        um = 0.5 * (u0 + u1)
        k1q, k1v = v, acc(q, v, u0)
        k2q, k2v = v + 0.5 * h * k1v, acc(q + 0.5 * h * k1q, v + 0.5 * h * k1v, um)
        k3q, k3v = v + 0.5 * h * k2v, acc(q + 0.5 * h * k2q, v + 0.5 * h * k2v, um)
        k4q, k4v = v + h * k3v, acc(q + h * k3q, v + h * k3v, u1)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return float(max(np.max(np.abs(q - mv.column("qf"))), np.max(np.abs(v - mv.column("vf")))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    print(
        "learner (bang-slope-bang, RK4 200 steps) vs CasADi/IPOPT trapezoidal collocation "
        f"(50 intervals), median of {args.repeats}"
    )
    header = (
        f"{'problem':38s} {'learner ms':>10s} {'colloc ms':>10s} {'speed-up':>9s} "
        f"{'colloc+build ms':>15s} {'E learner':>11s} {'E colloc':>11s} {'ratio':>7s} "
        f"{'err learner':>12s} {'err colloc':>11s}"
    )
    print(header)
    for name, (mv, T) in problems().items():
        solve_energy_optimal(mv, T)  # compile / warm up
        times, sol = [], None
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            sol = solve_energy_optimal(mv, T)
            times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        colloc = collocation(mv, T)
        colloc()  # also the warm-up
        build_and_solve = time.perf_counter() - t0
        c_times, c_res = [], None
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            c_res = colloc()
            c_times.append(time.perf_counter() - t0)
        e_c, u_nodes, ok = c_res
        err_c = resimulate_collocation(mv, T, u_nodes)
        ml, mc = statistics.median(times), statistics.median(c_times)
        print(
            f"{name:38s} {1e3 * ml:10.2f} {1e3 * mc:10.1f} {mc / ml:8.1f}x "
            f"{1e3 * build_and_solve:15.1f} {sol.energy:11.5g} {e_c:11.5g} {sol.energy / e_c:7.4f} "
            f"{sol.final_state_error:12.1e} {err_c:11.1e}{'' if ok else '  (IPOPT failed)'}"
        )


if __name__ == "__main__":
    main()
