"""Forward sensitivities (issue 17): the state of the plain simulation to the bit, the
Jacobian against central differences, and Newton on it the same solutions as on
differenced Jacobians with fewer simulations."""

import math

import numpy as np
import pytest

from synth.control.costate import CostateSimulator, final_jac
from synth.control.derivative import hessian_program, jacobian_program
from synth.control.integrate import KIND_SLOPE, _run
from synth.control.learner import DofGoal, Movement, solve_energy_optimal
from synth.control.model import ReducedModel
from synth.control.sensitivity import ramp_final
from synth.control.simulate import Simulator

HANG = -math.pi / 2
CHAIN = {
    "a": [("cos(a)", 9.8), ("a_dot", 0.9), ("sin(a - b)*b_dot**2", 0.25)],
    "b": [("cos(b)", 8.4), ("b_dot", 0.4), ("sin(b - a)*a_dot**2", 0.1)],
}
# the Hessian's check: every operator (abs, sign, a quotient, a power) away from a kink
OPERATORS = {
    "a": [("cos(a)", 5.0), ("sin(a - b)*b_dot**2", 0.2), ("abs(a_dot)*a_dot", 0.3)],
    "b": [("b/(2 + sin(a))", 1.5), ("sign(b_dot)", 0.4), ("(b - a)**3", 0.7)],
}


def _code(jp):
    return jp.program.ops, jp.program.args, jp.program.starts, jp.pairs


def _central(fn, p, step=1e-6):
    cols = []
    for b in range(p.size):
        e = np.zeros(p.size)
        e[b] = step
        cols.append((fn(p + e) - fn(p - e)) / (2 * step))
    return np.stack(cols, axis=1)


def test_ramp_sensitivities():
    """Ramps clipped at their bounds on a coupled chain: d[q(T), q_dot(T)]/d(u(0), u(T))."""
    model = ReducedModel.from_terms(CHAIN)
    q0, v0, T = np.array([-1.4, -1.1]), np.array([0.3, -0.2]), 0.9
    u_max = np.array([14.0, 12.0])
    sim = Simulator(model, q0, v0)
    ops, args, starts, gain = sim._args
    system = (ops, args, starts, *_code(jacobian_program(model.f_terms, model.dofs)), gain)

    def rows(p):
        r = np.zeros((2, 5))
        r[:, 0], r[:, 1] = KIND_SLOPE, u_max
        r[:, 2] = (p[1::2] - p[::2]) / T
        r[:, 3] = p[::2]
        return r

    p = np.array([-20.0, 25.0, 18.0, -4.0])  # both ramps clipped at one end
    final, jac = ramp_final(system, q0, v0, rows(p), T, 200)
    assert np.array_equal(final, sim.final(rows(p)[None], np.array([T]))[0])
    numeric = _central(lambda x: sim.final(rows(x)[None], np.array([T]))[0, :4], p)
    assert np.allclose(jac, numeric, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("bound, tol", [(1e3, 1e-6), (9.0, 1e-3)])
def test_costate_sensitivities(bound, tol):
    """Extremal controls on a coupled chain: d[q(T), q_dot(T)]/dlam(0) with the second
    derivatives of f, against central differences of the plain simulation (tol: of the
    largest entry). Inside the bounds they agree to the differences' error; where the
    controls saturate, the step is split at the kink interpolated linearly, so the
    discrete map's derivative differs from the flow's by O(h) (here 4e-4 of it)."""
    model = ReducedModel.from_terms(CHAIN)
    q0, v0, T = np.array([-1.4, -1.1]), np.array([0.3, -0.2]), 0.9
    u_max = np.array([1.0, 7.0 / 9.0]) * bound
    sim = CostateSimulator(model, q0, v0, u_max)
    hess = _code(hessian_program(model.f_terms, model.dofs))
    lam = np.array([-30.0, 12.0, -16.0, 9.0])
    final, jac = final_jac(tuple(sim._args[:8]), hess, u_max, q0, v0, lam, T, 200)
    assert np.array_equal(final, sim.final(lam[None], T)[0])
    numeric = _central(lambda x: sim.final(x[None], T)[0, :4], lam)
    saturates = np.max(np.abs(sim.controls(sim.nodes(lam, T)))) == pytest.approx(bound)
    assert saturates == (bound < 100)
    assert np.max(np.abs(jac - numeric)) <= tol * np.max(np.abs(numeric))


def test_hessian_is_exact():
    """d^2 a/dx_j dx_l against central differences of the Jacobian program."""
    model = ReducedModel.from_terms(OPERATORS)
    jp, hp = jacobian_program(model.f_terms, model.dofs), hessian_program(model.f_terms, model.dofs)
    x = np.array([0.3, -0.8, 0.9, -1.1, 0.0, 0.0])
    stack = np.zeros(64)

    def entries(program, y):
        p = program.program
        return np.array(
            [
                _run.py_func(p.ops, p.args, p.starts[e], p.starts[e + 1], y, stack)
                for e in range(len(p.starts) - 1)
            ]
        )

    second = entries(hp, x)
    for h, (e, col) in enumerate(hp.pairs):
        step = np.zeros(6)
        step[col] = 1e-6
        numeric = (entries(jp, x + step)[e] - entries(jp, x - step)[e]) / 2e-6
        assert second[h] == pytest.approx(numeric, rel=1e-6, abs=1e-8)


def test_term_without_second_derivative_falls_back_to_differences():
    """A variable exponent has no derivative in the language: bang-slope-bang is still
    learned (differenced Jacobians)."""
    model = ReducedModel.from_terms({"x": [("cos(x)", 15.0), ("abs(x)**x_dot", 0.1)]})
    mv = Movement(model, (DofGoal(HANG, HANG + 0.6, u_max=40.0),))
    sol = solve_energy_optimal(mv, 1.0)
    assert sol.final_state_error <= 1e-8
