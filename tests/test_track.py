"""Tracking against the virtual camera's truth (sample videos and fresh films)."""

import json

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.film.filming import FilmOptions, film_motion
from pipeline.formats.markers_io import FILLED, MEASURED, read_markers
from pipeline.formats.motion_io import read_motion
from pipeline.formats.video import VideoWriter, iter_frames
from pipeline.track import track_video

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


# the sample films' figures as benchmarks/RESULTS.md prints them (track_accuracy.py),
# plus half their last digit: RMS, p99, filled RMS (px), the worst segment (deg), and
# visible discs reported neither measured nor filled (swing_known: two, each in the frame
# it emerges partly from behind the other leg at the clip's start, with nothing before)
SAMPLE_FIGURES = {
    "walk_scuff": (0.2865, 0.775, 0.595, 0.615, 0),
    "swing_known": (0.2605, 0.995, 1.6275, 0.515, 2),  # one leg swinging, one standing
}


@pytest.mark.parametrize("name", sorted(SAMPLE_FIGURES))
def test_sample_film_against_truth(name, tmp_path):
    report, truth, tracked, err, visible, filled, m, t, d = _score(
        SAMPLES / f"{name}.mp4", tmp_path
    )
    rms_px, p99_px, filled_px, angle_deg, unreported = SAMPLE_FIGURES[name]
    seen = truth.status == MEASURED
    # nearly every visible disc is measured (partly hidden ones are dropped and filled)
    assert visible.sum() >= 0.97 * seen.sum()
    assert (tracked.status[seen] == -1).sum() <= unreported
    assert np.sqrt(np.mean(err[visible] ** 2)) <= rms_px
    assert np.percentile(err[visible], 99) <= p99_px
    assert err[tracked.status == MEASURED].max() < 8  # no marker carries another's name
    assert np.sqrt(np.mean(err[filled] ** 2)) <= filled_px
    assert np.all(np.sqrt(np.mean(d**2, axis=0)) <= angle_deg)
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
    # not a video, no markers, malformed config, two frames: exit 2, one line, nothing
    # written
    blank = tmp_path / "blank.mp4"
    with VideoWriter(blank, width=64, height=64, fps=10) as w:
        for _ in range(10):
            w.write(np.full((64, 64, 3), 128, np.uint8))
    short = tmp_path / "short.mp4"
    with VideoWriter(short, width=960, height=540, fps=60) as w:
        for _, (_, frame) in zip(range(2), iter_frames(SAMPLES / "walk_scuff.mp4"), strict=False):
            w.write(frame)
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
        ["track", str(short), "-o", str(tmp_path / "x5"), "--height-m", "1.7"],
    ):
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, err
    assert "2 frame(s)" in err[0]  # said as it is, not as markers not found
    assert not any((tmp_path / d).exists() for d in ("x1", "x2", "x3", "x5"))
    # the same refusal from a real process: exit 2, not an abort at exit (a short
    # video ends while its colour tables are still being built in a thread)
    import subprocess
    import sys

    cmd = ["track", str(blank), "-o", str(tmp_path / "x4"), "--height-m", "1.7"]
    run = subprocess.run(
        [sys.executable, "-m", "pipeline.app.cli", *cmd],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr


def test_sub_frame_copies_merged_at_mid_exposure():
    """A fast foot shot in three sub-frames: each disc shows as three faint copies a
    gap apart (detected as separate blobs); each chain becomes one measurement at the
    middle copy, within 0.3 px. A still foot's discs (no shared step) stay as they are."""
    import cv2

    from pipeline.track.copies import copy_count, merge_copies
    from pipeline.track.detect import ColourModel, detect_markers

    model = ColourModel.from_rgb("m", (230, 40, 200))
    centres = np.array([[200.0, 150.0], [224.0, 166.0], [160.0, 178.0]])  # ankle, heel, toe
    steps = np.array([[16.0, -2.0], [15.0, -3.5], [17.0, -1.0]])  # rotation: each its own
    # each copy is a third of the exposure, over a dark shoe (grey 40)
    cover = np.zeros((300, 400))
    for c, s in zip(centres, steps, strict=True):
        for j in (-1, 0, 1):
            copy = np.zeros_like(cover)
            centre = tuple(np.rint((c + j * s) * 8).astype(int).tolist())
            cv2.circle(copy, centre, 5 * 8, 1.0, -1, cv2.LINE_AA, shift=3)
            cover += copy / 3.0
    colour, grey = np.array([230.0, 40.0, 200.0]), np.full(3, 40.0)
    frame = (grey * (1 - cover[..., None]) + colour * cover[..., None]).round()
    rows = detect_markers(frame.astype(np.uint8), [model])["m"]
    assert len(rows) == 9  # every copy is a blob of its own
    merged = merge_copies(rows, disc_px=10.0)
    assert len(merged) == 3
    # a clip of such frames has three copies per disc; chains of four are not merged
    assert copy_count([rows] * 5, disc_px=10.0) == 3
    assert len(merge_copies(rows, disc_px=10.0, copies=2)) == len(rows)
    d = np.linalg.norm(merged[:, None, :2] - centres[None], axis=-1).min(axis=0)
    assert d.max() <= 0.3, d
    # the same discs still (the middle copies only, fully exposed), with the knee
    sharp = np.zeros_like(cover)
    for c in [*centres, (190.0, 60.0)]:
        cv2.circle(
            sharp,
            tuple(np.rint(np.asarray(c) * 8).astype(int).tolist()),
            5 * 8,
            1.0,
            -1,
            cv2.LINE_AA,
            shift=3,
        )
    still = (grey * (1 - sharp[..., None]) + colour * sharp[..., None]).round()
    rows = detect_markers(still.astype(np.uint8), [model])["m"]
    assert len(rows) == 4
    assert np.array_equal(merge_copies(rows, disc_px=10.0), rows)
    assert copy_count([rows] * 5, disc_px=10.0) is None


@pytest.mark.parametrize("walk", ["overground", "treadmill"])
def test_ground_line_of_a_tilted_camera(walk):
    """The floor's tilt in the image (a camera rolled by 3 deg: slope 0.0524) from the
    sole markers, heels and toes resting at their own heights, a foot swinging
    through low, the heel rising before toe-off (on a treadmill the tilt comes from
    the toes the belt carries), the far foot resting 3 px higher: within 0.004 of the
    truth, a level floor level within 0.002; the ground's height between the heels'
    and the toes' rest."""
    from pipeline.track.postprocess import ground_line

    rng = np.random.default_rng(3)
    n, fps = 240, 60.0
    t = np.arange(n) / fps
    for slope in (np.tan(np.radians(3.0)), 0.0):
        v_rows, u_rows = [], []
        for kind_height in (12.0, 4.0):  # heel marker above toe marker on the shoe, px
            for side in (0.0, 0.5):  # the two feet, half a stride apart
                phase = (t / 1.1 + side) % 1.0  # stance for the first 60 %
                stance = phase < 0.6
                if walk == "treadmill":  # the belt carries the foot back, 4 px/frame
                    u = 500.0 - 4.0 * fps * 1.1 * np.where(stance, phase, 0.6 - (phase - 0.6) * 1.5)
                else:  # planted at its step's place, then a stride forward
                    step = np.floor(t / 1.1 + side)
                    u = 100.0 + 260.0 * step + np.where(stance, 0.0, 260.0 * (phase - 0.6) / 0.4)
                lift = np.where(stance, 0.0, 40.0 * np.sin(np.pi * (phase - 0.6) / 0.4))
                if kind_height > 10:  # the heel rises over the last fifth of stance
                    lift = lift + np.where(stance & (phase > 0.48), 60.0 * (phase - 0.48), 0.0)
                # the far foot rests higher in the image (it stands farther away)
                far = 3.0 if side else 0.0
                v = 400.0 - kind_height - far - lift + slope * u + rng.normal(0, 0.2, n)
                v_rows.append(v)
                u_rows.append(u + rng.normal(0, 0.2, n))
        a, b = ground_line(np.array(v_rows), np.array(u_rows), kinds=(0, 0, 1, 1), belt_kind=1)
        assert abs(b - slope) <= (0.004 if slope else 0.002), (walk, slope, b)
        assert 400.0 - 12.0 - 3.0 - 0.5 <= a <= 400.0 - 4.0 + 0.5


def test_a_large_discs_satellite_is_part_of_it():
    """In a 4K picture a large disc's rim or chroma bleed can be found as a blob of its
    own beside it (area 60 against 764, 17 px from a 31-px disc's centre): it is part
    of the disc, not a second candidate (rival labellings with it made the sample film at
    4K warn of ambiguous labels in 17 % of frames). A small disc apart from it, and a
    like-sized one touching it, stay."""
    from pipeline.track.detect import _distinct

    disc = [3376.8, 755.2, 764.0, 1.0, 27.6]
    rows = np.array(
        [
            disc,
            [3378.8, 772.6, 60.0, 1.0, 27.0],  # its satellite
            [3376.8, 820.0, 60.0, 1.0, 27.0],  # a small disc 65 px away
            [3406.0, 755.2, 700.0, 1.0, 27.0],  # a like-sized disc touching it
        ]
    )
    kept = _distinct(rows)
    assert len(kept) == 3 and not any(np.allclose(r[:2], [3378.8, 772.6]) for r in kept)
