"""The edit's ``Δu`` bounds within the subject's capacity (issue 18, item 3): from the
identified model's controls per DOF, else the capture's own ``|q̈|``, ``|q⃛|`` (no floors).

The subject is walk_scuff's true motion low-passed as the tracker does (zero-lag 6 Hz:
a tracked clip's smoothness, without the tracking), identified once.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.core.phases import swing_side
from pipeline.core.skeleton import SEGMENTS
from synth.control.gait_models import capture_envelope, phase_dynamics
from synth.control.primitives import primitive_movements
from synth.edit.bounds import MODEL_FRACTION, DisplacementBounds, capture_peaks, edit_bounds
from synth.edit.clearance import clear_swings
from synth.edit.editing import EditOptions, edit_motion, with_foot_phases

from .conftest import identified_subject

LEGS = [d for d in SEGMENTS if d != "trunk"]


@pytest.fixture(scope="module")
def subject(tmp_path_factory):
    """``(motion path, motion, model.json path, its ModelFile)`` of walk_scuff."""
    from pipeline.formats.model_io import parse_model

    path, motion, model_path, doc = identified_subject(tmp_path_factory.mktemp("s"), "walk_scuff")
    return path, motion, model_path, parse_model(doc, where=str(model_path))


def test_the_fraction_is_the_synthesis_envelope_margin():
    from synth.gait.resynth import ENVELOPE_MARGIN

    assert MODEL_FRACTION == ENVELOPE_MARGIN == EditOptions().model_fraction


def test_without_a_model_the_capture_bounds_each_dof_with_no_floor(subject):
    _, motion, _, _ = subject
    bounds = edit_bounds(motion)
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    a = np.gradient(v, motion.time_s, axis=0)
    jerk = np.gradient(a, motion.time_s, axis=0)
    for dof in LEGS:
        j = SEGMENTS.index(dof)
        assert bounds.of(dof) == pytest.approx((np.abs(a[:, j]).max(), np.abs(jerk[:, j]).max()))
    # the smooth capture's own bounds sit far below the old floors (200, 20 000)
    assert bounds.du_max_radps2 < 200 and bounds.du_rate_max_radps3 < 20000
    assert bounds.source == "capture"
    # declared bounds replace them for every DOF
    declared = edit_bounds(motion, du_max_radps2=50.0, du_rate_max_radps3=900.0)
    assert {declared.of(d) for d in LEGS} == {(50.0, 900.0)} and declared.source == "declared"


def test_with_a_model_each_dof_is_bounded_by_its_identified_swing_control(subject):
    _, motion, _, doc = subject
    motion, _ = with_foot_phases(motion)
    bounds = edit_bounds(motion, model=doc)
    assert bounds.source == "model"
    # an independent reading of the rule: 0.5 x the range of g u = q̈ + f over the SS
    # frames where the DOF swings (with the identified levels inside), per DOF
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    a = np.gradient(v, motion.time_s, axis=0)
    phase, side = np.asarray(motion.phase), swing_side(motion)
    from_model = [row for row in bounds.per_dof if row[3].startswith("model")]
    assert len(from_model) >= 4  # the SS swing models of thigh, shank, foot
    for dof, du, _, src in from_model:
        sw = dof[-1]
        dyn = phase_dynamics(doc, motion.skeleton, phase="SS", swing=sw)[dof]
        assert dyn.source == "identified" and "SS" in src
        if src != "model (0.5 x the range of SS swing)":
            continue  # TO / L identified too: a wider range, checked by the next bound
        frames = np.flatnonzero((phase == "SS") & (side == sw))
        lo, hi = capture_envelope(dyn, motion.angles_rad, v, a, frames)
        if dyn.envelope is not None:
            lo, hi = min(lo, *dyn.envelope), max(hi, *dyn.envelope)
        assert du == pytest.approx(0.5 * abs(dyn.gain) * (hi - lo), rel=1e-9)
    # the capture's figure where the model has no identified swing
    peaks = capture_peaks(motion)
    for dof, du, rate, src in bounds.per_dof:
        if not src.startswith("model"):
            assert (du, rate) == pytest.approx(peaks[dof]) and "no identified swing" in src
    assert edit_bounds(motion, model=doc, fraction=1.0).of(from_model[0][0])[0] == (
        pytest.approx(2 * from_model[0][1])
    )


def test_a_short_swing_names_the_bounds_that_would_lift_it(subject):
    """Within the model's bounds every DOF's Δu stays within its own bound; a swing left
    short names, per DOF, the bound the full lift needs, and those bounds do lift it."""
    _, motion, _, doc = subject
    result = edit_motion(motion, EditOptions(clearance_m=0.02), model=doc)
    bounds = result.bounds
    motion = result.captured
    assert result.swings
    for swing in result.swings:  # what each lift used, per DOF, within that DOF's bound
        used = swing.used or {}
        for dof, (du, rate) in used.items():
            assert dof.endswith(swing.side)
            assert du <= bounds.of(dof)[0] * (1 + 1e-9) and rate <= bounds.of(dof)[1] * (1 + 1e-9)
    short = [s for s in result.swings if not s.reached]
    assert short, "the model's bounds leave a swing of this scuffing gait short"
    line = result.shortfalls()[0]
    assert "it would need" in line and "(bound " in line and short[0].side in line
    for dof, n in short[0].needs["per_dof"].items():  # each DOF over its bound is named
        if n["du_max_radps2"] > n["bound_du_max_radps2"] * (1 + 1e-9):
            assert f"{dof} {n['du_max_radps2']:.0f} (bound" in line
    # the bounds it names, raised per DOF, reach the clearance
    need = {d: bounds.of(d) for d in LEGS}
    for s in short:
        for dof, n in s.needs["per_dof"].items():
            need[dof] = (
                max(need[dof][0], n["du_max_radps2"]),
                max(need[dof][1], n["du_rate_max_radps3"]),
            )
    raised = DisplacementBounds(
        max_change_rad=bounds.max_change_rad,
        per_dof=tuple((d, *need[d], "raised") for d in LEGS),
        du_max_radps2=bounds.du_max_radps2,
        du_rate_max_radps3=bounds.du_rate_max_radps3,
    )
    _, swings = clear_swings(motion, primitive_movements(motion), clearance_m=0.02, bounds=raised)
    lifted = {s.step: s for s in swings}
    assert all(lifted[s.step].reached for s in short)


def test_edit_cli_with_a_model(subject, tmp_path, capsys):
    motion_path, _, model_path, _ = subject
    out = tmp_path / "edited.csv"
    args = ["edit", str(motion_path), "--clearance", "0.02", "-o", str(out)]
    assert main([*args, "--model", str(model_path)]) == 0
    report = json.loads(out.with_name("edited_report.json").read_text())
    assert report["bounds"]["source"] == "model"
    assert report["edits"]["bounds_from"] == "model"
    assert set(report["bounds"]["per_dof"]) == set(LEGS)
    for step in report["steps"]:
        if step["bounds_needed"]:
            assert set(step["bounds_needed"]["per_dof"]) <= set(LEGS)
    assert "Δu bounds from model" in capsys.readouterr().out
    # a model file that is not one: exit 2, one line, nothing written
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"dofs": {"thigh_l": {"phases": [{"phase": "SS", "rhs": 3}]}}}))
    assert main([*args[:-1], str(tmp_path / "x.csv"), "--model", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.json" in err
    assert not (tmp_path / "x.csv").exists()


def test_blend_on_the_model(subject):
    """Issue 18, item 5: with a model the transition's displacement is solved on it; a
    model with no dynamics (f = 0) gives the kinematic blend's minimum ∫Δq̈² one."""
    from pipeline.formats.model_io import parse_model
    from synth.control.primitives import knots_of
    from synth.edit.blend import blend_motions
    from synth.edit.blend_model import model_displacement
    from synth.edit.displacement import PulseShape, displacement_operator
    from synth.edit.editing import retime

    _, motion, _, doc = subject
    a = with_foot_phases(motion)[0]
    part = a.frames(0, 70)
    moves = primitive_movements(part)
    zero = parse_model(
        {
            "dofs": {
                d: {
                    "phases": [
                        {"phase": p, "rhs": [[f"u_{d}", 1.0]]} for p in ("DS", "TO", "SS", "L")
                    ]
                }
                for d in SEGMENTS
            }
        }
    )
    knots, fixed = [], []
    for dof in SEGMENTS:
        knots.append(np.unique(np.r_[0, knots_of(moves[dof]), part.n_frames - 1]))
        x = np.zeros(2 * len(knots[-1]))
        x[-2:] = (0.1, 0.5)
        fixed.append(x)
    xs, _, _ = model_displacement(part, knots, fixed, zero, shape=PulseShape())
    for k, x in zip(knots, fixed, strict=True):  # the kinematic blend's closed form
        op = displacement_operator(part.time_s, k, shape=PulseShape())
        rows = op.amplitudes * np.sqrt(op.ramp_s)[:, None]
        free, ends = np.arange(2, len(x) - 2), np.r_[0, 1, len(x) - 2, len(x) - 1]
        x[free] = -np.linalg.lstsq(rows[:, free], rows[:, ends] @ x[ends], rcond=None)[0]
    for k, x, xm in zip(knots, fixed, xs, strict=True):
        op = displacement_operator(part.time_s, k, shape=PulseShape())
        assert np.abs(op.dq @ xm - op.dq @ x).max() <= 0.03 * 0.1  # sampled vs closed form
    # on the subject's model: B's state reached, each DOF's control change within its
    # model bound (gravity and couplings of the moved posture included)
    b = retime(a, rate_scale=1.1)
    b = b.frames(20, b.n_frames)
    plain = blend_motions(a, b)
    on_model = blend_motions(a, b, model=doc)
    assert on_model.info["solved_on"] == "model"
    assert plain.info["solved_on"].startswith("displacement")
    assert on_model.info["end_state_error"]["angle_rad"] < 1e-9
    bounds = on_model.info["bounds"]["per_dof"]
    for dof, used in on_model.info["du_used_per_dof"].items():
        if dof in bounds:
            assert used["du_radps2"] <= bounds[dof]["du_max_radps2"]
            assert used["du_rate_radps3"] <= bounds[dof]["du_rate_max_radps3"]
    assert not np.allclose(on_model.motion.angles_rad, plain.motion.angles_rad, atol=1e-4)
