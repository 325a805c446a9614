"""Plug-in Gait joint centres (issue 22): the chord function, the subject's widths read
from a C3D, the file's own model centres; synthetic Plug-in Gait trials made here from a
known walk whose knee axes are turned out of the walking plane."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pipeline.core.motion import clinical_angles_deg
from pipeline.exchange.importing import import_markers
from pipeline.exchange.lab_motion import LabOptions
from pipeline.exchange.labread import read_c3d_measures
from pipeline.exchange.marker_sets import (
    MARKER_DIAMETER_MM,
    PLUG_IN_GAIT,
    SubjectMeasures,
    chord_centre_mm,
)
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


def _pig_trial(walk, *, model: bool, wands: bool):
    """Plug-in Gait markers (mm, x forward, y up, z right) of the walk: Harrington's hip
    centres at the walk's hip, knee and ankle markers on turned axes."""
    pts = {k: 1000.0 * np.c_[v, np.zeros(len(v))] for k, v in walk.points().items()}
    width, depth = 200.0, 150.0
    ax, ay, az = -0.24 * depth - 9.9, -0.30 * width - 10.9, 0.33 * width + 7.3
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
            out[f"{p}THI"] = 0.5 * (hip + knee) + 80.0 * knee_axis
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


def test_subject_measures_read_from_the_c3d(tmp_path, walk):
    markers = _pig_trial(walk, model=False, wands=True)
    _write_c3d(tmp_path / "w.c3d", markers, walk.fps, WIDTHS)
    got = read_c3d_measures(tmp_path / "w.c3d")
    assert got == SubjectMeasures((KNEE_WIDTH,) * 2, (ANKLE_WIDTH,) * 2, DIAMETER)
    _write_c3d(tmp_path / "n.c3d", markers, walk.fps, {"LKNEEWIDTH": 90.0})
    got = read_c3d_measures(tmp_path / "n.c3d")
    assert got.knee_width_mm is None and got.marker_diameter_mm == MARKER_DIAMETER_MM
    assert not got.complete
    assert PLUG_IN_GAIT.centres(markers, got) == "markers"


def test_plugin_gait_centres_chord_model_and_markers(tmp_path, walk):
    """The chord function with the subject's widths recovers the knee angle the lateral
    markers miss when the knee axis is turned; the file's own centres are taken first."""
    _write_c3d(tmp_path / "chord.c3d", _pig_trial(walk, model=False, wands=True), walk.fps, WIDTHS)
    report, err = _knee_error_deg(tmp_path, walk, "chord.c3d")
    assert report["details"]["joint_centres"] == "chord"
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
