"""Motion editing by displacement: the pulse algebra, primitives, the clearance edit, the CLI."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from pipeline import SEGMENTS, read_motion
from pipeline.app.cli import main
from synth.control.primitives import primitive_movements, velocity_sign_changes
from synth.edit.displacement import PulseShape, displacement_operator
from synth.edit.editing import EditOptions, edit_motion, retime
from synth.edit.report import edit_report

SAMPLES = Path(__file__).resolve().parents[1] / "sample_videos"
SCUFF = SAMPLES / "walk_scuff_motion.csv"
CLEAN = SAMPLES / "walk_clean_motion.csv"


def _integrate(t, y):
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


@pytest.mark.parametrize("shape", [PulseShape(), PulseShape(4, 0.5), PulseShape(2, 1.0)])
def test_displacement_meets_knot_states_and_integrates_its_control(shape):
    t = np.linspace(0.0, 1.0, 20001)
    knots = np.array([0, 5000, 12000, 20000])
    op = displacement_operator(t, knots, shape=shape)
    x = np.array([0.0, 0.0, 0.1, -0.3, -0.05, 0.2, 0.0, 0.0])
    dq, dv, du = op.apply(x)
    for i, k in enumerate(knots):
        assert dq[k] == pytest.approx(x[2 * i], abs=1e-12)
        assert dv[k] == pytest.approx(x[2 * i + 1], abs=1e-12)
        assert du[k] == pytest.approx(0.0, abs=1e-12)  # Δu continuous across movements
    # closed form vs a fine trapezoid integration of Δu
    assert np.abs(_integrate(t, du) - dv).max() < 1e-6
    assert np.abs(_integrate(t, dv) - dq).max() < 1e-6
    u_max, rate_max = op.bounds_used(x)
    assert np.abs(du).max() == pytest.approx(u_max, rel=1e-3)
    assert np.abs(np.diff(du) / np.diff(t)).max() == pytest.approx(rate_max, rel=1e-3)


def test_pulse_amplitudes_are_the_minimum_norm_ones():
    t = np.linspace(0.0, 0.5, 501)
    op = displacement_operator(t, np.array([0, 500]), shape=PulseShape(4, 0.5))
    x = np.array([0.0, 0.0, 0.2, 0.0])
    c = op.amplitudes @ x
    # any other amplitudes meeting the same two constraints have a larger norm
    width = 0.5 / 4
    ramp = 0.25 * width
    area = width - ramp
    centre = width * (np.arange(4) + 0.5)
    a = np.stack([np.full(4, area), area * (0.5 - centre)])
    null = np.linalg.svd(a)[2][2:]
    rng = np.random.default_rng(0)
    for _ in range(20):
        other = c + null.T @ rng.normal(size=2)
        assert np.allclose(a @ other, a @ c)
        assert np.linalg.norm(other) > np.linalg.norm(c)


def test_velocity_sign_changes_ignore_the_dead_band():
    v = np.array([1.0, 0.5, 0.01, -0.01, 0.02, -0.5, -1.0, -0.2, 0.3])
    assert velocity_sign_changes(v, 0, len(v), min_speed_radps=0.05) == [2, 7]


def test_primitives_of_a_gait():
    motion = read_motion(SCUFF)
    moves = primitive_movements(motion)
    velocity = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    for dof, ms in moves.items():
        assert ms[0].i0 == 0 and ms[-1].i1 == motion.n_frames - 1
        assert all(a.i1 == b.i0 for a, b in itertools.pairwise(ms))
        v = velocity[:, SEGMENTS.index(dof)]
        for m in ms:  # no velocity sign change (beyond the dead band) inside a movement
            # sign changes closer than min_frames (3) to a knot are not split off
            inner = v[m.i0 + 3 : m.i1 - 2]
            strong = inner[np.abs(inner) > 0.05 + 0.02 * np.percentile(np.abs(v), 95)]
            assert len(np.unique(np.sign(strong))) <= 1, (dof, m)
    # every step has its TO, SS and L movements, all phases labelled
    phases = {m.phase for m in moves["thigh_r"]}
    assert {"TO", "SS", "L"} <= phases
    steps = {m.step for m in moves["shank_l"] if m.phase == "SS"}
    assert len(steps) >= 6


def test_clearance_edit_of_the_scuffing_gait():
    """walk_scuff's true motion with --clearance 0.02 (the issue's figures)."""
    motion = read_motion(SCUFF)
    clean = read_motion(CLEAN)
    result = edit_motion(motion, EditOptions(clearance_m=0.02))
    report = edit_report(motion, result)
    clip = report["clip"]
    assert len(result.swings) == 7
    assert clip["min_swing_clearance_m"]["before"] < -0.015
    assert clip["min_swing_clearance_m"]["after"] >= 0.019
    assert all(s["min_clearance_m"]["after"] >= 0.019 for s in report["steps"])
    assert (
        clip["stance_skate_mm_per_frame"]["after"]
        <= clip["stance_skate_mm_per_frame"]["before"] + 1e-9
    )
    assert clip["angle_change_deg"]["rms"] <= 5.0
    assert clip["angle_change_deg"]["max"] <= 12.0
    assert clip["boundary_error_rad"] <= 1e-6
    assert clip["max_abs_du_radps2"] <= report["bounds"]["du_max_radps2"]
    assert clip["max_abs_du_rate_radps3"] <= report["bounds"]["du_rate_max_radps3"]
    # no velocity jump: frame-to-frame change of the velocity stays that of the capture
    acc = np.diff(np.gradient(result.motion.angles_rad, motion.time_s, axis=0), axis=0)
    acc0 = np.diff(np.gradient(motion.angles_rad, motion.time_s, axis=0), axis=0)
    assert np.abs(acc).max() <= 1.5 * np.abs(acc0).max()

    def rms_to_clean(m):
        return np.sqrt(np.mean((m.angles_rad - clean.angles_rad) ** 2))

    assert rms_to_clean(result.motion) < rms_to_clean(motion)


def test_rate_scale_resamples_to_the_new_time():
    motion = read_motion(CLEAN)
    fast = retime(motion, rate_scale=1.25)
    span = motion.time_s[-1] - motion.time_s[0]
    assert fast.time_s[-1] - fast.time_s[0] == pytest.approx(span / 1.25, abs=1.0 / motion.fps)
    assert fast.fps == pytest.approx(motion.fps)
    k = 40  # frame k of the fast clip is time 1.25 k dt of the original: frame 50
    assert np.allclose(fast.angles_rad[k], motion.angles_rad[50], atol=1e-9)
    strikes = motion.events["heel_strike_l"]
    assert fast.events["heel_strike_l"] == pytest.approx([s / 1.25 for s in strikes])


def test_edit_cli_writes_motion_report_and_plot(tmp_path, capsys):
    out = tmp_path / "fixed" / "edited.csv"
    assert main(["edit", str(SCUFF), "--clearance", "0.02", "-o", str(out)]) == 0
    for path in (
        out,
        out.with_suffix(".json"),
        out.with_name("edited_report.json"),
        out.with_suffix(".png"),
    ):
        assert path.stat().st_size > 0
    edited = read_motion(out)
    assert edited.n_frames == read_motion(SCUFF).n_frames
    report = json.loads(out.with_name("edited_report.json").read_text())
    assert report["clip"]["min_swing_clearance_m"]["after"] >= 0.019
    assert (
        json.loads(out.with_suffix(".json").read_text())["source"]["edited"]["clearance_m"] == 0.02
    )
    assert main(["edit", str(SCUFF), "--show-primitives"]) == 0
    assert "SS" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--clearance", "0.3", "--strict"], "clearance within the bounds"),
        (["--clearance", "0.9"], "clearance must be"),
        (["--step-length-scale", "3"], "step-length scale"),
        ([], "-o OUT.csv"),
    ],
)
def test_edit_cli_bad_requests_exit_2_and_write_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "edited.csv"
    argv = ["edit", str(SCUFF), *args] + (["-o", str(out)] if args else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_unreachable_clearance_lifts_as_far_as_the_bounds_allow(tmp_path, capsys):
    """Issue 19: a swing that cannot reach the clearance is lifted as far as the bounds
    allow, reported (report and one stderr line), the clip written, exit 0."""
    out = tmp_path / "edited.csv"
    assert main(["edit", str(SCUFF), "--clearance", "0.3", "-o", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "of the 300 mm clearance" in err[0]
    report = json.loads(out.with_name("edited_report.json").read_text())
    assert report["not_reached"] and report["not_reached"][0] in err[0]
    steps = [s for s in report["steps"] if s["edited"]]
    assert steps and not any(s["clearance_reached"] for s in steps)
    # every swing lifted above where it was (as far as the bounds allow)
    for s in steps:
        assert s["min_clearance_m"]["after"] > s["min_clearance_m"]["before"] + 0.005
    assert read_motion(out).n_frames == read_motion(SCUFF).n_frames


def test_edit_cli_motion_without_steps(tmp_path, capsys):
    out = tmp_path / "edited.csv"
    assert (
        main(
            ["edit", str(SAMPLES / "swing_known_motion.csv"), "--clearance", "0.02", "-o", str(out)]
        )
        == 2
    )
    assert "no detectable steps" in capsys.readouterr().err
    assert not out.exists()


def test_retarget_shorter_keeps_feet_planted():
    """Issue figure: a character 20 % shorter, no penetration > 2 mm, no skate > 1 mm/frame."""
    from synth.edit.report import edit_report

    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    result = edit_motion(clean, EditOptions(skeleton=clean.skeleton.scaled(0.8)))
    clip = edit_report(clean, result)["clip"]
    assert clip["penetration_m"]["after"] <= 0.002
    assert clip["stance_skate_max_mm_per_frame"]["after"] <= 1.0  # every frame (0.01)
    assert result.motion.skeleton.length("thigh_l") == pytest.approx(
        0.8 * clean.skeleton.length("thigh_l")
    )
    # a longer stride: the feet stay on the ground and planted too
    longer = edit_motion(clean, EditOptions(step_length_scale=1.2))
    clip = edit_report(clean, longer)["clip"]
    assert clip["step_length_m"]["after"] > 1.1 * clip["step_length_m"]["before"]
    assert clip["penetration_m"]["after"] <= 0.002
    assert clip["stance_skate_max_mm_per_frame"]["after"] <= 1.0
