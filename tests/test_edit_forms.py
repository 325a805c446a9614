"""Edits on the motions users bring (issue 19): phases missing or coarse, swings cut by
the clip's ends, deep scuffs; known truth from the committed samples."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.core.phases import runs
from pipeline.film.sample_gaits import scuffing_gait
from pipeline.formats.motion_io import read_motion
from synth.edit.editing import EditOptions, edit_motion
from synth.edit.report import edit_report

from .conftest import SAMPLES

#: Every swing clears this after a 2 cm edit (README: "every complete swing ≥ 19 mm").
CLEAR_M = 0.019


@pytest.fixture(scope="module")
def scuff():
    return read_motion(SAMPLES / "walk_scuff_motion.csv")


def _edited(motion):
    result = edit_motion(motion, EditOptions(clearance_m=0.02))
    return result, edit_report(motion, result)


def _assert_clear(report, *, inside: bool = False):
    assert report["not_reached"] == []
    key = "min_clearance_inside_m" if inside else "min_clearance_m"
    for step in report["steps"]:
        assert step[key]["after"] >= CLEAR_M, step
        assert step["boundary_error_rad"] <= 1e-9  # untargeted states unchanged


@pytest.mark.parametrize("form", ["coarse", "missing"])
def test_phases_from_the_feet(scuff, form):
    """DS/SS only, or no phase and contact columns at all: derived from the feet."""
    if form == "coarse":
        phase = np.where(np.isin(scuff.phase, ["TO", "L"]), "DS", scuff.phase)
        given = scuff.with_(phase=phase)
    else:
        given = scuff.with_(
            phase=np.full(scuff.n_frames, "", dtype="<U2"),
            contact=np.zeros_like(scuff.contact),
            events={},
        )
    result, report = _edited(given)
    assert report["edits"]["phases_from"] == f"the feet (the motion's own were {form})"
    assert len(report["steps"]) >= 6
    _assert_clear(report)
    assert set(result.captured.phase) >= {"SS", "TO", "L"}


def test_swings_cut_by_the_clip_ends(scuff):
    ss = [(a, b) for label, a, b in runs(np.asarray(scuff.phase)) if label == "SS"]
    k0 = (ss[1][0] + ss[1][1]) // 2  # the clip starts and ends in mid-swing
    k1 = (ss[-2][0] + ss[-2][1]) // 2
    cut = scuff.frames(k0, k1)
    cut = cut.with_(time_s=cut.time_s - cut.time_s[0])
    _, report = _edited(cut)
    assert report["steps"][0]["t0_s"] == 0.0
    assert report["steps"][-1]["t1_s"] == pytest.approx(cut.time_s[-1])
    _assert_clear(report)


def test_deep_scuff_lifted_within_12_degrees():
    """Toes 40 mm into the floor: every swing clear inside SS, angle change ≤ 12°."""
    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    deep, _ = scuffing_gait(clean, depth_m=0.04)
    _, report = _edited(deep)
    assert min(s["min_clearance_m"]["before"] for s in report["steps"]) <= -0.038
    _assert_clear(report, inside=True)
    assert report["clip"]["angle_change_deg"]["max"] <= 12.0


def test_an_internal_error_is_not_blamed_on_the_input(tmp_path, monkeypatch, capsys):
    """Issue 19: a failure inside the edit that is no refusal exits 1, "internal error",
    never 2 naming the motion file."""
    import synth.edit.editing
    from pipeline.app.cli import main

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(synth.edit.editing, "clear_swings", broken)
    out = tmp_path / "edited.csv"
    code = main(
        ["edit", str(SAMPLES / "walk_scuff_motion.csv"), "--clearance", "0.02", "-o", str(out)]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "internal error" in err[0]
    assert not out.exists()


def test_a_lift_the_angle_bound_stops_names_that_bound(scuff):
    """Issue 19 item 3: a swing no Δu bound can lift within the angle-change bound is
    written as far as it goes and reported with that bound's value and the change the
    full lift would need (in the report too); lifting the bound to that change lifts it."""
    import re

    result = edit_motion(scuff, EditOptions(clearance_m=0.02, max_change_rad=0.005))
    short = result.shortfalls()
    assert short and all("angle-change bound of 0.3 deg per segment" in s for s in short)
    needed = [float(re.search(r"it would need ([0-9.]+) deg", s).group(1)) for s in short]
    assert all(0.3 < n < 90 for n in needed)
    steps = edit_report(scuff, result)["steps"]
    said = [
        s["angle_change_needed_deg"] for s in steps if s["edited"] and not s["clearance_reached"]
    ]
    assert np.allclose(sorted(said), sorted(needed), atol=0.05)
    wider = edit_motion(
        scuff, EditOptions(clearance_m=0.02, max_change_rad=np.radians(max(needed) + 0.1))
    )
    assert len(wider.shortfalls()) < len(short)


def test_an_edit_that_puts_a_swing_under_the_floor_says_so():
    """Issue 19 item 3, the same rule for a step-length edit: a shorter stride that
    leaves swings under the floor is written and each such swing reported."""
    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    result = edit_motion(clean, EditOptions(step_length_scale=0.5))
    report = edit_report(clean, result)
    under = [s for s in report["steps"] if s["min_clearance_m"]["after"] < 0]
    assert under and len(report["not_reached"]) == len(under)
    assert all("under the floor after the edit" in line for line in report["not_reached"])
    # with --clearance the same swings are lifted instead
    lifted = edit_report(
        clean, edit_motion(clean, EditOptions(step_length_scale=0.5, clearance_m=0.02))
    )
    assert not any("under the floor" in line for line in lifted["not_reached"])
