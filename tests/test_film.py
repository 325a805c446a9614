"""The virtual camera: its truth matches what the decoded video shows."""

import numpy as np
import pytest

from pipeline.core.skeleton import MARKER_COLOURS_RGB
from pipeline.film.filming import FilmOptions, disc_visibility, film_motion
from pipeline.formats.markers_io import read_markers
from pipeline.formats.motion_io import read_motion
from pipeline.formats.video import iter_frames

from .conftest import SAMPLES, standing_motion, stride_motion


def _nearest_marker_colour(rgb):
    rgb = np.asarray(rgb, float)
    best = min(MARKER_COLOURS_RGB.items(), key=lambda kv: np.linalg.norm(_unit(rgb) - _unit(kv[1])))
    return best[1]


def _unit(v):
    v = np.asarray(v, float) - np.mean(v)
    return v / (np.linalg.norm(v) + 1e-9)


@pytest.mark.parametrize("direction", ["ltr", "rtl"])
def test_visible_truth_markers_show_their_colour(tmp_path, direction):
    m = stride_motion(8)
    video = tmp_path / "f.mp4"
    film_motion(m, video, options=FilmOptions(width=480, height=360, direction=direction, seed=4))
    truth = read_markers(tmp_path / "f_truth.csv")
    assert truth.uv_px.shape == (8, 10, 2)
    checked = 0
    for i, (_, img) in enumerate(iter_frames(video)):
        for k, name in enumerate(truth.names):
            if truth.status[i, k] != 1:
                continue
            u, v = np.round(truth.uv_px[i, k]).astype(int)
            px = img[v, u]
            assert np.ptp(px.astype(int)) > 60, (name, px)  # saturated, not the body or wall
            assert _nearest_marker_colour(px) == MARKER_COLOURS_RGB[name], (name, px)
            checked += 1
    assert checked >= 8 * 9
    # mirrored footage: markers ahead (larger x) appear further left
    toe, heel = truth.names.index("toe_l"), truth.names.index("heel_l")
    ahead = truth.uv_px[0, toe, 0] - truth.uv_px[0, heel, 0]
    assert (ahead < 0) == (direction == "rtl")
    filmed = read_motion(tmp_path / "f_motion.csv")
    assert np.allclose(filmed.angles_rad, m.angles_rad, atol=1e-8)


def test_film_is_deterministic_for_a_seed(tmp_path):
    m = standing_motion(3)
    frames = []
    for run in range(2):
        film_motion(m, tmp_path / f"{run}.mp4", options=FilmOptions(width=160, height=120, seed=9))
        frames.append(np.stack([f for _, f in iter_frames(tmp_path / f"{run}.mp4")]))
    assert np.array_equal(frames[0], frames[1])


def test_disc_visibility_geometry():
    # a disc centred on a nearer capsule's axis, radius larger than the disc: hidden
    caps = np.array([[0, 0, 1, 0, 0.1, 0.2, 0, 0, 0, 1, 0]], float)
    assert disc_visibility(np.array([0.5, 0.0]), 0.02, 0.5, caps) == 0.0
    assert disc_visibility(np.array([0.5, 0.5]), 0.02, 0.5, caps) == 1.0
    # half covered: centre on the capsule's edge
    assert disc_visibility(np.array([0.5, 0.1]), 0.02, 0.5, caps) == pytest.approx(0.5, abs=0.08)
    # a capsule behind the marker hides nothing
    assert disc_visibility(np.array([0.5, 0.0]), 0.02, 0.1, caps) == 1.0


def test_truth_centres_are_subpixel_exact(tmp_path):
    """Colour-weighted centroids of clean, unblurred discs sit on the truth (no half-pixel slip)."""
    m = stride_motion(4)
    film_motion(
        m,
        tmp_path / "c.mp4",
        options=FilmOptions(
            width=640,
            height=480,
            noise_dn=0,
            blur_subframes=1,
            lighting=0.0,
            marker_diameter_frac=0.04,
            crf=12,
        ),
    )
    truth = read_markers(tmp_path / "c_truth.csv")
    errors = []
    for i, (_, img) in enumerate(iter_frames(tmp_path / "c.mp4")):
        for k, name in enumerate(truth.names):
            if truth.status[i, k] != 1 or name in ("hip", "knee_r"):
                continue  # hip/knee_r discs touch other discs of similar hue
            u0, v0 = np.round(truth.uv_px[i, k]).astype(int)
            win = img[v0 - 9 : v0 + 10, u0 - 9 : u0 + 10].astype(float)
            target = np.asarray(MARKER_COLOURS_RGB[name], float)
            w = np.clip(1 - np.linalg.norm(win - target, axis=-1) / 160, 0, 1) ** 2
            vv, uu = np.mgrid[v0 - 9 : v0 + 10, u0 - 9 : u0 + 10]
            est = np.array([(w * uu).sum(), (w * vv).sum()]) / w.sum()
            errors.append(est - truth.uv_px[i, k])
    errors = np.asarray(errors)
    assert len(errors) >= 20
    assert np.abs(errors.mean(axis=0)).max() < 0.1  # no systematic slip
    assert np.sqrt((errors**2).sum(axis=1).mean()) < 0.3


def test_film_lens_distortion_matches_its_truth(tmp_path):
    """A film through a lens of k1 = 0.1 (pincushion): the truth's pixels are where the
    discs are drawn (tracked with the film's own file as calibration: 0.30 px RMS), and
    the undistorted positions give the walking-plane angles within the tracker's aim
    of 1 deg RMS (worst 0.82)."""
    from pipeline.app.cli import main
    from pipeline.film.camera import distort_px
    from pipeline.film.filming import FilmOptions, film_motion
    from pipeline.formats.markers_io import MEASURED, read_markers
    from pipeline.formats.motion_io import read_motion

    lens = FilmOptions(width=640, height=360, lens_k1=0.1).lens()
    corner = distort_px(np.array([[639.0, 359.0]]), lens)[0]
    assert corner[0] > 639.0 and corner[1] > 359.0  # pincushion: corners pushed outwards
    gait = read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 60)
    video = tmp_path / "lens.mp4"
    film_motion(gait, video, options=FilmOptions(width=640, height=360, lens_k1=0.1))
    cal = tmp_path / "lens_film.json"
    assert (
        main(
            [
                "track",
                str(video),
                "-o",
                str(tmp_path / "t"),
                "--calibration",
                str(cal),
                "--no-overlay",
            ]
        )
        == 0
    )
    truth, got = (
        read_markers(tmp_path / "lens_truth.csv"),
        read_markers(tmp_path / "t" / "markers.csv"),
    )
    ok = (truth.status == MEASURED) & (got.status == MEASURED)
    err = np.linalg.norm(got.uv_px - truth.uv_px, axis=-1)[ok]
    assert np.sqrt(np.mean(err**2)) <= 0.305
    m, t = read_motion(tmp_path / "t" / "motion.csv"), read_motion(tmp_path / "lens_motion.csv")
    d = np.degrees(np.angle(np.exp(1j * (m.angles_rad - t.angles_rad))))
    assert np.sqrt(np.mean(d**2, axis=0)).max() <= 1.0


def test_film_pitched_camera_faced_by_its_calibration(tmp_path):
    """A camera pitched 8° down at the walk (set higher to frame it): verticals converge.
    Tracked with the film's file as calibration (its ``facing_rotation``, as
    ``rotosynth calibrate`` gives it from the board in the walking plane) the worst
    segment is 0.64° RMS from the truth; without the rotation 1.24°."""
    import json

    from pipeline.app.cli import main
    from pipeline.film.filming import FilmOptions, film_motion
    from pipeline.formats.motion_io import read_motion

    gait = read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 90)
    video = tmp_path / "tilt.mp4"
    film_motion(gait, video, options=FilmOptions(width=640, height=360, tilt_deg=8.0))
    cal = json.loads((tmp_path / "tilt_film.json").read_text())
    plain = tmp_path / "plain.json"
    plain.write_text(json.dumps({k: v for k, v in cal.items() if k != "facing_rotation"}))
    worst = {}
    for name, path in (("faced", tmp_path / "tilt_film.json"), ("plain", plain)):
        args = ["track", str(video), "-o", str(tmp_path / name), "--no-overlay"]
        assert main([*args, "--calibration", str(path)]) == 0
        m, t = (
            read_motion(tmp_path / name / "motion.csv"),
            read_motion(tmp_path / "tilt_motion.csv"),
        )
        same = np.clip(np.searchsorted(t.time_s, m.time_s - 1e-6), 0, t.n_frames - 1)
        d = np.degrees(np.angle(np.exp(1j * (m.angles_rad - t.angles_rad[same]))))
        worst[name] = float(np.sqrt(np.mean(d**2, axis=0)).max())
    assert worst["faced"] <= 0.65
    assert worst["plain"] >= 1.2


def test_film_discs_off_their_points(tmp_path):
    """Discs stuck off their joints (the knee 3 cm across the thigh, the ankle 2 cm up
    the shank): the truth's pixels are the discs' (tracked within 0.5 px RMS), the
    knee's truth lies 3 cm from the joint's, and the truth motion is the one the discs
    show (its shank angle off the joints' by the offsets' turn, the tracker's angles
    within 1 deg RMS of it)."""
    from pipeline.core.motion import forward_kinematics
    from pipeline.film.filming import FilmOptions, film_motion
    from pipeline.formats.markers_io import MEASURED, read_markers
    from pipeline.formats.motion_io import read_motion
    from pipeline.track import track

    gait = read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 60)
    offsets = (("knee_l", 0.0, 0.03), ("ankle_l", -0.02, 0.0))
    video = tmp_path / "off.mp4"
    options = FilmOptions(width=640, height=360, marker_offsets_m=offsets)
    info = film_motion(gait, video, options=options)
    truth = read_markers(tmp_path / "off_truth.csv")
    walked = forward_kinematics(gait.angles_rad, gait.hip_xy_m, gait.skeleton)
    knee = truth.xy_m[:, truth.names.index("knee_l")]
    off = np.linalg.norm(knee - walked["knee_l"][: len(knee)], axis=-1)
    assert np.allclose(off, 0.03, atol=1e-6)  # the truth file holds micrometres
    result = track(video, px_per_m=info["px_per_m"])
    ok = (truth.status == MEASURED) & (result.markers.status == MEASURED)
    err = np.linalg.norm(result.markers.uv_px - truth.uv_px, axis=-1)[ok]
    assert np.sqrt(np.mean(err**2)) <= 0.5
    shown = read_motion(tmp_path / "off_motion.csv")
    turn = np.degrees(np.abs(shown.angle("shank_l") - gait.angle("shank_l")[: shown.n_frames]))
    assert turn.min() > 1.5  # the knee across the thigh turns the shank's disc line 1.9-4 deg
    d = np.degrees(np.angle(np.exp(1j * (result.motion.angles_rad - shown.angles_rad))))
    assert np.sqrt(np.mean(d**2, axis=0)).max() <= 1.0
