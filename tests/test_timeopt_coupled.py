"""Time-optimal coupled chains against stored minimum-time collocation optima."""

import math

import numpy as np
import pytest

from synth.control.costate import CostateSimulator
from synth.control.learner import DofGoal, Movement, solve_time_optimal
from synth.control.model import ReducedModel

HANG = -math.pi / 2

# The benchmark suite's "2-DOF chain 2.64Tmin" (benchmarks/learner.py, seed 17), exactly.
# Its synchronised per-DOF bang-bang was 0.898 % above the minimum time. "colloc" is the
# CasADi/IPOPT trapezoidal minimum-time collocation, the lesser T of the solves from
# straight lines and from the learner's movement (benchmarks/learner.py
# _min_time_colloc), with 200 and 800 intervals: 0.346528 and 0.347422 s.
CHAIN2 = ReducedModel.from_terms(
    {
        "a": [
            ("cos(a)", 14.226091778046474),
            ("a_dot", 0.66174286811259),
            ("sin(a - b)*b_dot**2", 0.26856732890670887),
        ],
        "b": [
            ("cos(b)", 8.019910585440112),
            ("b_dot", 0.15612833255961667),
            ("sin(b - a)*a_dot**2", 0.24561509726322017),
        ],
    }
)
GOALS2 = (
    DofGoal(-1.3917216415923785, -0.6371708505404103, u_max=30.18988378669101),
    DofGoal(-1.3287255525482942, -2.0166179463621496, u_max=20.159396569748694),
)
COLLOC2_S = {200: 0.346528, 800: 0.347422}


@pytest.fixture(scope="module")
def chain2():
    return solve_time_optimal(Movement(CHAIN2, GOALS2))


def test_chain_reaches_the_collocation_minimum_time(chain2):
    for T_colloc in COLLOC2_S.values():
        assert abs(chain2.T_s / T_colloc - 1) <= 5e-3
    assert chain2.family == "extremal" and chain2.objective == "time"
    assert chain2.final_state_error <= 1e-8
    # below the per-DOF bang-bang times' synchronisation (0.349768 s before)
    assert chain2.T_s < 0.3490


def test_chain_optimum_switches_twice_on_one_dof(chain2):
    """Bang-bang on both DOFs, the first switching twice (more than a pulse can)."""
    _, _, _, u = chain2.sample(2001)
    u_max = np.array([g.u_max for g in GOALS2])
    saturated = np.mean(np.abs(u) >= 0.999 * u_max, axis=0)
    assert np.all(saturated >= 0.95)
    switches = [int(np.sum(np.diff(np.sign(u[:, k])) != 0)) for k in range(2)]
    assert switches == [2, 1]


def test_chain_optimum_survives_finer_integration(chain2):
    """The learned costates re-integrated with 8 x the steps still reach the goals."""
    rows = chain2.controls
    sim = CostateSimulator(CHAIN2, [g.q0 for g in GOALS2], [0.0, 0.0], rows[:, 1], n_steps=1600)
    final = sim.final(np.concatenate([rows[:, 2], rows[:, 3]])[None], chain2.T_s)[0]
    target = [g.qf for g in GOALS2] + [0.0, 0.0]
    assert np.max(np.abs(final[:4] - target)) <= 1e-5


def test_uncoupled_slow_dof_sets_the_time(chain2):
    """A DOF linked to no other is its own group: when it is the slowest, T is its
    bang-bang time and the chain is synchronised to it."""
    terms = {**{k: list(v) for k, v in zip("ab", CHAIN2.f_terms, strict=True)}}
    terms["c"] = [("cos(c)", 3.0)]
    model = ReducedModel.from_terms(terms)
    slow = DofGoal(HANG, HANG + 2.0, u_max=6.0)
    mv = Movement(model, (*GOALS2, slow))
    alone = solve_time_optimal(Movement(ReducedModel.from_terms({"c": "3*cos(c)"}), (slow,)))
    sol = solve_time_optimal(mv)
    assert alone.T_s > chain2.T_s
    assert sol.T_s == pytest.approx(alone.T_s, rel=1e-9)
    assert sol.final_state_error <= 1e-8
    assert sol.extra["families"]["c"] == "bang-bang"
