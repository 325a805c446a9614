"""Real gait-lab files of ``../shared/data/lab/`` (skipped when absent): the Vicon
Plug-in Gait trials against the file's own model outputs and force plates."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pipeline.core.cycles import events_double_support
from pipeline.core.motion import clinical_angles_deg
from pipeline.exchange.importing import import_markers
from pipeline.exchange.joint_centres import chord_centre_mm
from pipeline.exchange.lab_motion import LabOptions
from pipeline.exchange.labread import read_c3d_events, read_c3d_measures, read_marker_file
from pipeline.exchange.marker_sets import PLUG_IN_GAIT
from pipeline.formats.motion_io import read_motion

from .conftest import REPO

LAB = REPO.parent / "shared" / "data" / "lab"

#: Per file and joint-centre source: the largest knee RMS, knee-peak and thigh-range
#: differences against Vicon over both legs, degrees (README / RESULTS).
AGAINST_VICON = {
    ("pig_lower_walk.c3d", "model"): (1.0, 1.9, 1.1),
    ("pig_lower_walk.c3d", "chord"): (2.0, 2.3, 2.1),
    ("pig_walk_HC055A09.c3d", "model"): (0.7, 0.9, 1.4),
    ("pig_walk_HC055A09.c3d", "chord"): (2.1, 1.4, 1.4),
}
#: Per file, the wand each knee's chord takes from the markers alone: pig_lower's thigh
#: wands stand in front of the thigh (the chord's centre would lie outside the knee),
#: so the pelvis's axis stands in for them (README / RESULTS).
CHORD_WANDS = {
    "pig_lower_walk.c3d": ("the pelvis's ASIS-to-ASIS axis", "LTIB", "RTIB"),
    "pig_walk_HC055A09.c3d": ("LTHI", "RTHI", "LTIB", "RTIB"),
}
#: Per file, the largest distance, mm, of Davis et al.'s hip joint centres (the file's
#: subject parameters) from the file's own Plug-in Gait ones (``LFEP``, ``RFEP``).
DAVIS_HIP_MM = {"pig_lower_walk.c3d": 2.3, "pig_walk_HC055A09.c3d": 0.01}
#: ... and the least median distance of Harrington et al.'s on the same markers, mm.
HARRINGTON_MM = {"pig_lower_walk.c3d": 34.0, "pig_walk_HC055A09.c3d": 17.0}
#: Per file: the largest median distance, mm, of the knee centres built from the
#: markers from the file's own, and the least of the plain chord with the thigh wand
#: (pig_lower: the pelvis's axis stands in for the wands; HC055A09: it is that chord).
CHORD_KNEE_MM = {"pig_lower_walk.c3d": (6.0, 100.0), "pig_walk_HC055A09.c3d": (4.0, 0.0)}


@pytest.mark.parametrize(("name", "centres"), sorted(AGAINST_VICON))
def test_plugin_gait_against_vicon(name, centres, tmp_path):
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path, options=LabOptions(file_centres=centres == "model"))
    details = report["details"]
    assert details["marker_set"].startswith("Plug-in Gait")
    assert details["joint_centres"] == centres
    lower = name == "pig_lower_walk.c3d"
    assert ("upright" in details["trunk"]) == lower
    lab = read_marker_file(path)
    motion = read_motion(tmp_path / "motion.csv")
    ours = clinical_angles_deg(motion)
    rms_max, peak_max, range_max = (x + 0.05 for x in AGAINST_VICON[name, centres])
    for s, p in (("l", "L"), ("r", "R")):
        knee = lab.xyz[:, lab.names.index(f"{p}KneeAngles"), 0]
        thigh = (
            lab.xyz[:, lab.names.index(f"{p}HipAngles"), 0]
            - lab.xyz[:, lab.names.index(f"{p}PelvisAngles"), 0]
        )
        assert motion.n_frames == len(knee)  # the trial is not cut: frame k is frame k
        rms = np.sqrt(np.nanmean((ours[f"knee_flexion_{s}"] - knee) ** 2))
        assert rms <= rms_max
        assert np.max(ours[f"knee_flexion_{s}"]) == pytest.approx(np.nanmax(knee), abs=peak_max)
        assert np.ptp(ours[f"hip_flexion_{s}"]) == pytest.approx(
            np.nanmax(thigh) - np.nanmin(thigh), abs=range_max
        )
    if lower:
        np.testing.assert_allclose(motion.angle("trunk"), np.pi / 2, atol=1e-9)
    if centres == "chord":
        assert details["hip_joint_centre"].startswith("Davis et al. 1991")
        took = details["chord_wands"]
        knees = {took["knee_l"].split(" (")[0], took["knee_r"].split(" (")[0]}
        assert knees <= set(CHORD_WANDS[name])
        assert {took["ankle_l"], took["ankle_r"]} <= set(CHORD_WANDS[name])


def _markers_of(name: str):
    """A lab file's marker getter (label -> (n_frames, 3) mm, None if absent) and its
    subject's measures; skips the test when the file is absent."""
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    lab = read_marker_file(path)

    def get(label):
        return lab.xyz[:, lab.names.index(label)] if label in lab.names else None

    return get, read_c3d_measures(path)


@pytest.mark.parametrize("name", sorted(DAVIS_HIP_MM))
def test_davis_hip_centres_against_vicon(name):
    """Davis et al.'s regression with the file's subject parameters lands on the hip
    centres the lab's own model wrote (Harrington's, on the same markers, over 17-34 mm
    off)."""
    get, measures = _markers_of(name)
    hips = PLUG_IN_GAIT.hips_mm(get, centres="chord", measures=measures)
    harrington = replace(PLUG_IN_GAIT, hip_regression="harrington").hips_mm(
        get, centres="chord", measures=measures
    )
    for hip, other, label in zip(hips, harrington, ("LFEP", "RFEP"), strict=True):
        off = np.linalg.norm(hip - get(label), axis=-1)
        assert np.nanmax(off) <= DAVIS_HIP_MM[name]
        assert np.nanmedian(np.linalg.norm(other - get(label), axis=-1)) > HARRINGTON_MM[name]


@pytest.mark.parametrize("name", sorted(CHORD_KNEE_MM))
def test_chord_knee_centres_against_vicon(name):
    """The knee centres the import builds from the markers (Davis's hips, the chord
    function) against the file's own (``LFEO``, ``RFEO``), median over the trial, mm;
    on pig_lower the chord with its thigh wands would put them outside the knee."""
    get, measures = _markers_of(name)
    points, _, _ = PLUG_IN_GAIT.points_m(get, centres="chord", measures=measures)
    hips = PLUG_IN_GAIT.hips_mm(get, centres="chord", measures=measures)
    most, wand_off = CHORD_KNEE_MM[name]
    for k, (s, p) in enumerate((("l", "L"), ("r", "R"))):
        truth = get(f"{p}FEO")
        off = np.nanmedian(np.linalg.norm(1000.0 * points[f"knee_{s}"] - truth, axis=-1))
        assert off <= most
        width = 0.5 * measures.knee_width_mm[k] + 0.5 * measures.marker_diameter_mm
        plain = chord_centre_mm(hips[k], get(f"{p}KNE"), get(f"{p}THI"), offset_mm=width)
        assert np.nanmedian(np.linalg.norm(plain - truth, axis=-1)) > wand_off


@pytest.mark.parametrize("name", ["pig_walk_HC055A09.c3d", "pig_lower_walk.c3d"])
def test_c3d_event_times_count_from_the_captures_frame_one(name):
    """The EVENT group's times, less (first_frame - 1) / rate, fall in the first frame
    of the trial where Vicon's own ground reaction force on that foot is non-zero (its
    force plates), which the other reading (less first_frame / rate) misses by a frame."""
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    lab = read_marker_file(path)
    assert len(lab.names) == lab.xyz.shape[1] == len(set(lab.names))  # LABELS2 read too
    events = read_c3d_events(path)
    checked = 0
    for s, p in (("l", "L"), ("r", "R")):
        force = lab.xyz[:, lab.names.index(f"{p}GroundReactionForce")]
        loaded = np.flatnonzero(np.isfinite(force).all(1) & (np.linalg.norm(force, axis=1) > 0))
        for t in events[f"heel_strike_{s}"]:
            first = loaded[loaded >= round(t * lab.rate_hz) - 5]
            if first.size == 0 or first[0] > t * lab.rate_hz + 5:
                continue  # a strike off the force plates
            assert first[0] / lab.rate_hz <= t + 1e-4 < (first[0] + 1) / lab.rate_hz
            checked += 1
    assert checked >= 2


@pytest.mark.parametrize("name", ["pig_walk_HC055A09.c3d", "pig_lower_walk.c3d"])
def test_the_feet_events_meet_the_force_plates(name, tmp_path):
    """The events the feet give (``phases.LAB_RULE``, the file's own events not used)
    against Vicon's ground reaction force under each foot: every strike on a plate
    within a frame of its first loaded frame, every toe off within a frame of the
    first frame after its last loaded one."""
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path)
    feet = report["events_source"]["detected_events"]
    lab = read_marker_file(path)
    checked = 0
    for s, p in (("l", "L"), ("r", "R")):
        force = lab.xyz[:, lab.names.index(f"{p}GroundReactionForce")]
        loaded = np.isfinite(force).all(1) & (np.linalg.norm(force, axis=1) > 0)
        change = np.diff(loaded.astype(int))
        for kind, frames in (
            ("heel_strike", np.flatnonzero(change == 1) + 1),
            ("toe_off", np.flatnonzero(change == -1) + 1),
        ):
            ours = np.round(np.asarray(feet[f"{kind}_{s}"]) * lab.rate_hz)
            for frame in frames:
                assert np.min(np.abs(ours - frame)) <= 1, (kind, s, frame, ours)
                checked += 1
    assert checked >= 4


def test_the_lower_body_trials_double_support_is_its_own(tmp_path):
    """pig_lower's 26-27 % double support (over issue 22's 15-25 % for normal walks) is
    the trial's: its own EVENT group alone gives 26.6 % over its two whole cycles, and
    the feet's events, each within a frame of the file's, give it within a point."""
    path = LAB / "pig_lower_walk.c3d"
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    source = import_markers(path, tmp_path)["events_source"]
    assert source["double_support_fraction_file"] == pytest.approx(0.266, abs=0.001)
    assert source["max_abs_difference_ms"] <= 10.0 + 1e-3
    feet = source["double_support_fraction_detected"]
    assert feet == pytest.approx(source["double_support_fraction_file"], abs=0.01)


#: Per file: the double support the phases give, and the share of Zeni et al.'s events
#: alone over their whole cycles (README / RESULTS), fractions.
DOUBLE_SUPPORT = {
    "pig_walk_HC055A09.c3d": (0.153, 0.292),
    "walk_no_toe_joint.bvh": (0.156, 0.283),
    "opensim_moco_markers_walk.trc": (0.368, 0.364),
}


@pytest.mark.parametrize("name", sorted(DOUBLE_SUPPORT))
def test_double_support_per_walk(name, tmp_path):
    """Issue 22's 15-25 % holds on HC055A09 and the no-toe BVH and not on the Moco walk,
    whose 36.8 % Zeni et al.'s independent events give within a point (36.4 %)."""
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path)
    phases, zeni = DOUBLE_SUPPORT[name]
    assert report["double_support_fraction"] == pytest.approx(phases, abs=0.001)
    assert events_double_support(report["events_check"]["events"]) == pytest.approx(zeni, abs=0.001)


def test_force_plates_give_pig_lowers_double_support(tmp_path):
    """pig_lower's own ground reaction forces (Vicon's, one whole stance per foot on
    the plates) against the strides of the phases' events (its EVENT group's, on the
    frames): stance 61.3 % (left) and 65.7 % (right) of the stride, a double support of
    27.0 % of the cycle, outside issue 22's 15-25 % by the trial's own forces, not by a
    marker rule (RESULTS)."""
    path = LAB / "pig_lower_walk.c3d"
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    lab, events = read_marker_file(path), import_markers(path, tmp_path)["events"]
    share = {}
    for s, p in (("l", "L"), ("r", "R")):
        force = lab.xyz[:, lab.names.index(f"{p}GroundReactionForce")]
        loaded = np.flatnonzero(np.isfinite(force).all(1) & (np.linalg.norm(force, axis=1) > 0))
        assert np.all(np.diff(loaded) == 1)  # one stance on the plates
        stance_s = (loaded[-1] + 1 - loaded[0]) / lab.rate_hz
        share[s] = stance_s / float(np.mean(np.diff(events[f"heel_strike_{s}"])))
    assert share["l"] == pytest.approx(0.613, abs=0.001)
    assert share["r"] == pytest.approx(0.657, abs=0.001)
    assert share["l"] + share["r"] - 1 == pytest.approx(0.270, abs=0.001)
