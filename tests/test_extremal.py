"""Extremal test controls and ``control="auto"`` against stored collocation optima."""

import math

import numpy as np
import pytest

from synth.control.costate import CostateSimulator
from synth.control.derivative import jacobian_program
from synth.control.learner import DofGoal, Movement, fixed_time, solve_energy_optimal
from synth.control.model import ReducedModel
from synth.control.spec import SpecError, read_spec

HANG = -math.pi / 2

# Problems of the benchmark suite (benchmarks/learner.py, seed 17), their numbers
# rounded; "optimum" is the CasADi/IPOPT trapezoidal collocation optimum with 800
# intervals of exactly these problems, computed once by
#   PYTHONPATH=. .venv/bin/python -c "import sys; sys.path[:0] = ['benchmarks', 'tests'];
#   import learner, test_extremal as t; [print(k, learner.collocation(*t.problem(k),
#   800)()[0]) for k in t.PROBLEMS]"
# (the trapezoid rule converges from above, so the true optimum lies a little below).
PROBLEMS = {
    "issue-17 pendulum": (
        {"x": [("cos(x)", 15.0)]},
        [(HANG, HANG + 0.6, 40.0)],
        1.0,
        12.213207,
    ),
    "pendulum down 0.57": (
        {"x": [("cos(x)", 26.127), ("x_dot", 0.322)]},
        [(-0.695, -1.263, 41.724)],
        0.442,
        97.597049,
    ),
    "pendulum saturated": (
        {"x": [("cos(x)", 20.284), ("x_dot", 1.473)]},
        [(-0.622, -0.338, 52.594)],
        0.183,
        226.716011,
    ),
    "2-DOF chain": (
        {
            "a": [("cos(a)", 9.804), ("a_dot", 0.920), ("sin(a - b)*b_dot**2", 0.254)],
            "b": [("cos(b)", 8.423), ("b_dot", 0.401), ("sin(b - a)*a_dot**2", 0.101)],
        },
        [(-1.484, -1.075, 18.189), (-1.081, -0.287, 20.957)],
        0.927,
        50.517728,
    ),
    "3-DOF chain": (
        {
            "a": [("cos(a)", 9.175), ("a_dot", 0.479), ("sin(a - b)*b_dot**2", 0.213)],
            "b": [
                ("cos(b)", 6.349),
                ("b_dot", 0.542),
                ("sin(b - a)*a_dot**2", 0.080),
                ("sin(b - c)*c_dot**2", 0.277),
            ],
            "c": [("cos(c)", 10.559), ("c_dot", 0.017), ("sin(c - b)*b_dot**2", 0.128)],
        },
        [(-1.634, -1.103, 21.306), (-1.496, -0.867, 14.328), (-1.277, -1.770, 16.188)],
        0.623,
        30.274694,
    ),
}


def problem(name: str) -> tuple[Movement, float]:
    terms, goals, T, _ = PROBLEMS[name]
    model = ReducedModel.from_terms(terms)
    return Movement(model, tuple(DofGoal(q0, qf, u_max=u) for q0, qf, u in goals)), T


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_auto_near_the_collocation_optimum(name):
    mv, T = problem(name)
    optimum = PROBLEMS[name][3]
    sol = solve_energy_optimal(mv, T, family="auto")
    assert sol.family == "extremal"
    assert sol.final_state_error <= 1e-8
    # within 2 % above the optimum, and not below it by more than the trapezoid's error
    assert 0.999 * optimum <= sol.energy <= 1.02 * optimum
    *_, u = sol.sample(401)
    assert np.all(np.abs(u) <= mv.column("u_max") + 1e-12)


def test_issue_pendulum_uses_gravity_first():
    """Issue 17: bang-slope-bang 20.10, the optimum 12.21 starts negative and rises."""
    mv, T = problem("issue-17 pendulum")
    sol = solve_energy_optimal(mv, T, family="auto")
    assert sol.extra["candidates"]["bang-slope-bang"] == pytest.approx(20.104, abs=1e-3)
    assert sol.energy == pytest.approx(12.213, abs=1e-3)
    *_, u = sol.sample(101)
    assert u[0, 0] < -2.5 and u[:, 0].max() > 5.0


@pytest.mark.parametrize("d, T", [(1.3, 2.0), (-0.7, 0.9)])
def test_extremal_double_integrator_is_the_ramp(d, T):
    mv = Movement(ReducedModel.from_terms({"x": "0"}), (DofGoal(0.0, d, u_max=50.0),))
    sol = solve_energy_optimal(mv, T, family="extremal")
    assert sol.energy == pytest.approx(12 * d**2 / T**3, rel=1e-9)
    assert sol.final_state_error <= 1e-10


def test_extremal_saturates_at_the_bound():
    """The double integrator with |u| <= 2 < 6 d / T^2: the ramp clipped at +-2."""
    mv = Movement(ReducedModel.from_terms({"x": "0"}), (DofGoal(0.0, 1.0, u_max=2.0),))
    ramp = solve_energy_optimal(mv, 1.5, family="bang-slope-bang")
    sol = solve_energy_optimal(mv, 1.5, family="extremal")
    *_, u = sol.sample(2001)
    assert np.max(np.abs(u)) == pytest.approx(2.0, rel=1e-12)
    assert sol.energy == pytest.approx(ramp.energy, rel=1e-6)


def test_decoupled_groups_and_families_per_dof():
    """A double integrator beside the issue's pendulum: auto keeps each group's best."""
    model = ReducedModel.from_terms({"x": "0", "p": "15*cos(p)"})
    goals = (DofGoal(0.0, 1.0, u_max=50.0), DofGoal(HANG, HANG + 0.6, u_max=40.0))
    sol = fixed_time(Movement(model, goals), 1.0, family="auto")
    assert sol.energy == pytest.approx(12.0 + 12.213, abs=2e-3)
    assert sol.final_state_error <= 1e-8
    _, q, _, _ = sol.sample(11)
    assert q[-1] == pytest.approx([1.0, HANG + 0.6], abs=1e-8)


def test_jacobian_is_exact():
    """The symbolic da/dx against central differences of f, on every operator."""
    model = ReducedModel.from_terms(
        {
            "a": [("cos(a)", 5.0), ("sin(a - b)*b_dot**2", 0.2), ("abs(a_dot)*a_dot", 0.3)],
            "b": [("b/(2 + sin(a))", 1.5), ("sign(b_dot)", 0.4), ("(b - a)**3", 0.7)],
        }
    )
    jac = jacobian_program(model.f_terms, model.dofs)
    sim = CostateSimulator(model, np.zeros(2), np.zeros(2), np.full(2, 1e9), n_steps=1)
    q, qd = np.array([0.3, -0.8]), np.array([0.9, -1.1])
    x = np.concatenate([q, qd])
    # da/dx_j by central differences of a = -f
    numeric = np.zeros((2, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = 1e-6
        hi, lo = x + e, x - e
        numeric[:, j] = -(model.f(hi[:2], hi[2:]) - model.f(lo[:2], lo[2:])) / 2e-6
    exact = np.zeros((2, 4))
    from synth.control.integrate import _run

    values = np.concatenate([x, np.zeros(2)])
    stack = np.zeros(64)
    p = jac.program
    for e, (i, j) in enumerate(jac.pairs):
        exact[i, j] = _run.py_func(p.ops, p.args, p.starts[e], p.starts[e + 1], values, stack)
    assert np.allclose(exact, numeric, rtol=1e-7, atol=1e-7)
    assert sim.jacobian.pairs.shape[0] == np.count_nonzero(numeric)


def test_variable_exponent_is_refused(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(
        'control = "extremal"\nT_s = 1.0\n[dof.x]\nq0 = 0\nqf = 1\nu_max = 9\nf = "x**x_dot"\n'
    )
    with pytest.raises(SpecError, match="variable exponent"):
        read_spec(spec)
    spec.write_text('control = "auto"\nT_s = 1.0\n[dof.x]\nq0 = 0\nqf = 1\nu_max = 9\n')
    assert read_spec(spec).control == "auto"
    spec.write_text(
        'objective = "time"\ncontrol = "extremal"\n[dof.x]\nq0 = 0\nqf = 1\nu_max = 9\n'
    )
    with pytest.raises(SpecError, match="objective = 'time'"):
        read_spec(spec)


def test_control_gain_scales_the_energy():
    """q_ddot = g u - f: with g = 2 and half the bound, u is halved and E quartered."""
    model = ReducedModel.from_terms({"x": "15*cos(x)"}, gains={"x": 2.0})
    mv = Movement(model, (DofGoal(HANG, HANG + 0.6, u_max=20.0),))
    one, _ = problem("issue-17 pendulum")
    full = solve_energy_optimal(one, 1.0, family="extremal")
    half = solve_energy_optimal(mv, 1.0, family="extremal")
    assert half.energy == pytest.approx(full.energy / 4, rel=1e-8)
    assert half.final_state_error <= 1e-8


def test_auto_without_term_language_keeps_the_ramp():
    """A Python callable f has no exact derivative: auto falls back to bang-slope-bang."""
    model = ReducedModel(dofs=("x",), f_callable=lambda q, qd: 15 * np.cos(q))
    mv = Movement(model, (DofGoal(HANG, HANG + 0.6, u_max=40.0),), n_steps=60)
    sol = solve_energy_optimal(mv, 1.0, family="auto")
    assert sol.family == "bang-slope-bang"
    assert sol.extra["candidates"]["extremal"] is None
    with pytest.raises(ValueError, match="term language"):
        solve_energy_optimal(mv, 1.0, family="extremal")


@pytest.mark.parametrize("name", ["issue-17 pendulum", "2-DOF chain", "3-DOF chain"])
@pytest.mark.parametrize("family", ["auto", "bang-slope-bang"])
def test_exact_and_differenced_newton_agree(name, family):
    """The check of the sensitivities: the same energies and final states as Newton on
    differenced Jacobians (<= 1e-8), in fewer simulations."""
    mv, T = problem(name)
    exact = solve_energy_optimal(mv, T, family=family)
    differenced = solve_energy_optimal(mv, T, family=family, sensitivities=False)
    assert exact.family == differenced.family
    assert exact.energy == pytest.approx(differenced.energy, rel=1e-8)
    assert exact.final_state_error <= 1e-8 and differenced.final_state_error <= 1e-8
    states = [s.sample(5)[1:3] for s in (exact, differenced)]
    assert np.allclose(np.concatenate(states[0]), np.concatenate(states[1]), atol=1e-8)
    assert exact.evaluations < differenced.evaluations
