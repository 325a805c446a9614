"""The clearance edit's parts: the scale search, the two-sided QP, the kept operators,
movements and infeasible limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline import read_motion
from synth.control.primitives import primitive_movements
from synth.edit.clearance_qp import SCALE_TOL, UNBOUNDED, MinNormQP, least_scale, min_norm_qp
from synth.edit.displacement import PulseShape, displacement_operator

SCUFF = Path(__file__).resolve().parents[1] / "sample_videos" / "walk_scuff_motion.csv"


def _counted(f):
    calls = []

    def g(s):
        calls.append(s)
        return f(s)

    return g, calls


@pytest.mark.parametrize("seed", range(5))
def test_least_scale_finds_the_first_scale_where_every_frame_clears(seed):
    rng = np.random.default_rng(seed)
    roots = rng.uniform(0.2, 1.8, 30)
    slopes = rng.uniform(0.005, 0.05, 30)
    curve = rng.uniform(-0.001, 0.001, 30)  # each frame's margin still rising

    def margins(s):  # per frame rising through its root, slightly curved
        d = s - roots
        return slopes * d + curve * d * np.abs(d)

    g, calls = _counted(margins)
    s = least_scale(g)
    # the true answer: every frame past its root (each frame's margin is monotone here)
    assert roots.max() <= s <= roots.max() + SCALE_TOL
    assert margins(s).min() >= 0
    assert len(calls) <= 12  # bisection to 1e-6 from the bracket takes 20 and more


def test_least_scale_with_a_kink_and_a_flat_top_converges_fast():
    # the lowest frame changes: a steep frame under a frame that stays just above 0
    def margins(s):
        return np.array([0.03 * (s - 0.9283), 1.3e-8 + 1e-9 * s])

    g, calls = _counted(margins)
    s = least_scale(g)
    assert 0.9283 <= s <= 0.9283 + SCALE_TOL
    assert len(calls) <= 8


def test_least_scale_refuses_a_lift_that_falls_short():
    assert least_scale(lambda s: np.array([0.01 * s - 0.05])) is None  # root at 5 > 2


@pytest.mark.parametrize("seed", range(4))
def test_two_sided_qp_equals_the_one_sided_rows(seed):
    rng = np.random.default_rng(seed)
    nx, m = 12, 40
    a = rng.normal(size=(30, nx))
    hess = a.T @ a
    rows = rng.normal(size=(m, nx))
    lower = np.where(rng.random(m) < 0.5, -UNBOUNDED, rng.uniform(-2.0, 0.3, m))
    upper = np.where(rng.random(m) < 0.3, UNBOUNDED, np.maximum(lower, 0) + rng.uniform(0.1, 2, m))
    x2, ok2 = MinNormQP(hess, rows).solve(lower, upper)
    finite_lo, finite_hi = lower > -UNBOUNDED, upper < UNBOUNDED
    stacked = np.vstack([rows[finite_hi], -rows[finite_lo]])
    x1, ok1 = min_norm_qp(hess, stacked, np.r_[upper[finite_hi], -lower[finite_lo]])
    assert ok1 == ok2
    if ok1:
        np.testing.assert_allclose(x2, x1, atol=1e-7)
        assert np.all(rows @ x2 >= lower - 1e-6) and np.all(rows @ x2 <= upper + 1e-6)
    # a bound made infeasible (a row's lower above its upper) is refused
    bad_lo = lower.copy()
    bad_lo[0], upper_bad = 1.0, upper.copy()
    upper_bad[0] = 0.5
    assert not MinNormQP(hess, rows).solve(bad_lo, upper_bad)[1]


def test_operators_are_kept_read_only_and_equal_to_a_fresh_build():
    from synth.edit.displacement import _build_operator

    t = np.arange(200) / 60.0
    knots = np.array([5, 30, 61, 90, 150])
    op = displacement_operator(t, knots, shape=PulseShape())
    assert displacement_operator(t.copy(), knots.copy(), shape=PulseShape()) is op
    assert displacement_operator(t, knots, shape=PulseShape(3, 0.5)) is not op
    fresh = _build_operator(t, knots, PulseShape())
    for name in ("dq", "dv", "du", "amplitudes", "ramp_s"):
        np.testing.assert_array_equal(getattr(op, name), getattr(fresh, name))
        with pytest.raises(ValueError):
            getattr(op, name)[0] = 1.0


def test_primitive_movements_kept_per_motion_content():
    motion = read_motion(SCUFF)
    first = primitive_movements(motion)
    again = primitive_movements(motion.with_(angles_rad=motion.angles_rad.copy()))
    assert again == first and again is not first
    again["thigh_l"].clear()  # the caller's own lists
    assert primitive_movements(motion)["thigh_l"] == first["thigh_l"]
    moved = motion.angles_rad.copy()
    moved[:, 1] += 0.05 * np.sin(np.linspace(0, 20, motion.n_frames))
    other = primitive_movements(motion.with_(angles_rad=moved))
    assert other["thigh_l"] != first["thigh_l"]


def test_a_limit_no_looser_than_an_infeasible_one_is_refused_without_a_solve(monkeypatch):
    from pipeline.core.phases import contact_points, runs, swing_side
    from synth.edit.bounds import edit_bounds
    from synth.edit.clearance_geometry import lowest_frame
    from synth.edit.clearance_swing import Swing

    motion = read_motion(SCUFF)
    movements = primitive_movements(motion)
    phase_runs, side_of = runs(np.asarray(motion.phase)), swing_side(motion)
    r = next(
        i
        for i, (lab, a, _) in enumerate(phase_runs)
        if lab == "SS" and i > 0 and side_of[a] in "lr"
    )
    side = str(side_of[phase_runs[r][1]])
    points = contact_points(motion.points(), motion.contact, ground_m=motion.ground_height_m)
    swing = Swing.of(
        motion,
        motion.angles_rad,
        phase_runs,
        r,
        np.isfinite(points[side][:, 0]),
        side=side,
        step=0,
        lift_s=(1 / 30, 1 / 30),
        keep_clip_ends=False,
        shape=PulseShape(),
    )
    frames = swing.frames
    in_ss = (frames >= swing.a) & (frames < swing.b)
    split = lowest_frame(motion.angles_rad, motion.hip_xy_m, motion.skeleton, side, frames[in_ss])
    _, _, problem = swing.problem(movements, [split])
    bounds = edit_bounds(motion)
    ground = motion.ground_height_m
    assert problem.design(swing.target_m(0.02), ground, bounds) is not None  # it lifts 2 cm
    solves = []
    real = MinNormQP.solve
    monkeypatch.setattr(
        MinNormQP, "solve", lambda self, lo, hi: solves.append(1) or real(self, lo, hi)
    )
    # higher still, or with tighter bounds: known infeasible once 30 cm was, and truly so
    for target, b in ((0.35, bounds), (0.3, bounds.scaled(0.5))):
        problem.infeasible.clear()
        solves.clear()
        assert problem.design(swing.target_m(0.3), ground, bounds) is None  # 30 cm: no
        assert problem.design(swing.target_m(target), ground, b) is None
        assert len(solves) == 1
        problem.infeasible.clear()
        assert problem.design(swing.target_m(target), ground, b) is None
        assert len(solves) == 2
