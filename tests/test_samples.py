"""The committed sample videos: format, defect, truth, and that the script regenerates them."""

import json

import numpy as np
import pytest

from pipeline.core.phases import stance_skate_m
from pipeline.core.terms import evaluate_rhs
from pipeline.formats.markers_io import read_markers
from pipeline.formats.motion_io import read_motion
from pipeline.formats.video import probe_video

from .conftest import SAMPLES, SHARED_TRC

VIDEOS = ("walk_scuff", "walk_clean", "swing_known")


@pytest.mark.parametrize("name", VIDEOS)
def test_sample_video_format(name):
    path = SAMPLES / f"{name}.mp4"
    assert path.stat().st_size < 3 * 2**20
    meta = probe_video(path)
    assert (meta["width"], meta["height"], meta["codec"]) == (960, 540, "h264")
    assert meta["fps"] == pytest.approx(60.0, rel=1e-3)
    truth = read_markers(SAMPLES / f"{name}_truth.csv")
    motion = read_motion(SAMPLES / f"{name}_motion.csv")
    assert truth.uv_px.shape[0] == motion.n_frames
    assert motion.time_s[-1] >= (4.0 if name.startswith("walk") else 3.9)
    assert 0.85 < (truth.status == 1).mean() < 1.0  # the far leg hides now and then
    film = json.loads((SAMPLES / f"{name}_film.json").read_text())
    assert film["mirrored"] == (name == "walk_clean")


def test_walk_scuff_toe_dips_in_every_swing():
    scuff = read_motion(SAMPLES / "walk_scuff_motion.csv")
    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    defect = json.loads((SAMPLES / "walk_scuff_defect.json").read_text())
    pts_s, pts_c = scuff.points(), clean.points()
    assert len(defect["swings"]) >= 6
    for swing in defect["swings"]:
        i0, i1 = (round(t * scuff.fps) for t in (swing["t0_s"], swing["t1_s"]))
        toe_s = pts_s[f"toe_{swing['side']}"][i0 : i1 + 1, 1]
        toe_c = pts_c[f"toe_{swing['side']}"][i0 : i1 + 1, 1]
        assert toe_s.min() <= -0.015 + 1e-9
        assert toe_c.min() > -0.005  # the clean gait clears the floor
    # overground: the hip advances at walking speed, the stance foot stays put
    speed = np.diff(scuff.hip_xy_m[[0, -1], 0])[0] / scuff.time_s[-1]
    assert 0.8 < speed < 1.6
    for walk in (clean, scuff):
        skate = stance_skate_m(walk.points(), walk.contact)
        assert skate.size > 100
        # the planted foot stands still, landings included (no frame slides 5 mm)
        assert np.mean(skate) < 0.0005 and np.max(skate) < 0.005


def test_swing_known_obeys_its_model():
    """Central second differences of the truth satisfy the JSON's equations between switches."""
    doc = json.loads((SAMPLES / "swing_known_model.json").read_text())
    motion = read_motion(SAMPLES / "swing_known_motion.csv")
    control = np.genfromtxt(SAMPLES / "swing_known_control.csv", delimiter=",", names=True)
    t = motion.time_s
    dt = t[1] - t[0]
    values = {}
    for dof in doc["dofs"]:
        q = motion.angle(dof)
        values[dof] = q
        values[f"{dof}_dot"] = np.gradient(q, dt)
        values[f"u_{dof}"] = control[f"u_{dof}"]
    switches = {
        round(p[0] / dt)
        for dof in doc["dofs"]
        for p in doc["dofs"][dof]["phases"][0]["control"]["levels"]
    }
    keep = np.array([all(abs(i - s) > 2 for s in switches) for i in range(len(t))])
    keep[:2] = keep[-2:] = False
    for dof, spec in doc["dofs"].items():
        rhs = [tuple(r) for r in spec["phases"][0]["rhs"]]
        predicted = evaluate_rhs(rhs, values)
        measured = np.gradient(values[f"{dof}_dot"], dt)
        err = np.abs(predicted - measured)[keep]
        assert np.median(err) < 0.05 * np.std(measured[keep]), dof


def test_samples_regenerate_from_the_script():
    if not SHARED_TRC.is_file():
        pytest.skip("../shared/data/opensim_subject01_walk1.trc not present")
    from pipeline.core.phases import SOLE_HEIGHT_RULE
    from pipeline.exchange.reference import reference_motion
    from pipeline.film.samples import WALK_SECONDS, swing_motion, walk_gaits
    from pipeline.formats.trc import read_trc

    reference = reference_motion(read_trc(SHARED_TRC), rule=SOLE_HEIGHT_RULE)
    clean, scuff, _ = walk_gaits(reference, seconds=WALK_SECONDS)
    for fresh, name in ((clean, "walk_clean"), (scuff, "walk_scuff")):
        committed = read_motion(SAMPLES / f"{name}_motion.csv")
        assert np.max(np.abs(committed.angles_rad - fresh.angles_rad)) < 1e-7
    swing, _ = swing_motion(clean.skeleton)
    committed = read_motion(SAMPLES / "swing_known_motion.csv")
    assert np.max(np.abs(committed.angles_rad - swing.angles_rad)) < 1e-7
