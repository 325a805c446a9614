"""Identification against known models: analytic pieces, the swing_known truth, its video."""

from __future__ import annotations

import itertools
import json
import warnings

import numpy as np
import pytest

from identify import (
    DERIVATIVE_METHODS,
    ReducedModelIdentifier,
    differentiate,
    read_control,
)
from identify.weak import place_test_functions, weak_operators
from pipeline.app.cli import main
from pipeline.core.rk4 import rk4_step
from pipeline.core.skeleton import GRAVITY_MPS2, SEGMENTS
from pipeline.film.samples import SWING_MODEL
from pipeline.formats.motion_io import read_motion, write_motion
from synth.control.model import model_from_json

from .conftest import SAMPLES, standing_motion

SWING_DOFS = ("thigh_r", "shank_r")
TRUE_TERMS = {d: {t: c for t, c in rhs if not t.startswith("u_")} for d, rhs in SWING_MODEL.items()}


def _swing_truth():
    motion = read_motion(SAMPLES / "swing_known_motion.csv")
    return motion, read_control(SAMPLES / "swing_known_control.csv", motion.time_s)


def _check_support(est, *, rel_tol: float):
    for dof in SWING_DOFS:
        (model,) = est.models_[dof]
        assert set(model.terms) == set(TRUE_TERMS[dof]), (dof, model.terms)
        for term, coef in zip(model.terms, model.coef, strict=True):
            truth = TRUE_TERMS[dof][term]
            assert abs(coef - truth) <= rel_tol * abs(truth), (dof, term, coef, truth)
        assert abs(model.control["gain"] - 1.0) <= rel_tol


def test_weak_form_rows_match_the_analytic_integrals():
    # q = sin(2t): the weak left side equals the bump-weighted q̈ = -4 sin(2t)
    dt = 1 / 60
    t = np.arange(300) * dt
    q = np.sin(2 * t) + 0.3
    tests = place_test_functions([(0, 300)], half_width_frames=8)
    lhs_w, smooth_w, held_w = weak_operators(tests, len(t), dt_s=dt)
    lhs, rhs = lhs_w @ q, smooth_w @ (-4 * np.sin(2 * t))
    assert np.max(np.abs(lhs - rhs)) < 1e-3 * np.max(np.abs(rhs))  # measured 2.5e-4
    # a step held from frame 100 on: exact interval integrals of the bump
    step = (np.arange(300) >= 100).astype(float)
    fine = np.linspace(0, t[-1], 300 * 200 + 1)
    for r in range(0, len(tests), 17):
        c, h = tests.centres[r], tests.half_width[r]
        s = (fine / dt - c) / h
        bump = np.where(np.abs(s) < 1, (1 - s**2) ** tests.power, 0.0)
        exact = np.trapezoid(bump * (fine >= t[100]), fine)
        assert held_w[r] @ step == pytest.approx(exact, abs=1e-6)


@pytest.mark.parametrize("method", sorted(DERIVATIVE_METHODS))
def test_derivative_methods_on_a_sine(method):
    t = np.arange(241) / 60
    q = np.c_[np.sin(3 * t), 0.5 * np.cos(2 * t)]
    v = np.c_[3 * np.cos(3 * t), -np.sin(2 * t)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        q_dot, q_ddot = differentiate(q, t, method=method)
    assert q_dot.shape == q_ddot.shape == q.shape
    # measured: 0.0013 (fd, savgol), 0.05 spline, 0.016 kalman, 0.22 trend-filtered
    tol = {"finite_difference": 0.005, "savgol": 0.005, "trend_filtered": 0.4}.get(method, 0.08)
    assert np.max(np.abs(q_dot - v)[5:-5]) < tol


def test_true_swing_gives_the_true_terms_within_2_percent():
    motion, control = _swing_truth()
    est = ReducedModelIdentifier(dofs=SWING_DOFS).fit(motion, control)
    _check_support(est, rel_tol=0.02)  # measured: within 0.3 %
    for dof in SWING_DOFS:
        assert est.models_[dof][0].fit["resim_max_movement_rms_rad"] < np.radians(1.0)


def test_levels_recover_a_bang_bang_control_and_the_model():
    # q̈ = -9 cos q - 1.2 q̇ + u with |u| >> |f|: q̈ changes sign exactly where u switches,
    # so the primitive movements' levels can express u exactly
    fps, sub = 60, 40
    n = 300
    switches = [0, 45, 80, 130, 170, 220, 260, n]
    levels = [30.0, -28.0, 25.0, -32.0, 27.0, -26.0, 30.0]
    u = np.zeros(n)
    for (a, b), lev in zip(itertools.pairwise(switches), levels, strict=True):
        u[a:b] = lev
    y = np.array([-np.pi / 2, 0.0])
    qs = np.zeros(n)
    dt = 1 / fps / sub

    def rate(y, k):
        q, v = y
        return np.array([v, -9 * np.cos(q) - 1.2 * v + u[k]])

    for k in range(n):
        qs[k] = y[0]
        for _ in range(sub):
            y = rk4_step(rate, y, k, dt, clock=(k, k))  # u held over the frame
    base = standing_motion(n, fps=fps)
    angles = base.angles_rad.copy()
    angles[:, SEGMENTS.index("thigh_r")] = qs
    motion = base.with_(angles_rad=angles, contact=np.tile([1, 0], (n, 1)))
    est = ReducedModelIdentifier(dofs=("thigh_r",)).fit(motion)
    (model,) = est.models_["thigh_r"]
    assert set(model.terms) == {"cos(thigh_r)", "thigh_r_dot"}
    coef = dict(zip(model.terms, model.coef, strict=True))
    assert coef["cos(thigh_r)"] == pytest.approx(-9.0, rel=0.02)
    assert coef["thigh_r_dot"] == pytest.approx(-1.2, rel=0.05)
    got = sorted(lev for _, _, lev in model.control["levels"])
    assert np.allclose(got, sorted(levels), rtol=0.02)
    assert model.fit["resim_max_movement_rms_rad"] < np.radians(0.5)
    # model.json names the folds the threshold was cross-validated over (issue 20)
    from identify.report import model_document

    assert "by 5-fold CV" in model_document(est)["regression"]["optimizer"]
    est3 = ReducedModelIdentifier(dofs=("thigh_r",), n_folds=3).fit(motion)
    assert "by 3-fold CV" in model_document(est3)["regression"]["optimizer"]


def test_tracked_swing_video_gives_the_true_terms_within_10_percent(tmp_path):
    from pipeline.track import track_video

    track_video(SAMPLES / "swing_known.mp4", tmp_path, height_m=1.8, overlay=False)
    motion = read_motion(tmp_path / "motion.csv")
    control = read_control(SAMPLES / "swing_known_control.csv", motion.time_s)
    est = ReducedModelIdentifier(dofs=SWING_DOFS).fit(motion, control)
    _check_support(est, rel_tol=0.10)  # measured: within 2.1 %
    for dof in SWING_DOFS:
        # every primitive movement re-simulated within 2 degrees (measured: <= 1.0)
        rms = [m[2] for m in est.models_[dof][0].fit["movements"]]
        assert max(rms) <= np.radians(2.0)


def test_cli_writes_model_json_plots_and_the_equations(tmp_path, capsys):
    out = tmp_path / "model.json"
    rc = main(
        [
            "identify",
            str(SAMPLES / "swing_known_motion.csv"),
            "--control",
            str(SAMPLES / "swing_known_control.csv"),
            "--dofs",
            "thigh_r,shank_r",
            "-o",
            str(out),
            "--print",
        ]
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "thigh_r_ddot = -9.0" in printed and "cos(shank_r)" in printed
    doc = json.loads(out.read_text())
    entry = doc["dofs"]["thigh_r"]["phases"][0]
    assert entry["rhs"][-1][0] == "u_thigh_r"
    assert len(entry["coef_std"]) == len(entry["rhs"])
    assert {"r2", "r2_heldout", "resim_rms_rad"} <= set(entry["fit"])
    assert doc["derivative"]["method"] == "savgol"
    for dof in SWING_DOFS:
        png = tmp_path / f"model_{dof}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the learner reads the identified model back
    model = model_from_json(out, phase="all")
    assert model.dofs == SWING_DOFS
    assert model.gains == pytest.approx([1.0, 1.0], rel=0.01)


def _run_bad(argv, capsys):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    motion, _ = _swing_truth()
    out = tmp_path / "m.json"
    # a control file that does not match the motion in time
    ctrl = (SAMPLES / "swing_known_control.csv").read_text().splitlines()
    short = tmp_path / "short.csv"
    short.write_text("\n".join(ctrl[:100]) + "\n")
    err = _run_bad(
        [
            "identify",
            str(SAMPLES / "swing_known_motion.csv"),
            "--control",
            str(short),
            "-o",
            str(out),
        ],
        capsys,
    )
    assert "do not match" in err
    # too few frames for the derivative
    tiny = tmp_path / "tiny.csv"
    write_motion(tiny, motion.frames(0, 4))
    assert "frames" in _run_bad(["identify", str(tiny), "-o", str(out)], capsys)
    # constant angles
    still = tmp_path / "still.csv"
    stand = standing_motion(120)
    write_motion(still, stand.with_(angles_rad=np.tile(stand.angles_rad[0], (120, 1))))
    assert "still" in _run_bad(["identify", str(still), "-o", str(out)], capsys)
    assert not out.exists()


def test_a_thigh_on_an_accelerating_hip_gives_its_apparent_gravity():
    """q̈ = c [cos q (g + ÿ_hip) − sin q ẍ_hip] − 1.2 q̇ + u: the hip-frame gravity term is
    found with its coefficient, and plain cos(q) (what a fixed hip would give) is not."""
    from identify.library import apparent_gravity_term

    fps, sub, n, c = 60, 40, 300, -0.9
    t_all = np.arange(n * sub + 1) / (fps * sub)
    wx, wy = 2 * np.pi * 1.3, 2 * np.pi * 2.1

    def hip_acc(t):
        return -0.04 * wx**2 * np.sin(wx * t), -0.015 * wy**2 * np.sin(wy * t)

    switches = [0, 45, 80, 130, 170, 220, 260, n]
    levels = [14.0, -12.0, 10.0, -13.0, 11.0, -10.0, 12.0]
    u = np.zeros(n)
    for (a, b), lev in zip(itertools.pairwise(switches), levels, strict=True):
        u[a:b] = lev

    y, dt = np.array([-np.pi / 2, 0.0]), 1 / fps / sub
    qs = np.zeros(n)
    for k in range(n):
        qs[k] = y[0]

        def rate(y, t, k=k):  # u held over frame k
            (q, v), (ax, ay) = y, hip_acc(t)
            a = c * (np.cos(q) * (GRAVITY_MPS2 + ay) - np.sin(q) * ax) - 1.2 * v + u[k]
            return np.array([v, a])

        for s in range(sub):
            y = rk4_step(rate, y, t_all[k * sub + s], dt)
    base = standing_motion(n, fps=fps)
    tt = base.time_s
    hip = base.hip_xy_m + np.stack([0.04 * np.sin(wx * tt), 0.015 * np.sin(wy * tt)], axis=-1)
    angles = base.angles_rad.copy()
    angles[:, SEGMENTS.index("thigh_r")] = qs
    motion = base.with_(angles_rad=angles, hip_xy_m=hip, contact=np.tile([1, 0], (n, 1)))
    est = ReducedModelIdentifier(dofs=("thigh_r",)).fit(motion, {"thigh_r": u})
    (model,) = est.models_["thigh_r"]
    gravity = apparent_gravity_term("thigh_r")
    assert set(model.terms) == {gravity, "thigh_r_dot"}
    coef = dict(zip(model.terms, model.coef, strict=True))
    assert coef[gravity] == pytest.approx(c, rel=0.02)
    assert coef["thigh_r_dot"] == pytest.approx(-1.2, rel=0.05)
    # re-simulated within 0.1 deg (measured 0.01-0.03), but for the movement that starts
    # 3 frames before a control switch, whose start velocity the switch smears (2.0)
    rms = np.array([m[2] for m in model.fit["movements"]])
    assert np.median(rms) < np.radians(0.1) and rms.max() < np.radians(3.0)


def test_hip_frame_terms_are_taken_with_the_hip_at_rest_by_model_3(tmp_path):
    from identify.library import apparent_gravity_term
    from pipeline.core.terms import hip_at_rest, parse_term

    text = apparent_gravity_term("trunk")
    rest = hip_at_rest(text)
    assert parse_term(rest).variables == {"trunk"}
    q = np.linspace(1.2, 1.9, 5)
    assert np.allclose(parse_term(rest)({"trunk": q}), 9.81 * np.cos(q))
    doc = {"dofs": {"trunk": {"phases": [{"phase": "SS", "rhs": [[text, -1.5], ["u_trunk", 1]]}]}}}
    (tmp_path / "model.json").write_text(json.dumps(doc))
    model = model_from_json(tmp_path / "model.json")
    assert np.allclose(model.f(np.array([1.3]), np.array([0.0])), 1.5 * 9.81 * np.cos(1.3))


def test_tracked_walk_gravity_terms_have_the_physical_sign(tmp_path):
    """walk_clean.mp4 tracked: the SS trunk's and the swing thighs' own gravity (in the
    hip's frame) pull them down, a negative coefficient (issue 4's figure)."""
    from identify.library import apparent_gravity_term
    from pipeline.track import track_video

    track_video(SAMPLES / "walk_clean.mp4", tmp_path, height_m=1.8, overlay=False)
    est = ReducedModelIdentifier().fit(read_motion(tmp_path / "motion.csv"))
    for dof, role in (("trunk", None), ("thigh_l", "swing"), ("thigh_r", "swing")):
        model = next(m for m in est.models_[dof] if m.phase == "SS" and m.role == role)
        coef = dict(zip(model.terms, model.coef, strict=True))
        assert coef[apparent_gravity_term(dof)] < 0, (dof, coef)
