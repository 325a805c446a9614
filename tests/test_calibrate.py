"""Lens calibration from a synthetic checkerboard video with known intrinsics."""

import json

import cv2
import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.formats.calibration_io import read_calibration
from pipeline.formats.video import VideoWriter
from pipeline.track.calibrate import board_points, undistort_pixels

from .conftest import SAMPLES

K = np.array([[820.0, 0.0, 478.0], [0.0, 820.0, 272.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.18, 0.06, 0.0, 0.0, 0.0])
PATTERN, SQUARE = (9, 6), 0.03


def board_video(path, n=24, seed=3, frontal=(0.0, 0.0, 0.0)):
    """A 10 x 7 square board in ``n`` poses, drawn through the distorting camera; the
    first (``frontal``, a rotation vector) faces it more squarely than any other."""
    rng = np.random.default_rng(seed)
    # every square's corners (the inner corners plus the outer border), board frame
    cols, rows = PATTERN[0] + 1, PATTERN[1] + 1
    grid = np.mgrid[-1:cols, -1:rows].T.reshape(-1, 2).astype(float) * SQUARE
    obj = np.hstack([grid, np.zeros((len(grid), 1))])
    with VideoWriter(path, width=960, height=544, fps=10, crf=12) as writer:
        for k in range(n):
            rvec = np.asarray(frontal, float) if k == 0 else rng.normal(0, 0.25, 3)
            while k and np.linalg.norm(rvec) < 0.2:  # the others more oblique
                rvec = rng.normal(0, 0.25, 3)
            tvec = np.array(
                [rng.uniform(-0.12, 0.02), rng.uniform(-0.1, 0.0), rng.uniform(0.7, 1.0)]
            )
            img = np.full((544, 960, 3), 255, np.uint8)
            px, _ = cv2.projectPoints(obj, rvec, tvec, K, DIST)
            px = px.reshape(rows + 1, cols + 1, 2)
            for i in range(rows):
                for j in range(cols):
                    if (i + j) % 2 == 0:
                        quad = np.array([px[i, j], px[i, j + 1], px[i + 1, j + 1], px[i + 1, j]])
                        cv2.fillConvexPoly(
                            img,
                            np.round(quad * 16).astype(np.int32),
                            (20, 20, 20),
                            cv2.LINE_AA,
                            shift=4,
                        )
            writer.write(img)


def test_calibration_recovers_the_camera(tmp_path, capsys):
    video = tmp_path / "board.mp4"
    board_video(video)
    out = tmp_path / "cal.json"
    assert (
        main(
            ["calibrate", str(video), "-o", str(out), "--pattern", "9x6", "--square-m", str(SQUARE)]
        )
        == 0
    )
    cal = json.loads(out.read_text())
    assert cal["views"] >= 10
    assert cal["rms_reprojection_px"] < 0.5
    Kf = np.asarray(cal["camera_matrix"])
    assert Kf[0, 0] == pytest.approx(820.0, rel=0.02)
    assert Kf[0, 2] == pytest.approx(478.0, abs=8)
    # undistorting distorted projections gives the pinhole projections back
    pts = board_points(PATTERN, SQUARE)
    dist_px, _ = cv2.projectPoints(pts, np.zeros(3), np.array([-0.1, -0.05, 0.8]), K, DIST)
    pin_px, _ = cv2.projectPoints(pts, np.zeros(3), np.array([-0.1, -0.05, 0.8]), K, None)
    und = undistort_pixels(dist_px.reshape(-1, 2), read_calibration(out).lens)
    assert np.max(np.abs(und - pin_px.reshape(-1, 2))) < 1.0
    # the frontal view's scale: f / z px per metre (z ~ 0.7 .. 1.0 m)
    assert 800 < cal["px_per_m"] < 1250


def test_calibration_faces_the_walking_plane(tmp_path):
    """The board held in the walking plane of a camera pitched 6° down (its most frontal
    view): ``facing_rotation`` turns the camera to face it, within 0.5°, and the faced
    pixels of that view are the board's squares to 0.3 % (a similarity of the plane)."""
    from pipeline.track.calibrate import calibrate_video, faced_pixels

    tilt = np.radians(6.0)
    video = tmp_path / "board.mp4"
    board_video(video, frontal=(tilt, 0.0, 0.0))
    cal = calibrate_video(video, pattern=PATTERN, square_m=SQUARE)
    normal = cv2.Rodrigues(np.array([tilt, 0.0, 0.0]))[0][:, 2]
    faced_normal = np.asarray(cal["facing_rotation"]) @ normal
    assert np.degrees(np.arccos(min(faced_normal[2], 1.0))) < 0.5
    pts = board_points(PATTERN, SQUARE)
    seen, _ = cv2.projectPoints(pts, np.array([tilt, 0, 0]), np.array([-0.1, -0.05, 0.8]), K, None)
    grid = faced_pixels(seen.reshape(-1, 2), cal["camera_matrix"], cal["facing_rotation"])
    grid = grid.reshape(PATTERN[1], PATTERN[0], 2)
    steps = np.concatenate(
        [
            np.linalg.norm(np.diff(grid, axis=1), axis=-1).ravel(),
            np.linalg.norm(np.diff(grid, axis=0), axis=-1).ravel(),
        ]
    )
    assert steps.std() / steps.mean() < 0.003


def test_facing_rotation_typed_to_four_decimals_is_taken():
    """A rotation of 8° typed to four decimals is a rotation to 1e-3: taken, made
    orthonormal."""
    from pipeline.formats.calibration_io import lens_of

    c, s = 0.9903, 0.1392
    table = {
        "camera_matrix": [[900, 0, 480], [0, 900, 270], [0, 0, 1]],
        "facing_rotation": [[1, 0, 0], [0, c, s], [0, -s, c]],
    }
    r = np.asarray(lens_of(table, where="cal.json").facing_rotation)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.abs(r - np.asarray(table["facing_rotation"])).max() < 1e-3


def test_no_board_is_one_line(tmp_path, capsys):
    video = tmp_path / "blank.mp4"
    with VideoWriter(video, width=64, height=64, fps=10) as w:
        for _ in range(5):
            w.write(np.full((64, 64, 3), 200, np.uint8))
    assert main(["calibrate", str(video), "-o", str(tmp_path / "c.json")]) == 2
    assert "checkerboard" in capsys.readouterr().err
    assert not (tmp_path / "c.json").exists()


@pytest.mark.parametrize(
    ("lens", "field"),
    [
        ({"camera_matrix": {"fx": 900}}, "camera_matrix"),
        ({"camera_matrix": [[900, 0, 480], [0, 900, 270], [0, 0, 1]], "dist_coeffs": "x"}, "dist"),
        ({"camera_matrix": [[-1, 0, 480], [0, 900, 270], [0, 0, 1]]}, "camera_matrix"),
        (
            {
                "camera_matrix": [[900, 0, 480], [0, 900, 270], [0, 0, 1]],
                "facing_rotation": [[1, 0, 0], [0, 2, 0], [0, 0, 1]],
            },
            "facing_rotation",
        ),
        ({"facing_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "facing_rotation"),
    ],
)
def test_malformed_lens_refused_before_decoding(tmp_path, capsys, lens, field):
    """Issue 19: a malformed calibration is refused at the edge, in under a second, with
    one line naming the field, before a frame is decoded; nothing is written."""
    import time

    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"px_per_m": 300.0, **lens}))
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main(
        ["track", str(SAMPLES / "walk_scuff.mp4"), "--calibration", str(cal), "-o", str(out)]
    )
    took = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and field in err[0] and str(cal) in err[0]
    assert took < 1.0
    assert not out.exists()
