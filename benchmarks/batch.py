"""Issue-7 figure of ``rotosynth batch``: ``python benchmarks/batch.py [--clips 8] [--jobs 2]``.

Films ``--clips`` sample-size clips (960×540, the committed walk_clean / walk_scuff
true motions at different seeds and directions) with the project's virtual camera,
then processes them three ways in this run: ``rotosynth run`` once per clip, one
after another (the baseline: what a user does without ``batch``); the same clips one
after another inside one process (no start-up per clip); and ``rotosynth batch -j
--jobs``. Each clip is the whole ``run`` (track → identify → edit → render clip.mp4
and compare.mp4). Prints the wall times and the ratios (aim: ≤ 0.6 with 2 jobs).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from pipeline.app.batch import run_batch  # noqa: E402
from pipeline.app.run import RunOptions  # noqa: E402
from pipeline.film.filming import FilmOptions, film_motion  # noqa: E402
from pipeline.formats.motion_io import read_motion  # noqa: E402
from pipeline.formats.tomlio import read_json  # noqa: E402

SAMPLES = REPO / "sample_videos"


def film_clips(folder: Path, n: int) -> None:
    """``n`` clips into ``folder`` (their truth files kept apart, in ``folder``/../truth)."""
    truth = folder.parent / "truth"
    truth.mkdir()
    motions = [read_motion(SAMPLES / f"walk_{k}_motion.csv") for k in ("clean", "scuff")]
    for i in range(n):
        options = FilmOptions(direction=("ltr", "rtl")[i % 2], seed=100 + i)
        film_motion(motions[i % 2], truth / f"clip_{i}.mp4", options=options)
        shutil.move(truth / f"clip_{i}.mp4", folder / f"clip_{i}.mp4")


def _timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=False, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=8)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    exe = str(Path(sys.executable).with_name("rotosynth"))
    with tempfile.TemporaryDirectory() as tmp:
        clips = Path(tmp) / "clips"
        clips.mkdir()
        film_clips(clips, args.clips)
        videos = sorted(clips.glob("*.mp4"))
        # the user's way one after another: one `rotosynth run` per clip
        one_by_one = sum(
            _timed([exe, "run", str(v), "-o", f"{tmp}/runs/{v.stem}", "--height-m", "1.8"])
            for v in videos
        )
        done_runs = sum((Path(tmp) / "runs" / v.stem / "run_report.json").is_file() for v in videos)
        # the same clips in one process, one after another (no start-up per clip)
        options = RunOptions(height_m=1.8)
        serial = run_batch(clips, Path(tmp) / "serial", options=options, jobs=1)
        jobs = str(args.jobs)
        batch_s = _timed(
            [exe, "batch", str(clips), "-o", f"{tmp}/parallel", "-j", jobs, "--height-m", "1.8"]
        )
        manifest = read_json(Path(tmp) / "parallel" / "manifest.json", what="batch manifest")
        done_batch = sum(e["status"] == "done" for e in manifest["clips"].values())
    n = args.clips
    done_serial = sum(e["status"] == "done" for e in serial.clips.values())
    print(f"{n} clips, {os.cpu_count()} cores")
    print(
        f"  `rotosynth run` x {n}, one after another   {one_by_one:7.1f} s  ({done_runs}/{n} done)"
    )
    print(
        f"  in one process, one after another (-j 1)  {serial.seconds:7.1f} s  ({done_serial}/{n} done)"
    )
    print(
        f"  `rotosynth batch -j {args.jobs}`                  {batch_s:7.1f} s  ({done_batch}/{n} done)"
    )
    print(
        f"ratio batch -j {args.jobs} / runs one after another: {batch_s / one_by_one:.2f} "
        f"(aim <= 0.6); / in-process -j 1: {batch_s / serial.seconds:.2f}"
    )


if __name__ == "__main__":
    main()
