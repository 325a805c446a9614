"""The sample film as other cameras would give it, its truth moved alike.

* a camera 1.8 times nearer (its middle enlarged, the floor kept where it was): the
  subject walks into the picture and out of it. The motion covers the frames with the
  whole body in view, never extrapolated past them; ``motion.csv`` keeps every video
  frame, the others as rows of time alone; the quality's measured share counts the
  frames each marker is in the picture;
* an underexposed camera (every level halved): the discs' value floor follows the
  picture's exposure.
"""

from __future__ import annotations

import csv
import json
import shutil

import cv2
import numpy as np

from pipeline.formats.markers_io import FILLED, MarkerTable, read_markers, write_markers
from pipeline.formats.motion_io import read_motion
from pipeline.formats.video import VideoWriter, iter_frames, probe_video
from pipeline.track import track_video
from pipeline.track.truth import score_against_film

from .conftest import SAMPLES

ZOOM = 1.8


def _copy(stem: str, folder, picture, *, zoom: float = 1.0) -> tuple:
    """The sample film ``stem`` with each frame through ``picture`` (RGB -> RGB) and
    enlarged ``zoom`` times about its middle, its truth moved alike (discs out of the
    picture not visible); returns the video, the film's scale and the truth's discs in
    the picture ``(n, 10)``."""
    film = json.loads((SAMPLES / f"{stem}_film.json").read_text())
    w, h = film["width"], film["height"]
    truth = read_markers(SAMPLES / f"{stem}_truth.csv")
    floor_v = float(np.nanmax(truth.uv_px[..., 1]))  # the lowest sole point
    x0, y0 = (w - w / zoom) / 2, floor_v - floor_v / zoom
    affine = np.array([[zoom, 0.0, -x0 * zoom], [0.0, zoom, -y0 * zoom]])
    video = folder / f"{stem}.mp4"
    fps = probe_video(SAMPLES / f"{stem}.mp4")["fps"]
    with VideoWriter(video, width=w, height=h, fps=fps, crf=20) as writer:
        for _, frame in iter_frames(SAMPLES / f"{stem}.mp4"):
            shown = cv2.warpAffine(frame, affine, (w, h), flags=cv2.INTER_LINEAR)
            writer.write(picture(shown))
    uv = (truth.uv_px - (x0, y0)) * zoom
    inside = (uv[..., 0] >= 0) & (uv[..., 0] <= w - 1) & (uv[..., 1] >= 0) & (uv[..., 1] <= h - 1)
    status = np.where(inside, truth.status, FILLED).astype(np.int8)
    moved = MarkerTable(truth.names, truth.frame, truth.time_s, uv, truth.xy_m, status)
    write_markers(folder / f"{stem}_truth.csv", moved)
    for suffix in ("_motion.csv", "_motion.json"):
        shutil.copy(SAMPLES / f"{stem}{suffix}", folder / f"{stem}{suffix}")
    return video, film["px_per_m"] * zoom, inside


def test_a_subject_walking_into_and_out_of_the_picture(tmp_path):
    video, px_per_m, inside = _copy("walk_clean", tmp_path, lambda rgb: rgb, zoom=ZOOM)
    report = track_video(video, tmp_path / "out", px_per_m=px_per_m, overlay=False)
    n = report["frames"]
    a, b = report["in_view_frames"]
    whole = inside.all(axis=1)
    # the span: the first to the last frame with every disc in the picture, or up to
    # 0.05 s (three frames) before and after them (an end gap that short is filled)
    first, last = np.flatnonzero(whole)[[0, -1]]
    assert first - 3 <= a <= first and last + 1 <= b <= last + 4
    assert 0 < a and b < n
    rows = list(csv.reader(open(tmp_path / "out" / "motion.csv")))[1:]
    assert len(rows) == n
    assert all(set(r[1:]) == {""} for r in rows[:a] + rows[b:])
    motion = read_motion(tmp_path / "out" / "motion.csv")
    assert motion.n_frames == b - a
    s = score_against_film(video, tmp_path / "out")
    # the aims of issue 16 on the frames in view
    assert s["measured"] >= 0.97
    assert s["rms"] <= 0.5 and s["p99"] <= 1.5 and s["identity_frames"] == 0
    assert s["angle"] <= 1.0 and s["event_frames"] <= 2.0
    # every marker measured in nearly all the frames it is in the picture: no warning
    assert report["quality"]["warning"] == ""


def test_an_underexposed_picture(tmp_path):
    """Every level halved (the discs' value too): the aims of issue 16 hold as in the
    sample film itself, with the value floor at the picture's exposure."""
    video, px_per_m, _ = _copy("walk_clean", tmp_path, lambda rgb: rgb // 2)
    report = track_video(video, tmp_path / "out", px_per_m=px_per_m, overlay=False)
    assert abs(report["exposure"] - 127 / 175) < 0.02  # the brightest tenth: 255 // 2, coded
    s = score_against_film(video, tmp_path / "out")
    assert s["measured"] >= 0.97
    assert s["rms"] <= 0.5 and s["p99"] <= 1.5 and s["identity_frames"] == 0
    assert s["angle"] <= 1.0 and s["event_frames"] <= 2.0


def test_a_film_in_a_millisecond_clock(tmp_path):
    """The sample film in WebM (VP9), whose clock counts milliseconds: 1/60 s is written
    as 16 or 17 ms. The frames are put back on 60 fps (a derivative of the rounded times
    jitters by 4 %), and the aims of issue 16 hold as in the sample film (with the
    rounded times its worst segment was 2.0 deg off in benchmarks/track_file_forms.py)."""
    import av

    stem = "walk_clean"
    video = tmp_path / f"{stem}.webm"
    with av.open(str(video), "w") as out:
        stream = out.add_stream("libvpx-vp9", rate=60)
        film = json.loads((SAMPLES / f"{stem}_film.json").read_text())
        stream.width, stream.height, stream.pix_fmt = film["width"], film["height"], "yuv420p"
        stream.options = {"crf": "20", "b:v": "0", "deadline": "realtime", "cpu-used": "8"}
        for _, frame in iter_frames(SAMPLES / f"{stem}.mp4"):
            for packet in stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    for suffix in ("_truth.csv", "_motion.csv", "_motion.json"):
        shutil.copy(SAMPLES / f"{stem}{suffix}", tmp_path / f"{stem}{suffix}")
    report = track_video(video, tmp_path / "out", px_per_m=film["px_per_m"], overlay=False)
    assert report["frame_times"] == "rounded"
    motion = read_motion(tmp_path / "out" / "motion.csv")
    assert np.abs(np.diff(motion.time_s) - 1 / 60).max() < 1e-9
    s = score_against_film(tmp_path / f"{stem}.mp4", tmp_path / "out")
    assert s["measured"] >= 0.97
    assert s["rms"] <= 0.5 and s["p99"] <= 1.5 and s["identity_frames"] == 0
    assert s["angle"] <= 1.0 and s["event_frames"] <= 2.0


def test_a_phone_film_held_in_portrait(tmp_path):
    """A phone stores a film held in portrait on its side, with a display rotation of
    90 deg in the file: the frames are turned upright as decoded (so the subject walks
    upright, not lying on her side), the video's size is the shown one, and the aims of
    issue 16 hold as in the sample film. The tracker refused the file before ("the
    trunk's markers (shoulder above hip) are not found")."""
    import av

    stem = "walk_clean"
    film = json.loads((SAMPLES / f"{stem}_film.json").read_text())
    video = tmp_path / f"{stem}.mp4"
    with av.open(str(video), "w") as out:
        stream = out.add_stream("libx264", rate=60)
        stream.width, stream.height, stream.pix_fmt = film["height"], film["width"], "yuv420p"
        stream.options = {"crf": "18", "preset": "superfast"}
        stream.set_display_rotation(90)  # to be turned a quarter counter-clockwise
        for _, frame in iter_frames(SAMPLES / f"{stem}.mp4"):
            stored = np.ascontiguousarray(np.rot90(frame, k=-1))
            for packet in stream.encode(av.VideoFrame.from_ndarray(stored, format="rgb24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    meta = probe_video(video)
    assert (meta["width"], meta["height"], meta["rotation_deg"]) == (960, 540, 90)
    for suffix in ("_truth.csv", "_motion.csv", "_motion.json"):
        shutil.copy(SAMPLES / f"{stem}{suffix}", tmp_path / f"{stem}{suffix}")
    track_video(video, tmp_path / "out", px_per_m=film["px_per_m"], overlay=False)
    s = score_against_film(video, tmp_path / "out")
    assert s["measured"] >= 0.97
    assert s["rms"] <= 0.5 and s["p99"] <= 1.5 and s["identity_frames"] == 0
    assert s["angle"] <= 1.0 and s["event_frames"] <= 2.0


def test_a_variable_frame_rate(tmp_path):
    """A phone that slows to 30 fps for half a second (every other frame of the 60 fps
    sample film dropped over frames 100-130, the others at their own times): the
    smoothing runs on the frames' times, not as if they were evenly spaced (filtered so,
    the 30 fps stretch was cut at half the cut-off), and the motion
    is identified (on an even grid; it was refused as "not evenly spaced in time")."""
    from fractions import Fraction

    import av

    from identify import ReducedModelIdentifier

    stem = "walk_clean"
    film = json.loads((SAMPLES / f"{stem}_film.json").read_text())
    frames = list(iter_frames(SAMPLES / f"{stem}.mp4"))
    keep = [i for i in range(len(frames)) if not (100 <= i < 130 and i % 2)]
    video = tmp_path / f"{stem}.mp4"
    with av.open(str(video), "w") as out:
        stream = out.add_stream("libx264", rate=60)
        stream.width, stream.height, stream.pix_fmt = film["width"], film["height"], "yuv420p"
        stream.time_base = stream.codec_context.time_base = Fraction(1, 90000)
        stream.options = {"crf": "18", "preset": "superfast"}
        for i in keep:
            frame = av.VideoFrame.from_ndarray(frames[i][1], format="rgb24")
            frame.pts, frame.time_base = round(frames[i][0] * 90000), Fraction(1, 90000)
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    track_video(video, tmp_path / "out", px_per_m=film["px_per_m"], overlay=False)
    got, truth = (
        read_markers(tmp_path / "out" / "markers.csv"),
        read_markers(SAMPLES / f"{stem}_truth.csv"),
    )
    assert np.allclose(got.time_s, [frames[i][0] for i in keep], atol=1e-4)
    err = np.linalg.norm(got.uv_px - truth.uv_px[keep], axis=-1)[got.status == 1]
    assert np.sqrt(np.mean(err**2)) <= 0.5 and np.percentile(err, 99) <= 1.5
    motion, walked = (
        read_motion(tmp_path / "out" / "motion.csv"),
        read_motion(SAMPLES / f"{stem}_motion.csv"),
    )
    same = np.clip(np.searchsorted(walked.time_s, motion.time_s - 1e-6), 0, walked.n_frames - 1)
    off = np.degrees(motion.angles_rad - walked.angles_rad[same])
    assert np.sqrt(np.mean(off**2, axis=0)).max() <= 1.0
    assert np.sqrt(np.mean(off[95:120] ** 2, axis=0)).max() <= 1.0  # the 30 fps stretch
    model = ReducedModelIdentifier(n_models=4).fit(motion)
    steps = np.diff(model.time_s_)  # fitted on an even grid at the camera's 60 fps
    assert np.allclose(steps, 1 / 60, rtol=1e-9) and model.models_
