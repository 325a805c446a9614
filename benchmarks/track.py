"""Tracking throughput vs decode-only throughput of the same file, and peak memory.

Decode-only: PyAV decoding every frame to an RGB array (what tracking starts from).
Tracking: ``rotosynth track`` without the overlay (decode + detect + label + the
post-processing); each also in CPU seconds of all its threads (steadier than the rates
on a machine loaded by other work). With ``--long`` a 60 s 960x540 clip is filmed first (looped
walk_clean gait, no motion blur to save time) and tracked in a child process whose
peak RSS is reported (streaming: memory must not grow with the video's length).

    .venv/bin/python benchmarks/track.py [--long [--clip PATH]]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def decode_fps(video: Path) -> tuple[float, float]:
    """Frames a second decoding ``video`` to RGB, and the CPU seconds (all threads) spent."""
    from pipeline.formats.video import iter_frames

    c0, t0 = time.process_time(), time.perf_counter()
    n = sum(1 for _ in iter_frames(video))
    return n / (time.perf_counter() - t0), time.process_time() - c0


def track_fps(video: Path, out: Path) -> tuple[float, dict, float]:
    """Frames a second tracking ``video``, the report, and the CPU seconds (all threads)."""
    from pipeline.track import track_video

    px = json.loads(video.with_name(video.stem + "_film.json").read_text())["px_per_m"]
    c0, t0 = time.process_time(), time.perf_counter()
    report = track_video(video, out, px_per_m=px, overlay=False)
    return report["frames"] / (time.perf_counter() - t0), report, time.process_time() - c0


def peak_rss_mb() -> float:
    """This process's peak resident memory, MB.

    ``VmHWM`` belongs to the process's own address space; ``ru_maxrss`` (the fallback
    off Linux) also carries the parent's resident size at ``fork``, since Linux keeps
    the larger of the two across ``exec``.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def long_clip(path: Path, seconds: float = 60.0) -> None:
    import numpy as np

    from pipeline.film.filming import FilmOptions, film_motion
    from pipeline.formats.motion_io import read_motion

    m = read_motion(REPO / "sample_videos" / "walk_clean_motion.csv")
    # treadmill version of the gait, repeated: the subject stays in the picture
    reps = int(np.ceil(seconds / m.time_s[-1]))
    n = m.n_frames - 1
    hip = m.hip_xy_m[:-1].copy()
    hip[:, 0] -= np.linspace(0, hip[-1, 0] - hip[0, 0], n)
    ang = m.angles_rad[:-1] - np.linspace(0, 1, n)[:, None] * (m.angles_rad[-1] - m.angles_rad[0])
    count = int(seconds * m.fps) + 1
    tiled = m.with_(
        time_s=np.arange(count) / m.fps,
        hip_xy_m=np.concatenate([hip] * reps)[:count],
        angles_rad=np.concatenate([ang] * reps)[:count],
        contact=np.concatenate([m.contact[:-1]] * reps)[:count],
        phase=np.concatenate([m.phase[:-1]] * reps)[:count],
    )
    film_motion(tiled, path, options=FilmOptions(blur_subframes=1, seed=21))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--long", action="store_true", help="also a 60 s clip: fps and RSS")
    parser.add_argument(
        "--clip", type=Path, default=None, help="the 60 s clip's path: filmed there if missing"
    )
    parser.add_argument("--repeats", type=int, default=7, help="runs of each, alternated")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        fps, report, cpu_s = track_fps(Path(args.child), Path(args.child).with_suffix(".out"))
        peak_mb = peak_rss_mb()
        timings = report["timings_s"]
        print(
            json.dumps(
                {"fps": fps, "frames": report["frames"], "peak_rss_mb": peak_mb, "cpu_s": cpu_s}
                | {k: timings[k] for k in ("decode_detect", "label", "total")}
            )
        )
        return
    sample = REPO / "sample_videos" / "walk_scuff.mp4"
    with tempfile.TemporaryDirectory() as tmp:
        # alternated, so that the machine's drifting speed weighs on both alike
        track_fps(sample, Path(tmp) / "warm")
        d, t, d_cpu, t_cpu = [], [], [], []
        for i in range(args.repeats):
            fps, cpu_s = decode_fps(sample)
            d.append(fps)
            d_cpu.append(cpu_s)
            fps, _, cpu_s = track_fps(sample, Path(tmp) / f"o{i}")
            t.append(fps)
            t_cpu.append(cpu_s)
        d_med, t_med = float(np.median(d)), float(np.median(t))
        cpu_ratio = float(np.median(d_cpu)) / float(np.median(t_cpu))
        print(
            f"walk_scuff.mp4 (960x540, 271 frames): decode-only {d_med:.0f} fps, "
            f"tracking {t_med:.0f} fps, ratio {t_med / d_med:.2f}; CPU seconds "
            f"(all threads) ratio {cpu_ratio:.2f} (medians of {args.repeats}, alternated)"
        )
        if args.long:
            clip = args.clip or Path(tmp) / "long.mp4"
            if not clip.is_file():
                long_clip(clip)
            d, t, d_cpu = [], [], []
            for _ in range(max(1, args.repeats // 2)):
                fps, cpu_s = decode_fps(clip)
                d.append(fps)
                d_cpu.append(cpu_s)
                res = subprocess.run(
                    [sys.executable, __file__, "--child", str(clip)],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                t.append(json.loads(res.stdout.strip().splitlines()[-1]))
            d_long = float(np.median(d))
            child = sorted(t, key=lambda c: c["fps"])[len(t) // 2]  # the median run
            cpu_ratio = float(np.median(d_cpu)) / float(np.median([c["cpu_s"] for c in t]))
            print(
                f"60 s clip (960x540, {child['frames']} frames): decode-only {d_long:.0f} fps, "
                f"tracking {child['fps']:.0f} fps, ratio {child['fps'] / d_long:.2f}, "
                f"peak RSS of the tracking process {child['peak_rss_mb']:.0f} MB; CPU seconds "
                f"(all threads) decode-only {np.median(d_cpu):.1f}, tracking "
                f"{np.median([c['cpu_s'] for c in t]):.1f}, ratio {cpu_ratio:.2f}; the median "
                f"run's decoding and detection {child['decode_detect']:.1f} s, labelling "
                f"{child['label']:.2f} s, in all {child['total']:.1f} s "
                f"(medians of {len(t)}, alternated)"
            )


if __name__ == "__main__":
    main()
