"""Tracking accuracy against the virtual camera's truth: the samples and fresh films.

Tracks the three sample videos and three clips filmed here at other sizes, noise levels,
seeds and directions (the first 2.5 s of the walk_clean gait), with the film's own scale
as calibration, and prints per clip: visible-marker RMS / p99 error (px), frames where a
marker is nearer another marker's truth than its own (identity errors), gap-filled RMS (px), the worst
segment's angle RMS (deg), the worst segment-length error and the worst event time
error (frames, events inside the clip).

    .venv/bin/python benchmarks/track_accuracy.py
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from pipeline.film.filming import FilmOptions, film_motion
from pipeline.formats.motion_io import read_motion
from pipeline.track import track_video
from pipeline.track.truth import score_against_film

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
    return score_against_film(video, out)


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
                f"{name:28s} {s['rms']:7.3f} {s['p99']:7.2f} {s['identity_frames']:8d} "
                f"{s['filled']:9.2f} {s['angle']:9.2f} {100 * s['length']:6.2f}% "
                f"{s['event_frames']:9.1f}"
            )


if __name__ == "__main__":
    main()
