"""The foreign films of ``../shared/footage/`` as other cameras would give them.

Each film is re-coded (H.264, crf 23) in seven forms, its truth moved alike, then tracked
with the defaults (``--height-m 1.75``) and scored by the footage's own scorer:

* ``recoded``: nothing else changed: the like-for-like baseline of the forms below, which
  all carry this second generation of compression (``orig`` is the film as it is);
* ``half``: half the size (discs of 5 px); ``flip``: mirrored (the other direction);
* ``sub2``: every other frame (30 fps from 60; the truth's motion stays at 60 fps, so
  its angle figure also holds the scorer's half-frame alignment, not only ours);
* ``hue``: hues turned by 7 (OpenCV units) and saturation x 0.72; ``dark``: levels
  ``255 (x / 255)^1.5 x 0.7`` (underexposed);
* ``zoom``: a camera 1.5 times nearer (the subject walks into the picture and out of
  it; truth discs outside the picture are not visible).

Prints per film and form the scorer's figures, as ``benchmarks/track_foreign.py``.

    .venv/bin/python benchmarks/track_foreign_variants.py [--forms half,zoom] [--films foreign_walk]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from pipeline.core.errors import BadInput
from pipeline.formats.video import VideoWriter, iter_frames
from pipeline.track import track_video

# its neighbour, also when loaded by a test; the path put back (a test process that kept
# benchmarks/ first would take benchmarks/synth.py for the synth package)
sys.path.insert(0, str(Path(__file__).resolve().parent))
try:
    from track_foreign import FOOTAGE, footage_scorer
finally:
    del sys.path[0]

FORMS = ("orig", "recoded", "half", "flip", "sub2", "hue", "dark", "zoom")
ZOOM = 1.5


def _even(x: float) -> int:
    return int(x) // 2 * 2


def _recoloured(rgb: np.ndarray) -> np.ndarray:
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).astype(np.int16)
    hsv[..., 0] = (hsv[..., 0] + 7) % 180
    hsv[..., 1] = (hsv[..., 1] * 0.72).astype(np.int16)
    return cv2.cvtColor(hsv.astype(np.uint8), cv2.COLOR_HSV2RGB)


_DARK = np.clip(255 * (np.arange(256) / 255) ** 1.5 * 0.7, 0, 255).astype(np.uint8)


def film_form(video: Path, form: str, folder: Path) -> Path:
    """``video`` in ``form``, with its truth beside it; returns the new video."""
    truth = json.loads(Path(f"{video}.truth.json").read_text())
    w, h = truth["size"]
    fps = float(truth["fps"])
    frames = [f for _, f in iter_frames(video)]
    keep = np.arange(len(frames))
    size = (w, h)
    # truth pixels move as u' = a u + b (and v alike), after the mirror
    a, b, mirror = 1.0, (0.0, 0.0), False
    if form == "half":
        size = (_even(w / 2), _even(h / 2))
        a = size[0] / w  # pixel centres: (u + 0.5) a - 0.5
        b = (0.5 * a - 0.5, 0.5 * a - 0.5)
        frames = [cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in frames]
    elif form == "flip":
        mirror = True
        frames = [np.ascontiguousarray(f[:, ::-1]) for f in frames]
        truth["direction"] = "rtl" if truth["direction"] == "ltr" else "ltr"
    elif form == "sub2":
        keep, frames, fps = keep[::2], frames[::2], fps / 2
    elif form == "hue":
        frames = [_recoloured(f) for f in frames]
    elif form == "dark":
        frames = [cv2.LUT(f, _DARK) for f in frames]
    elif form == "zoom":
        x0, y0 = (w - w / ZOOM) / 2, h - h / ZOOM - 0.02 * h
        a, b = ZOOM, (-x0 * ZOOM, -y0 * ZOOM)
        affine = np.array([[a, 0, b[0]], [0, a, b[1]]])
        frames = [cv2.warpAffine(f, affine, (w, h), flags=cv2.INTER_LINEAR) for f in frames]
    out = folder / f"{video.stem}__{form}.mp4"
    with VideoWriter(out, width=size[0], height=size[1], fps=fps, crf=23) as writer:
        for f in frames:
            writer.write(f)
    moved = []
    for i in keep:
        frame = dict(truth["frames"][i])
        for m in truth["markers"]:
            u, v, seen = frame[m]
            u = w - 1 - u if mirror else u
            u, v = a * u + b[0], a * v + b[1]
            inside = -0.5 <= u <= size[0] - 0.5 and -0.5 <= v <= size[1] - 0.5
            frame[m] = [u, v, bool(seen and inside)]
        moved.append(frame)
    truth.update(frames=moved, fps=fps, size=list(size))
    Path(f"{out}.truth.json").write_text(json.dumps(truth))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forms", default=",".join(FORMS))
    parser.add_argument("--films", default="")
    args = parser.parse_args()
    scorer = footage_scorer()
    if scorer is None:
        return 2
    films = [FOOTAGE / f"{f}.mp4" for f in args.films.split(",") if f] or sorted(
        FOOTAGE.glob("*.mp4")
    )
    header = "film | form | measured | RMS px | p99 px | id-error frames | filled RMS px | angle deg | events frames | warning"
    print(header)
    print(" | ".join("---" for _ in header.split(" | ")))
    with tempfile.TemporaryDirectory() as tmp:
        for video in films:
            for form in args.forms.split(","):
                if (
                    form == "sub2"
                    and json.loads(Path(f"{video}.truth.json").read_text())["fps"] < 50
                ):
                    continue  # 15 fps is no camera's
                clip = video if form == "orig" else film_form(video, form, Path(tmp))
                out = Path(tmp) / f"out_{video.stem}_{form}"
                try:
                    report = track_video(clip, out, height_m=1.75, overlay=False)
                except BadInput as exc:
                    print(f"{video.stem} | {form} | refused: {exc}", flush=True)
                    continue
                r = scorer.score(out, f"{clip}.truth.json")
                print(
                    f"{video.stem} | {form} | {r['visible_reported_fraction']:.3f} | "
                    f"{r['marker_rms_px']:.3f} | {r['marker_p99_px']:.2f} | {r['swap_frames']} | "
                    f"{r['filled_rms_px']:.2f} | {r['angle_rms_deg_max']:.2f} | "
                    f"{r['event_err_max_frames']:.0f} | {report['quality']['warning'] or '-'}",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
