"""The README's before/after picture: frames of a run's ``compare.mp4`` (the source video
with its tracked overlay | the corrected biped, the capture as a ghost) stacked into one
PNG, each at the middle of the swing the edit lifted most.

Usage: ``python docs/picture.py [RUN_DIR] [-o PNG]`` (defaults: ``demo_out``,
``docs/before_after.png``); ``make picture`` runs ``make demo`` first.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from pipeline.formats.tomlio import read_json
from pipeline.formats.video import iter_frames

FRAMES = 2  # swings shown
WIDTH_PX = 960  # the picture's width


def swing_times_s(report: dict, count: int) -> list[float]:
    """The middle times (s) of the ``count`` swings whose clearance the edit raised most."""
    steps = [s for s in report["steps"] if s["edited"]]
    gain = [s["min_clearance_m"]["after"] - s["min_clearance_m"]["before"] for s in steps]
    best = sorted(np.argsort(gain)[::-1][:count])
    return [0.5 * (steps[k]["t0_s"] + steps[k]["t1_s"]) for k in best]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", nargs="?", default="demo_out", help="a `rotosynth run` folder")
    parser.add_argument("-o", "--output", default="docs/before_after.png")
    args = parser.parse_args(argv)
    run = Path(args.run)
    try:
        report = read_json(run / "edited_report.json", what="edit report")
    except (OSError, ValueError) as exc:
        sys.stderr.write(f"picture: {run}: not a finished run ({exc})\n")
        return 2
    wanted = swing_times_s(report, FRAMES)
    rows = []
    for t, frame in iter_frames(run / "compare.mp4"):
        if wanted and t >= wanted[0] - 1e-9:
            wanted.pop(0)
            rows.append(frame)
    strip = np.concatenate(rows, axis=0)
    h = round(strip.shape[0] * WIDTH_PX / strip.shape[1])
    small = cv2.resize(strip, (WIDTH_PX, h), interpolation=cv2.INTER_AREA)
    cv2.imwrite(args.output, cv2.cvtColor(small, cv2.COLOR_RGB2BGR))
    print(f"{args.output}: {len(rows)} frames of {run / 'compare.mp4'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
