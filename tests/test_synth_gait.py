"""``rotosynth synth``: a gait re-synthesised on its own identified model (issue 18).

The capture is walk_clean's true motion low-passed as the tracker does (zero-lag 6 Hz
Butterworth: a tracked clip's angles, without the 30 s of tracking), identified once.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from identify import refused_phases
from pipeline.app.cli import main
from pipeline.core.phases import runs
from pipeline.core.skeleton import SEGMENTS
from pipeline.formats.model_io import parse_model
from pipeline.formats.motion_io import read_motion
from synth.gait.report import synth_report
from synth.gait.resynth import SynthInfeasible, SynthOptions, synthesise_gait
from synth.gait.task import strides_m, with_steps

from .conftest import identified_subject


@pytest.fixture(scope="module")
def subject(tmp_path_factory):
    """``(motion path, motion, model.json path, model document)`` of walk_clean."""
    return identified_subject(tmp_path_factory.mktemp("subject"), "walk_clean")


def _check_ss_sources(ss: list[dict], doc: dict) -> None:
    """Each SS model of a synthesis report from the identification where ``model.json``
    kept it, and Winter's default, with the refusal as its reason, where it refused it;
    most are identified."""
    refused = {(d, w) for d, w, _ in refused_phases(doc)}
    assert ss
    for m in ss:
        key = (m["dof"], "SS" + (f":{m['role']}" if m["role"] else ""))
        if key in refused:
            assert m["source"] == "default" and "refused" in m["reason"], m
        else:
            assert m["source"] == "identified", m
    assert sum(m["source"] == "identified" for m in ss) > len(ss) / 2


def test_resynthesis_reproduces_the_capture(subject):
    """S = R = 1 without the clearance lift: every angle within 2 deg RMS of the capture,
    the events the feet give within 1 frame, the solved controls inside their envelopes."""
    _, motion, _, doc = subject
    result = synthesise_gait(motion, parse_model(doc), SynthOptions(clearance_m=None))
    report = synth_report(result)
    f = report["figures"]
    assert result.motion.n_frames == motion.n_frames
    assert max(f["angle_rms_vs_capture_deg"].values()) <= 2.0
    assert f["event_shift_frames"] is not None and f["event_shift_frames"] <= 1
    assert f["controls_within_envelope"]
    assert f["penetration_m"] <= 0.002
    # the identified SS models drive single support, and an SS phase the identification
    # refused (issue 22 item 7) takes Winter's gravity; the phases it could not fit (TO,
    # L: too short for the weak form) take it too
    _check_ss_sources([m for m in report["models"] if m["phase"] == "SS"], doc)
    assert all(
        m["source"] == "default" and m["reason"] for m in report["models"] if m["phase"] != "SS"
    )
    # every movement is met to the learner's tolerance at its knots
    assert max(iv.solution.final_state_error for iv in result.intervals) < 1e-6


def test_the_synthesis_lifts_its_swings(subject):
    """The default task lifts the swing soles as the clearance edit does (its 2 cm, within
    its model bounds): at S = R = 1 every mid-swing clearance >= 15 mm (the capture's
    far-leg swings clear 7.3 mm), the angles still within 2 deg RMS of the capture, the
    events within 1 frame, the controls inside their envelopes; a swing short of the 2 cm
    names the bound it would need."""
    from pipeline.app.commands.arguments import SYNTH_CLEARANCE_M
    from synth.gait.task import CLEARANCE_M

    assert SYNTH_CLEARANCE_M == CLEARANCE_M == SynthOptions().clearance_m == 0.02
    _, motion, _, doc = subject
    before = synth_report(synthesise_gait(motion, parse_model(doc), SynthOptions(clearance_m=None)))
    result = synthesise_gait(motion, parse_model(doc), SynthOptions())
    f = synth_report(result)["figures"]
    assert min(before["figures"]["swing_clearance_m"]["per_swing"]) < 0.015
    assert min(f["swing_clearance_m"]["per_swing"]) >= 0.015
    assert max(f["angle_rms_vs_capture_deg"].values()) <= 2.0
    assert f["event_shift_frames"] is not None and f["event_shift_frames"] <= 1
    assert f["controls_within_envelope"] and f["penetration_m"] <= 0.002
    lifts = f["clearance_edit"]["swings"]
    assert lifts and f["clearance_edit"]["wanted_m"] == 0.02
    for lift in lifts:
        assert lift["after_m"] > lift["before_m"]
        assert lift["reached"] or "would need" in lift["shortfall"], lift


def test_longer_strides(subject):
    """Step length x 1.15 over 3 steps: strides within 2 % of 1.15 x the captured mean,
    no penetration over 2 mm, stance skate <= 1 mm/frame mean and 3 mm at worst."""
    _, motion, _, doc = subject
    result = synthesise_gait(
        motion, parse_model(doc), SynthOptions(step_length_scale=1.15, steps=3)
    )
    f = synth_report(result)["figures"]
    target = 1.15 * np.mean(strides_m(motion))
    got = strides_m(result.motion)
    assert got and max(abs(s / target - 1) for s in got) <= 0.02
    assert f["penetration_m"] <= 0.002
    assert f["stance_skate_mm_per_frame"]["mean"] <= 1.0
    assert f["stance_skate_mm_per_frame"]["max"] <= 3.0
    assert min(f["swing_clearance_m"]["per_swing"]) >= 0.015


def test_more_steps_continue_the_cycle(subject):
    """Two steps more than the clip holds: the cycle continues, smoothly (no frame-to-frame
    jump beyond the capture's own largest), and the steps are counted."""
    _, motion, _, doc = subject
    have = sum(1 for label, _, _ in runs(motion.phase) if label == "SS")
    steps = have + 2
    assert (
        sum(
            1
            for label, a, b in runs(with_steps(motion, steps).phase)
            if label == "SS" and b - a > 1
        )
        == steps
    )
    result = synthesise_gait(motion, parse_model(doc), SynthOptions(steps=steps))
    ss = [(a, b) for label, a, b in runs(result.motion.phase) if label == "SS" and b - a > 1]
    assert len(ss) == steps
    jump = np.abs(np.diff(result.motion.angles_rad, axis=0)).max(axis=0)
    own = np.abs(np.diff(motion.angles_rad, axis=0)).max(axis=0)
    assert np.all(jump <= 1.5 * own + 1e-3), dict(zip(SEGMENTS, np.degrees(jump), strict=True))
    assert result.motion.time_s[-1] > motion.time_s[-1]


def test_faster_than_the_envelope_is_refused_by_name(subject, tmp_path, capsys):
    """Rate x 1.2 needs more control than the capture's envelopes hold (walk_clean): exit
    2, one line naming the phase, the DOF and the bound it would need; nothing written."""
    motion_path, motion, model_path, doc = subject
    with pytest.raises(SynthInfeasible, match=r"needs \|u\| \d+ rad/s\^2 > its envelope bound"):
        synthesise_gait(motion, parse_model(doc), SynthOptions(rate_scale=1.2, steps=3))
    out = tmp_path / "fast.csv"
    args = ["synth", str(motion_path), "--model", str(model_path), "--rate-scale", "1.2"]
    assert main([*args, "--steps", "3", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "envelope bound" in err[0] and "swing) movement at" in err[0]
    assert "(any control; the energy optimum" in err[0] and "along the task's path" in err[0]
    assert not out.exists()


def test_cli_writes_the_synthesis(subject, tmp_path, capsys):
    motion_path, _, model_path, _ = subject
    out = tmp_path / "syn" / "walk.csv"
    args = ["synth", str(motion_path), "--model", str(model_path), "--steps", "2"]
    assert main([*args, "-o", str(out)]) == 0
    written = read_motion(out)
    report = json.loads((tmp_path / "syn" / "walk_report.json").read_text())
    assert written.n_frames == report["frames_out"]
    assert report["model"] == str(model_path)
    assert written.source["synthesised"]["steps"] == 2
    assert (tmp_path / "syn" / "walk.png").is_file()
    assert main([*args, "--rate-scale", "9", "-o", str(tmp_path / "x.csv")]) == 2


def test_run_with_a_task_records_its_model(subject, tmp_path):
    """``run --task-steps`` synthesises the task on the model it identified, and
    ``run_report.json`` says which model drove which stage."""
    from pipeline.exchange import write_bvh

    _, motion, _, _ = subject
    write_bvh(tmp_path / "walk.bvh", motion)
    out = tmp_path / "run"
    args = ["run", str(tmp_path / "walk.bvh"), "-o", str(out), "--size", "320x180"]
    assert main([*args, "--no-compare", "--task-steps", "2"]) == 0
    report = json.loads((out / "run_report.json").read_text())
    models = report["models"]
    assert models["identify"] == "model.json (written)" and models["synth"] == "model.json"
    # the edit's Δu bounds came from the identified model (issue 18, item 4)
    assert models["edit"]["model"] == "model.json" and models["edit"]["bounds_from"] == "model"
    assert models["edit"]["dofs_from_model"]
    assert report["stages"]["edit"]["bounds"]["source"] == "model"
    assert report["outputs"]["synth"] == "synth.csv"
    synth = json.loads((out / "synth_report.json").read_text())
    assert synth["model"] == "model.json" and synth["task"]["steps"] == 2
    _check_ss_sources(
        [m for m in synth["models"] if m["phase"] == "SS"],
        json.loads((out / "model.json").read_text()),
    )


def test_least_bound_of_a_rest_to_rest_move():
    """The least |u| bound of any control: a double integrator's rest-to-rest move of D in
    T needs the bang-bang's 4 D / T^2 (divided by the gain); one control less cannot do it."""
    from synth.gait.need import LP_SAMPLES, least_bound_radps2

    zero = np.zeros(LP_SAMPLES)
    for D, T, gain in ((0.3, 0.2, 1.0), (-0.1, 0.05, 2.5)):
        want = 4 * abs(D) / T**2 / gain
        assert least_bound_radps2(0.0, D, 0.0, 0.0, T, gain, zero) == pytest.approx(want, rel=1e-6)
    # a constant f = c held at rest needs u = c / g throughout
    assert least_bound_radps2(0.2, 0.2, 0.0, 0.0, 0.1, 2.0, np.full(LP_SAMPLES, 9.0)) == (
        pytest.approx(4.5, rel=1e-6)
    )
