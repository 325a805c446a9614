"""The tracker on randomised films: another camera, body, pace and backdrop each time.

Films ``--clips`` clips (default 40), each drawn from its seed by
``pipeline.film.variation.random_film`` (size 640x360-1280x720, 25-120 fps, shutter
1/2-1 frame with 3-5 sub-frame copies, noise 1-6, crf 18-32, discs of 1.8-3.4 % of the
height, marker hues +-10 and saturation 0.55-1, white balance, vignetting, clothing,
background objects in every marker colour, segments +-8 %, pace x0.75-1.3, both
directions, treadmill or overground, lens k1 +-0.1, camera roll +-4 deg and pitch +-6 deg (its
calibration faces the walking plane, as `rotosynth calibrate` gives it), discs off their
points by +-2 cm along / +-1.5 cm across their segments, the ankle's height +-25 %) from
the first 1.6 s (``--seconds``) of the sample gaits, tracks
each with the film's scale and prints per clip the figures of
``pipeline.track.truth.score_against_film`` and then the worst of each.

    .venv/bin/python benchmarks/track_stress.py [--clips 40] [--first-seed 1000]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from pipeline.core.errors import BadInput
from pipeline.film.variation import film_random_clip
from pipeline.formats.calibration_io import lens_of
from pipeline.formats.motion_io import read_motion
from pipeline.track import track_video
from pipeline.track.truth import score_against_film

REPO = Path(__file__).resolve().parents[1]
GAITS = ("walk_clean", "walk_scuff")


def stress_clip(seed: int, folder: Path, *, seconds: float) -> tuple[dict, dict]:
    """Film, track and score the clip of ``seed``: its description and figures."""
    gait = read_motion(REPO / "sample_videos" / f"{GAITS[seed % len(GAITS)]}_motion.csv")
    video = folder / f"stress{seed}.mp4"
    about = film_random_clip(seed, gait, video, seconds=seconds)
    # the film's scale and lens, as a calibration of that camera gives them
    lens, px_per_m = about.pop("lens"), about.pop("px_per_m")
    lens = lens_of(lens, where=str(video)) if lens else None
    track_video(video, folder / f"out{seed}", px_per_m=px_per_m, lens=lens, overlay=False)
    return about, score_against_film(video, folder / f"out{seed}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=40)
    parser.add_argument("--first-seed", type=int, default=1000)
    parser.add_argument("--seconds", type=float, default=1.6, help="clip length")
    args = parser.parse_args()
    keys = ("measured", "rms", "p99", "identity_frames", "filled", "angle", "event_frames")
    print("seed | clip | " + " | ".join(keys))
    worst = {k: None for k in keys}
    refused = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.first_seed, args.first_seed + args.clips):
            try:
                about, s = stress_clip(seed, Path(tmp), seconds=args.seconds)
            except BadInput as exc:  # a refusal is a figure too: the clip failed
                print(f"{seed} | refused: {exc}", flush=True)
                refused += 1
                continue
            print(
                f"{seed} | {' '.join(str(v) for v in about.values())} | "
                + " | ".join(f"{s[k]:.3f}" if isinstance(s[k], float) else str(s[k]) for k in keys),
                flush=True,
            )
            for k in keys:
                bad = min if k == "measured" else max
                worst[k] = s[k] if worst[k] is None else bad(worst[k], s[k])
    print("worst | | " + " | ".join(f"{worst[k]:.3f}" for k in keys))
    print(f"refused: {refused} of {args.clips}")


if __name__ == "__main__":
    main()
