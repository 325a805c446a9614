"""The sample film in the file forms that phones, cameras and other tools write.

``walk_clean.mp4`` is re-coded in each form below, its truth carried alike, tracked with
the film's scale and scored by ``pipeline.track.truth.score_against_film``:

* ``h264``: H.264 4:2:0 again at crf 18 (the like-for-like baseline of the others);
* ``h264_full_range``: 4:2:0 in full (JPEG) range; ``h264_444``: 4:4:4;
  ``h264_10bit``, ``hevc``, ``hevc_10bit``, ``av1``: other codecs and depths a phone or
  an editor writes;
* ``vp9_webm``: VP9 in WebM, whose clock counts milliseconds (1/60 s as 16 or 17 ms);
* ``mjpeg_avi``: Motion JPEG in AVI (40 Mb/s); ``mpeg4_mov``: MPEG-4 part 2 in
  QuickTime (12 Mb/s);
* ``portrait``: stored on its side with a display rotation of 90 deg (a phone held
  upright);
* ``variable_rate``: every other frame dropped over frames 100-130 (a phone slowing to
  30 fps), the others at their own times;
* ``uhd``: 4 times the size (3840x2160, discs of ~30 px), the first 150 frames.

Prints per form the figures and the tracker's warning.

    .venv/bin/python benchmarks/track_file_forms.py [--forms hevc,portrait]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np

from pipeline.formats.markers_io import MarkerTable, read_markers, write_markers
from pipeline.track import track_video
from pipeline.track.truth import score_against_film

SAMPLES = Path(__file__).resolve().parents[1] / "sample_videos"
STEM = "walk_clean"
UHD = 4
#: form -> (codec, pixel format, container, options)
CODED = {
    "h264": ("libx264", "yuv420p", "mp4", {"crf": "18"}),
    "h264_full_range": ("libx264", "yuvj420p", "mp4", {"crf": "18"}),
    "h264_444": ("libx264", "yuv444p", "mp4", {"crf": "18"}),
    "h264_10bit": ("libx264", "yuv420p10le", "mp4", {"crf": "18"}),
    "hevc": ("libx265", "yuv420p", "mp4", {"crf": "20", "x265-params": "log-level=error"}),
    "hevc_10bit": (
        "libx265",
        "yuv420p10le",
        "mp4",
        {"crf": "20", "x265-params": "log-level=error"},
    ),
    "av1": ("libsvtav1", "yuv420p", "mp4", {"crf": "30"}),
    "vp9_webm": ("libvpx-vp9", "yuv420p", "webm", {"crf": "20", "b:v": "0", "cpu-used": "8"}),
    "mjpeg_avi": ("mjpeg", "yuvj420p", "avi", {}),
    "mpeg4_mov": ("mpeg4", "yuv420p", "mov", {}),
}
#: the bit rate of the codecs set by rate, not quality (a camera's high-quality setting)
BIT_RATE = {"mjpeg": 40_000_000, "mpeg4": 12_000_000}
FORMS = (*CODED, "portrait", "variable_rate", "uhd")


def write_form(form: str, frames: list, folder: Path) -> tuple[Path, list[int], float]:
    """The film in ``form``: its path, the source frames it holds and its zoom."""
    codec, pix, container, options = CODED.get(form, ("libx264", "yuv420p", "mp4", {"crf": "18"}))
    keep = list(range(len(frames)))
    zoom = 1.0
    if form == "variable_rate":
        keep = [i for i in keep if not (100 <= i < 130 and i % 2)]
    if form == "uhd":
        keep, zoom = keep[:150], float(UHD)
    path = folder / f"{form}.{container}"
    h, w = frames[0][1].shape[:2]
    with av.open(str(path), "w") as out:
        stream = out.add_stream(codec, rate=60)
        stream.width, stream.height = (
            (h, w) if form == "portrait" else (int(w * zoom), int(h * zoom))
        )
        stream.pix_fmt, stream.options = pix, options
        if codec in BIT_RATE:
            stream.bit_rate = BIT_RATE[codec]
        if form == "portrait":
            stream.set_display_rotation(90)
        if form == "variable_rate":
            stream.time_base = stream.codec_context.time_base = Fraction(1, 90000)
        for i in keep:
            t, rgb = frames[i]
            if form == "portrait":
                rgb = np.ascontiguousarray(np.rot90(rgb, k=-1))
            if zoom != 1.0:
                rgb = cv2.resize(rgb, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_CUBIC)
            frame = av.VideoFrame.from_ndarray(rgb, format="rgb24")
            if form == "variable_rate":
                frame.pts, frame.time_base = round(t * 90000), Fraction(1, 90000)
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path, keep, zoom


def carry_truth(form: str, keep: list[int], zoom: float, folder: Path) -> None:
    """The film's truth beside the form's file: its frames' discs, moved by the zoom."""
    truth = read_markers(SAMPLES / f"{STEM}_truth.csv")
    uv = (truth.uv_px[keep] + 0.5) * zoom - 0.5
    table = MarkerTable(
        truth.names,
        np.arange(len(keep)),
        truth.time_s[keep],
        uv,
        truth.xy_m[keep],
        truth.status[keep],
    )
    write_markers(folder / f"{form}_truth.csv", table)
    for suffix in ("_motion.csv", "_motion.json"):
        shutil.copy(SAMPLES / f"{STEM}{suffix}", folder / f"{form}{suffix}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forms", default=",".join(FORMS))
    args = parser.parse_args()
    film = json.loads((SAMPLES / f"{STEM}_film.json").read_text())
    from pipeline.formats.video import iter_frames

    frames = list(iter_frames(SAMPLES / f"{STEM}.mp4"))
    keys = ("measured", "rms", "p99", "identity_frames", "filled", "angle", "event_frames")
    print("form | " + " | ".join(keys) + " | warning")
    with tempfile.TemporaryDirectory() as tmp:
        for form in args.forms.split(","):
            folder = Path(tmp)
            video, keep, zoom = write_form(form, frames, folder)
            carry_truth(form, keep, zoom, folder)
            report = track_video(
                video, folder / form, px_per_m=film["px_per_m"] * zoom, overlay=False
            )
            s = score_against_film(folder / f"{form}.mp4", folder / form)
            figures = " | ".join(
                f"{s[k]:.3f}" if isinstance(s[k], float) else str(s[k]) for k in keys
            )
            print(f"{form} | {figures} | {report['quality']['warning'] or '-'}", flush=True)


if __name__ == "__main__":
    main()
