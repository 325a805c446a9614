"""Tracking against the virtual camera's truth (sample videos and fresh films)."""

import json

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.film import FilmOptions, film_motion
from pipeline.markers_io import FILLED, MEASURED, read_markers
from pipeline.motion_io import read_motion
from pipeline.track import track_video
from pipeline.video import VideoWriter

from .conftest import SAMPLES


def _score(video, out_dir):
    stem = str(video)[:-4]
    px = json.loads(open(f"{stem}_film.json").read())["px_per_m"]
    report = track_video(video, out_dir, px_per_m=px, overlay=False)
    truth = read_markers(f"{stem}_truth.csv")
    tracked = read_markers(out_dir / "markers.csv")
    err = np.linalg.norm(tracked.uv_px - truth.uv_px, axis=-1)
    visible = (truth.status == MEASURED) & (tracked.status == MEASURED)
    filled = tracked.status == FILLED
    m, t = read_motion(out_dir / "motion.csv"), read_motion(f"{stem}_motion.csv")
    d = (np.degrees(m.angles_rad - t.angles_rad) + 180) % 360 - 180
    return report, truth, tracked, err, visible, filled, m, t, d


def test_walk_scuff_against_truth(tmp_path):
    report, truth, tracked, err, visible, filled, m, t, d = _score(
        SAMPLES / "walk_scuff.mp4", tmp_path
    )
    seen = truth.status == MEASURED
    # nearly every visible disc is measured (partly hidden ones are dropped and filled)
    assert visible.sum() >= 0.97 * seen.sum()
    assert np.all(tracked.status[seen] != -1)
    rms = np.sqrt(np.mean(err[visible] ** 2))
    assert rms <= 0.6  # measured 0.515 px (issue 3 aims at 0.5)
    assert np.percentile(err[visible], 99) <= 1.5
    assert err[tracked.status == MEASURED].max() < 8  # no marker carries another's name
    assert np.sqrt(np.mean(err[filled] ** 2)) <= 3.0
    assert np.all(np.sqrt(np.mean(d**2, axis=0)) <= 1.0)
    for seg, length in m.skeleton.segment_lengths_m.items():
        assert length == pytest.approx(t.skeleton.segment_lengths_m[seg], rel=0.02)
    for key, times in t.events.items():
        found = np.asarray(m.events[key])
        assert len(found) == len(times)
        assert np.max(np.abs(found - times)) <= 2.01 / 60
    assert report["direction"] == "left-to-right"


def test_fresh_film_other_size_noise_direction(tmp_path):
    short = read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 150)
    video = tmp_path / "clip.mp4"
    film_motion(
        short,
        video,
        options=FilmOptions(width=640, height=360, noise_dn=4.0, seed=11, direction="rtl"),
    )
    report, _, tracked, err, visible, _, _, _, d = _score(video, tmp_path / "out")
    assert report["direction"] == "right-to-left (mirrored)"
    assert np.sqrt(np.mean(err[visible] ** 2)) <= 0.6
    assert err[tracked.status == MEASURED].max() < 8
    assert np.all(np.sqrt(np.mean(d**2, axis=0)) <= 1.0)


def test_track_cli_outputs_and_bad_input(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(["track", str(SAMPLES / "swing_known.mp4"), "-o", str(out), "--height-m", "1.8"]) == 0
    )
    for name in (
        "markers.csv",
        "markers.trc",
        "motion.csv",
        "motion.json",
        "overlay.mp4",
        "track_report.json",
    ):
        assert (out / name).is_file(), name
    report = json.loads((out / "track_report.json").read_text())
    assert report["markers"]["knee_l"]["missing"] + report["markers"]["knee_l"]["filled"] > 0
    capsys.readouterr()
    # not a video, no markers, malformed config: exit 2, one line, nothing written
    blank = tmp_path / "blank.mp4"
    with VideoWriter(blank, width=64, height=64, fps=10) as w:
        for _ in range(5):
            w.write(np.full((64, 64, 3), 128, np.uint8))
    bad_cfg = tmp_path / "c.toml"
    bad_cfg.write_text("colours = [1")
    for args in (
        ["track", str(tmp_path / "c.toml"), "-o", str(tmp_path / "x1"), "--height-m", "1.7"],
        ["track", str(blank), "-o", str(tmp_path / "x2"), "--height-m", "1.7"],
        [
            "track",
            str(SAMPLES / "walk_scuff.mp4"),
            "-o",
            str(tmp_path / "x3"),
            "--height-m",
            "1.7",
            "--config",
            str(bad_cfg),
        ],
    ):
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, err
    assert not any((tmp_path / d).exists() for d in ("x1", "x2", "x3"))
