"""Learning control against analytic optima and known models."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from synth.control.learner import (
    DofGoal,
    Infeasible,
    Movement,
    solve_energy_optimal,
    solve_time_optimal,
)
from synth.control.model import ReducedModel, model_from_json

from .conftest import SAMPLES

DOUBLE = ReducedModel.from_terms({"x": "0"})
PENDULUM = ReducedModel.from_terms({"thigh_r": [("cos(thigh_r)", 9.81), ("thigh_r_dot", 0.3)]})
CHAIN = ReducedModel.from_terms(
    {
        "a": [("cos(a)", 5.0), ("sin(a - b)*b_dot**2", 0.2), ("a_dot", 0.1)],
        "b": [("cos(b)", 4.0), ("sin(b - a)*a_dot**2", 0.2), ("sin(b - c)*c_dot**2", 0.1)],
        "c": [("cos(c)", 3.0), ("sin(c - b)*b_dot**2", 0.1)],
    }
)
HANG = -math.pi / 2


def double(d, u_max=2.0, **kw):
    return Movement(DOUBLE, (DofGoal(0.0, d, u_max=u_max, **kw),))


@pytest.mark.parametrize("d, u_max", [(1.3, 2.0), (0.2, 7.5), (-2.4, 1.1)])
def test_double_integrator_time_optimal(d, u_max):
    sol = solve_time_optimal(double(d, u_max))
    assert sol.T_s == pytest.approx(2 * math.sqrt(abs(d) / u_max), rel=1e-6)
    assert sol.final_state_error <= 1e-6
    assert abs(sol.controls[0, 1]) == pytest.approx(u_max)  # maximal magnitude


@pytest.mark.parametrize("d, T", [(1.3, 2.0), (-0.7, 0.9)])
def test_double_integrator_energy_optimum(d, T):
    mv = double(d, u_max=50.0)
    slope = solve_energy_optimal(mv, T, family="bang-slope-bang")
    assert slope.energy == pytest.approx(12 * d**2 / T**3, rel=0.01)
    pause = solve_energy_optimal(mv, T, family="bang-pause-bang")
    assert pause.energy == pytest.approx(13.5 * d**2 / T**3, rel=0.01)
    assert pause.extra["pause_ratio"] == pytest.approx(1 / 3, abs=0.01)
    bang = solve_energy_optimal(mv, T, family="bang-bang")
    assert bang.energy == pytest.approx(16 * d**2 / T**3, rel=1e-6)
    for sol in (slope, pause, bang):
        assert sol.final_state_error <= 1e-6


def test_saturated_ramp_when_the_bound_binds():
    """With |u| <= U below 6 d / T^2 the optimum is the ramp clipped at +-U."""
    d, T, U = 1.0, 1.5, 2.0  # unclipped ramp would need 6 d / T^2 = 2.67
    sol = solve_energy_optimal(double(d, U), T, family="bang-slope-bang")
    *_, u = sol.sample(2001)
    assert np.max(np.abs(u)) == pytest.approx(U, rel=1e-9)
    assert sol.final_state_error <= 1e-6
    # analytic: clipped at U for t < t1, ramp through T/2, energy below the pulse family
    assert sol.energy < solve_energy_optimal(double(d, U), T, family="bang-pause-bang").energy


def test_general_boundary_velocities_match_the_linear_optimum():
    d, v0, vf, T = 0.8, 0.5, -0.3, 1.2
    mv = Movement(DOUBLE, (DofGoal(0.0, d, v0=v0, vf=vf, u_max=50.0),))
    sol = solve_energy_optimal(mv, T, family="bang-slope-bang")
    # u = a + b t solving v(T) - v0 = aT + bT^2/2, q(T) - v0 T = aT^2/2 + bT^3/6
    a, b = np.linalg.solve([[T, T**2 / 2], [T**2 / 2, T**3 / 6]], [vf - v0, d - v0 * T])
    energy = a**2 * T + a * b * T**2 + b**2 * T**3 / 3
    assert sol.energy == pytest.approx(energy, rel=1e-6)
    assert sol.final_state_error <= 1e-6


def test_gravity_pendulum_reaches_its_target():
    mv = Movement(PENDULUM, (DofGoal(HANG, HANG + 0.8, u_max=15.0),))
    fastest = solve_time_optimal(mv)
    assert fastest.final_state_error <= 1e-6
    # an independent check: scipy's adaptive integrator under the learned bang-bang
    switch = fastest.controls[0, 3]
    u = fastest.controls[0, 1]
    y = np.array([HANG, 0.0])
    for t0, t1, level in ((0.0, switch, u), (switch, fastest.T_s, -u)):
        y = solve_ivp(
            lambda t, s, lv=level: [s[1], lv - 9.81 * np.cos(s[0]) - 0.3 * s[1]],
            (t0, t1),
            y,
            rtol=1e-12,
            atol=1e-12,
        ).y[:, -1]
    assert np.allclose(y, [HANG + 0.8, 0.0], atol=1e-6)
    for family in ("bang-slope-bang", "bang-pause-bang", "bang-bang"):
        sol = solve_energy_optimal(mv, 1.4 * fastest.T_s, family=family)
        assert sol.final_state_error <= 1e-6
    with pytest.raises(Infeasible, match="thigh_r"):
        solve_energy_optimal(mv, 0.9 * fastest.T_s)


def test_python_callable_model_agrees_with_terms():
    def f(q, qd):
        return 9.81 * np.cos(q) + 0.3 * qd

    model = ReducedModel(dofs=("thigh_r",), f_callable=f)
    mv_terms = Movement(PENDULUM, (DofGoal(HANG, HANG + 0.5, u_max=15.0),), n_steps=60)
    mv_call = Movement(model, (DofGoal(HANG, HANG + 0.5, u_max=15.0),), n_steps=60)
    a = solve_energy_optimal(mv_terms, 0.6)
    b = solve_energy_optimal(mv_call, 0.6)
    assert b.final_state_error <= 1e-6
    assert b.energy == pytest.approx(a.energy, rel=1e-9)
    assert np.allclose(a.controls, b.controls, rtol=1e-7, atol=1e-9)


def test_coupled_chain_synchronised():
    goals = tuple(
        DofGoal(HANG + a0, HANG + a1, u_max=20.0)
        for a0, a1 in ((0.0, 0.5), (0.1, -0.4), (-0.2, 0.3))
    )
    mv = Movement(CHAIN, goals)
    fastest = solve_time_optimal(mv)
    assert fastest.final_state_error <= 1e-6
    # the joint minimum time: trapezoidal collocation (CasADi/IPOPT, benchmarks/learner.py
    # _min_time_colloc) gives 0.311070 s with 200 intervals, 0.311064 s with 800
    assert fastest.T_s == pytest.approx(0.311064, rel=5e-3)
    for family in ("bang-slope-bang", "bang-pause-bang"):
        sol = solve_energy_optimal(mv, 1.3 * fastest.T_s, family=family)
        assert sol.final_state_error <= 1e-6
        assert sol.T_s == pytest.approx(1.3 * fastest.T_s)


def test_unreachable_target_names_the_dof_and_range():
    weak = Movement(
        ReducedModel.from_terms({"thigh_r": [("cos(thigh_r)", 9.81)]}),
        (DofGoal(HANG, 0.3, u_max=5.0),),
    )
    with pytest.raises(Infeasible, match="thigh_r") as info:
        solve_time_optimal(weak)
    lo, hi = info.value.reachable
    assert lo <= HANG + 1e-9 and hi < 0.3


def test_slope_bound():
    mv = Movement(DOUBLE, (DofGoal(0.0, 1.0, u_max=50.0, du_max=1.0),))
    with pytest.raises(Infeasible, match="du/dt"):
        solve_energy_optimal(mv, 1.0)  # the ramp needs |du/dt| = 12


def test_identified_model_json_loads(tmp_path):
    model = model_from_json(SAMPLES / "swing_known_model.json")
    assert model.dofs == ("thigh_r", "shank_r")
    assert np.allclose(model.gains, 1.0)
    q = np.array([-1.2, -1.9])
    qd = np.array([0.4, -0.7])
    expected = np.array(
        [
            9.0 * np.cos(q[0]) + 1.2 * qd[0] + 0.35 * np.sin(q[0] - q[1]) * qd[1] ** 2,
            16.0 * np.cos(q[1]) + 0.9 * qd[1],
        ]
    )
    assert np.allclose(model.f(q, qd), expected)
    goals = (DofGoal(HANG, HANG + 0.4, u_max=30.0), DofGoal(HANG, HANG - 0.3, u_max=30.0))
    sol = solve_energy_optimal(Movement(model, goals), 0.8)
    assert sol.final_state_error <= 1e-6


@settings(max_examples=25, deadline=None)
@given(
    d=st.floats(-2.0, 2.0).filter(lambda x: abs(x) > 1e-3),
    u_max=st.floats(0.5, 20.0),
    stretch=st.floats(1.05, 3.0),
    family=st.sampled_from(["bang-slope-bang", "bang-bang"]),
)
def test_every_reachable_target_converges(d, u_max, stretch, family):
    mv = Movement(PENDULUM, (DofGoal(HANG, HANG + d / 4, u_max=u_max + 12.0),), n_steps=80)
    T_min = solve_time_optimal(mv).T_s
    sol = solve_energy_optimal(mv, stretch * T_min, family=family)
    assert sol.final_state_error <= 1e-6


@settings(max_examples=25, deadline=None)
@given(
    d=st.floats(-2.0, 2.0).filter(lambda x: abs(x) > 1e-2),
    u_max=st.floats(0.5, 20.0),
    shrink=st.floats(0.3, 0.95),
)
def test_every_unreachable_target_raises(d, u_max, shrink):
    mv = double(d, u_max)
    with pytest.raises(Infeasible, match="DOF x"):
        solve_energy_optimal(mv, shrink * 2 * math.sqrt(abs(d) / u_max), family="bang-bang")


def test_anthropometric_gravity_and_the_7dof_swing():
    from pipeline.core.skeleton import SEGMENTS
    from pipeline.formats.motion_io import read_motion
    from synth.control.anthropometry import gravity_coefficient, gravity_terms

    # thigh of 0.46 m: COM 0.433 L, gyration 0.323 L about the COM (Winter)
    lc, rg = 0.433 * 0.46, 0.323 * 0.46
    assert gravity_coefficient("thigh", 0.46) == pytest.approx(9.81 * lc / (lc**2 + rg**2))
    motion = read_motion(SAMPLES / "walk_clean_motion.csv")
    model = ReducedModel.from_terms(gravity_terms(dict(motion.skeleton.segment_lengths_m)))
    assert model.coupling_groups() == [(i,) for i in range(7)]  # gravity alone: decoupled
    t0, t1 = motion.events["toe_off_r"][0], motion.events["heel_strike_r"][0]
    if t1 < t0:
        t1 = motion.events["heel_strike_r"][1]
    i0, i1 = (int(np.argmin(np.abs(motion.time_s - t))) for t in (t0, t1))
    vel = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    goals = tuple(
        DofGoal(
            float(motion.angles_rad[i0, k]),
            float(motion.angles_rad[i1, k]),
            v0=float(vel[i0, k]),
            vf=float(vel[i1, k]),
            u_max=300.0,
        )
        for k in range(len(SEGMENTS))
    )
    sol = solve_energy_optimal(Movement(model, goals), motion.time_s[i1] - motion.time_s[i0])
    assert sol.final_state_error <= 1e-6
    assert np.all(np.abs(sol.sample(101)[3]) <= 300.0 + 1e-9)
