"""Plug-in Gait joint centres (issue 22): the chord function, the subject's widths read
from a C3D, the file's own model centres; synthetic Plug-in Gait trials made here from a
known walk whose knee axes are turned out of the walking plane."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pipeline.core.motion import clinical_angles_deg
from pipeline.exchange.importing import import_markers
from pipeline.exchange.joint_centres import MARKER_DIAMETER_MM, SubjectMeasures, chord_centre_mm
from pipeline.exchange.lab_motion import LabOptions
from pipeline.exchange.labread import read_c3d_measures
from pipeline.exchange.marker_sets import PLUG_IN_GAIT
from pipeline.formats.motion_io import read_motion

from .conftest import SAMPLES

#: The synthetic subject: knee and ankle widths, marker diameter, mm; the knee and ankle
#: axes turned this far out of the lateral direction (about the segment).
KNEE_WIDTH, ANKLE_WIDTH, DIAMETER, AXIS_TURN_DEG = 100.0, 60.0, 12.0, 15.0


@pytest.fixture(scope="module")
def walk():
    return read_motion(SAMPLES / "walk_clean_motion.csv")


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _axis(proximal, distal, side_sign):
    """A joint axis perpendicular to the segment ``proximal -> distal``, turned
    AXIS_TURN_DEG out of the lateral (+-z) direction."""
    along = _unit(proximal - distal)
    ahead = _unit(np.cross(along, [0.0, 0.0, 1.0]))  # in the walking plane, across the segment
    a = np.radians(AXIS_TURN_DEG)
    return side_sign * np.cos(a) * np.array([0.0, 0.0, 1.0]) + np.sin(a) * ahead


def test_chord_centre_recovers_the_joint():
    rng = np.random.default_rng(3)
    centre = rng.normal(size=(50, 3)) * 100
    proximal = centre + _unit(rng.normal(size=(50, 3))) * 400
    along = _unit(proximal - centre)
    axis = _unit(np.cross(along, rng.normal(size=(50, 3))))
    offset = 55.0
    marker = centre + offset * axis
    wand = 0.5 * (proximal + centre) + 80.0 * axis + 20.0 * along
    np.testing.assert_allclose(
        chord_centre_mm(proximal, marker, wand, offset_mm=offset), centre, atol=1e-9
    )


#: The synthetic subject's leg length, inter-ASIS and ASIS-trochanter distances, mm.
LEG, INTER_ASIS, ASIS_TROCHANTER = 880.0, 230.0, 65.0


def _davis_offsets_mm() -> tuple[float, float, float]:
    """Davis et al.'s hip centre from mid-ASIS (forward, up, lateral), mm, written out
    from the paper's constants (Vicon's Plug-in Gait reference)."""
    c, theta, beta = 0.115 * LEG - 15.3, 0.5, 0.314
    reach = ASIS_TROCHANTER + DIAMETER / 2
    forward = c * np.cos(theta) * np.sin(beta) - reach * np.cos(beta)
    up = -c * np.cos(theta) * np.cos(beta) - reach * np.sin(beta)
    return forward, up, INTER_ASIS / 2 - c * np.sin(theta)


def _pig_trial(walk, *, model: bool, wands: bool, medial_thigh_wands: bool = False):
    """Plug-in Gait markers (mm, x forward, y up, z right) of the walk: Davis's hip
    centres at the walk's hip, knee and ankle markers on turned axes (the thigh wands
    on the inside of the thigh with ``medial_thigh_wands``)."""
    pts = {k: 1000.0 * np.c_[v, np.zeros(len(v))] for k, v in walk.points().items()}
    width, depth = INTER_ASIS, 150.0
    ax, ay, az = _davis_offsets_mm()
    ax, ay, az = float(ax), float(ay), abs(float(az))
    origin = pts["hip"] - [ax, ay, 0.0]
    half = np.array([0.0, 0.0, width / 2])
    out = {
        "LASI": origin - half,
        "RASI": origin + half,
        "LPSI": origin - [depth, 0.0, 40.0],
        "RPSI": origin - [depth, 0.0, -40.0],
    }
    for s, sign in (("l", -1.0), ("r", 1.0)):
        p = s.upper()
        lateral = [0.0, 0.0, sign * az]
        hip, knee, ankle = (
            pts["hip"] + lateral,
            pts[f"knee_{s}"] + lateral,
            pts[f"ankle_{s}"] + lateral,
        )
        knee_axis, ankle_axis = _axis(hip, knee, sign), _axis(knee, ankle, sign)
        out[f"{p}KNE"] = knee + 0.5 * (KNEE_WIDTH + DIAMETER) * knee_axis
        out[f"{p}ANK"] = ankle + 0.5 * (ANKLE_WIDTH + DIAMETER) * ankle_axis
        out[f"{p}HEE"], out[f"{p}TOE"] = pts[f"heel_{s}"] + lateral, pts[f"toe_{s}"] + lateral
        if wands:
            wand_side = -1.0 if medial_thigh_wands else 1.0
            out[f"{p}THI"] = 0.5 * (hip + knee) + wand_side * 80.0 * knee_axis
            out[f"{p}TIB"] = 0.5 * (knee + ankle) + 80.0 * ankle_axis
        if model:
            out[f"{p}FEP"], out[f"{p}FEO"], out[f"{p}TIO"] = hip, knee, ankle
    return out


def _write_c3d(path, markers: dict, rate_hz: float, processing: dict):
    import c3d

    names = list(markers)
    writer = c3d.Writer(point_rate=rate_hz, point_units="mm  ")
    n = len(next(iter(markers.values())))
    frames = []
    for i in range(n):
        pts = np.zeros((len(names), 5), np.float32)
        pts[:, :3] = [markers[k][i] for k in names]
        frames.append((pts, np.zeros((0, 0), np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(names)
    group = writer.get_create("PROCESSING")
    for key, value in processing.items():
        group.add(key, "", 4, "<f", float(value))
    with open(path, "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data"
        writer.write(fh)


def _knee_error_deg(tmp_path, walk, name, **options) -> tuple[dict, float]:
    report = import_markers(tmp_path / name, tmp_path / name.replace(".", "_"), **options)
    motion = read_motion(tmp_path / name.replace(".", "_") / "motion.csv")
    ours, truth = clinical_angles_deg(motion), clinical_angles_deg(walk)
    err = max(
        float(np.max(np.abs(ours[f"knee_flexion_{s}"] - truth[f"knee_flexion_{s}"]))) for s in "lr"
    )
    return report, err


WIDTHS = {
    "LKNEEWIDTH": KNEE_WIDTH,
    "RKNEEWIDTH": KNEE_WIDTH,
    "LANKLEWIDTH": ANKLE_WIDTH,
    "RANKLEWIDTH": ANKLE_WIDTH,
    "MARKERDIAMETER": DIAMETER,
}
SUBJECT = {
    **WIDTHS,
    "LLEGLENGTH": LEG,
    "RLEGLENGTH": LEG,
    "INTERASISDISTANCE": INTER_ASIS,
    "LASISTROCANTERDISTANCE": ASIS_TROCHANTER,
    "RASISTROCANTERDISTANCE": ASIS_TROCHANTER,
}


def test_subject_measures_read_from_the_c3d(tmp_path, walk):
    markers = _pig_trial(walk, model=False, wands=True)
    _write_c3d(tmp_path / "w.c3d", markers, walk.fps, WIDTHS)
    got = read_c3d_measures(tmp_path / "w.c3d")
    assert got == SubjectMeasures(
        (KNEE_WIDTH,) * 2, (ANKLE_WIDTH,) * 2, DIAMETER, marker_diameter_given=True
    )
    _write_c3d(tmp_path / "s.c3d", markers, walk.fps, {**SUBJECT, "INTERASISDISTANCE": 0.0})
    got = read_c3d_measures(tmp_path / "s.c3d")
    assert got.leg_length_mm == (LEG, LEG) and got.asis_trochanter_mm == (ASIS_TROCHANTER,) * 2
    assert got.inter_asis_mm is None  # Vicon's 0: not measured
    _write_c3d(tmp_path / "n.c3d", markers, walk.fps, {"LKNEEWIDTH": 90.0})
    got = read_c3d_measures(tmp_path / "n.c3d")
    assert got.knee_width_mm is None and got.marker_diameter_mm == MARKER_DIAMETER_MM
    assert not got.complete
    assert PLUG_IN_GAIT.centres(markers, got) == "markers"


def test_plugin_gait_centres_chord_model_and_markers(tmp_path, walk):
    """The chord function with the subject's widths recovers the knee angle the lateral
    markers miss when the knee axis is turned; the file's own centres are taken first."""
    _write_c3d(tmp_path / "chord.c3d", _pig_trial(walk, model=False, wands=True), walk.fps, SUBJECT)
    report, err = _knee_error_deg(tmp_path, walk, "chord.c3d")
    assert report["details"]["joint_centres"] == "chord"
    assert "leg length the subject's" in report["details"]["hip_joint_centre"]
    assert report["details"]["chord_wands"]["knee_l"] == "LTHI"
    assert err < 0.05
    _write_c3d(tmp_path / "bare.c3d", _pig_trial(walk, model=False, wands=True), walk.fps, {})
    report, err = _knee_error_deg(tmp_path, walk, "bare.c3d")
    assert report["details"]["joint_centres"] == "markers"
    assert err > 1.0  # the turned axis puts the lateral markers off the joints
    model = _pig_trial(walk, model=True, wands=False)
    model["LKNE"] = model["LKNE"] + [30.0, 0.0, 0.0]  # a marker the model's centres ignore
    _write_c3d(tmp_path / "model.c3d", model, walk.fps, {})
    report, err = _knee_error_deg(tmp_path, walk, "model.c3d")
    assert report["details"]["joint_centres"] == "model"
    assert "upright" in report["details"]["trunk"]
    assert err < 0.05
    report, err = _knee_error_deg(
        tmp_path, walk, "model.c3d", options=LabOptions(file_centres=False)
    )
    assert report["details"]["joint_centres"] == "markers" and err > 1.0


def test_chord_with_a_thigh_wand_inside_the_thigh(tmp_path, walk):
    """A thigh wand on the inside of the thigh puts the chord's knee centre outside the
    knee (lateral of its marker, the joint's mirror image): the pelvis's ASIS-to-ASIS
    axis stands in for the wand, said in the report, and the knee angle is then closer
    to the truth than the lateral markers' (the true axis is turned AXIS_TURN_DEG from
    the pelvis's). Without the subject's leg length and ASIS distances, Davis's
    regression takes them from the markers and says so."""
    trial = _pig_trial(walk, model=False, wands=True, medial_thigh_wands=True)
    _write_c3d(tmp_path / "inside.c3d", trial, walk.fps, SUBJECT)
    report, err = _knee_error_deg(tmp_path, walk, "inside.c3d")
    assert report["details"]["joint_centres"] == "chord"
    wands = report["details"]["chord_wands"]
    assert all(wands[f"knee_{s}"].startswith("the pelvis's ASIS-to-ASIS axis") for s in "lr")
    assert (wands["ankle_l"], wands["ankle_r"]) == ("LTIB", "RTIB")
    _write_c3d(tmp_path / "lateral.c3d", trial, walk.fps, {})
    _, err_markers = _knee_error_deg(tmp_path, walk, "lateral.c3d")
    assert err < err_markers
    _write_c3d(tmp_path / "widths.c3d", trial, walk.fps, WIDTHS)
    report, _ = _knee_error_deg(tmp_path, walk, "widths.c3d")
    hip = report["details"]["hip_joint_centre"]
    assert "leg length ASIS -> knee -> ankle markers" in hip
    assert "inter-ASIS distance the ASIS markers" in hip
