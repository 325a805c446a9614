"""Tracking on the foreign films of ``../shared/footage/``, scored by their own scorer.

Tracks each film with the defaults (``--height-m 1.75``) and prints per film the
scorer's figures: the visible markers reported as measured, their RMS / p99 error
(px), frames with an identity error, gap-filled RMS (px), the worst segment's angle
RMS (deg) and the worst event error (frames), then the tracker's own warning; the depth
film also with the far-leg parallax correction (``--camera-distance-m 5.1
--leg-separation-m 0.18``).

    .venv/bin/python benchmarks/track_foreign.py
"""

from __future__ import annotations

import importlib.util
import sys
import tempfile
from pathlib import Path

from pipeline.track import track_video

FOOTAGE = Path(__file__).resolve().parents[2] / "shared" / "footage"


def footage_scorer():
    """The footage's own scorer (``score_track.py``), or None without ``../shared``."""
    if not (FOOTAGE / "score_track.py").is_file():
        print("../shared/footage not present", file=sys.stderr)
        return None
    spec = importlib.util.spec_from_file_location("score_track", FOOTAGE / "score_track.py")
    scorer = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(scorer)
    return scorer


def main() -> int:
    scorer = footage_scorer()
    if scorer is None:
        return 2
    header = "film | measured | RMS px | p99 px | id-error frames | filled RMS px | angle deg | events frames | warning"
    print(header)
    print(" | ".join("---" for _ in header.split(" | ")))
    with tempfile.TemporaryDirectory() as tmp:
        for video in sorted(FOOTAGE.glob("*.mp4")):
            # the depth film also with its far leg brought into the near plane
            runs = [("", None)]
            if video.stem == "foreign_lens_depth":
                runs.append((", `--camera-distance-m 5.1 --leg-separation-m 0.18`", (5.1, 0.18)))
            for label, parallax in runs:
                out = Path(tmp) / video.stem
                report = track_video(video, out, height_m=1.75, overlay=False, parallax=parallax)
                r = scorer.score(out, str(video) + ".truth.json")
                worst = max(r["angle_rms_deg"], key=lambda k: r["angle_rms_deg"][k] or 0)
                print(
                    f"{video.stem}{label} | {r['visible_reported_fraction']:.3f} | "
                    f"{r['marker_rms_px']:.3f} | {r['marker_p99_px']:.2f} | {r['swap_frames']} | "
                    f"{r['filled_rms_px']:.2f} | {r['angle_rms_deg_max']:.2f} ({worst}) | "
                    f"{r['event_err_max_frames']:.0f} | {report['quality']['warning'] or '-'}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
