"""Tracking accuracy against the virtual camera's truth: the samples and fresh films.

Tracks the three sample videos and three clips filmed here at other sizes, noise levels,
seeds and directions (the first 2.5 s of the walk_clean gait), with the film's own scale
as calibration, and prints per clip: visible-marker RMS / p99 error (px), frames where a
marker is > 8 px from its truth (identity errors), gap-filled RMS (px), the worst
segment's angle RMS (deg), the worst segment-length error and the worst event time
error (frames, events inside the clip).

    .venv/bin/python benchmarks/track_accuracy.py
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from pipeline.film import FilmOptions, film_motion
from pipeline.markers_io import FILLED, MEASURED, read_markers
from pipeline.motion_io import read_motion
from pipeline.track import track_video

REPO = Path(__file__).resolve().parents[1]
FRESH = {  # name: (width, height, noise, seed, direction)
    "film 640x360 noise 4 rtl": (640, 360, 4.0, 11, "rtl"),
    "film 1280x720 noise 2": (1280, 720, 2.0, 5, "ltr"),
    "film 960x540 noise 6": (960, 540, 6.0, 7, "ltr"),
}


def score(video: Path, out: Path) -> dict:
    stem = str(video)[:-4]
    px = json.loads(Path(f"{stem}_film.json").read_text())["px_per_m"]
    track_video(video, out, px_per_m=px, overlay=False)
    truth, got = read_markers(f"{stem}_truth.csv"), read_markers(out / "markers.csv")
    err = np.linalg.norm(got.uv_px - truth.uv_px, axis=-1)
    vis = (truth.status == MEASURED) & (got.status == MEASURED)
    filled = got.status == FILLED
    m, t = read_motion(out / "motion.csv"), read_motion(f"{stem}_motion.csv")
    d = (np.degrees(m.angles_rad - t.angles_rad) + 180) % 360 - 180
    lengths = max(
        abs(m.skeleton.length(s) / t.skeleton.length(s) - 1) for s in m.skeleton.segment_lengths_m
    )
    worst_event = 0.0
    for key, times in t.events.items():
        inside = [x for x in times if 0.1 < x < m.time_s[-1] - 0.1]
        found = np.asarray(m.events.get(key, []))
        for x in inside:
            worst_event = max(
                worst_event, float(np.min(np.abs(found - x))) * m.fps if found.size else np.inf
            )
    return {
        "rms": float(np.sqrt(np.mean(err[vis] ** 2))),
        "p99": float(np.percentile(err[vis], 99)),
        "identity": int((err[got.status == MEASURED] > 8).sum()),
        "filled": float(np.sqrt(np.mean(err[filled] ** 2))) if filled.any() else 0.0,
        "angle": float(np.sqrt(np.mean(d**2, axis=0)).max()),
        "length": lengths,
        "event_frames": worst_event,
    }


def main() -> None:
    clips = {
        n: REPO / "sample_videos" / f"{n}.mp4" for n in ("walk_scuff", "walk_clean", "swing_known")
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        motion = read_motion(REPO / "sample_videos" / "walk_clean_motion.csv")
        short = motion.frames(0, int(2.5 * motion.fps))
        for k, (name, (w, h, noise, seed, direction)) in enumerate(FRESH.items()):
            clips[name] = tmp / f"fresh{k}.mp4"
            film_motion(
                short,
                clips[name],
                options=FilmOptions(
                    width=w, height=h, noise_dn=noise, seed=seed, direction=direction
                ),
            )
        print(
            f"{'clip':28s} {'RMS px':>7s} {'p99 px':>7s} {'identity':>8s} {'filled px':>9s} "
            f"{'angle deg':>9s} {'length':>7s} {'events fr':>9s}"
        )
        for name, video in clips.items():
            s = score(video, tmp / f"out_{name.replace(' ', '_')}")
            print(
                f"{name:28s} {s['rms']:7.3f} {s['p99']:7.2f} {s['identity']:8d} "
                f"{s['filled']:9.2f} {s['angle']:9.2f} {100 * s['length']:6.2f}% "
                f"{s['event_frames']:9.1f}"
            )


if __name__ == "__main__":
    main()
