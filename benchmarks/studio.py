"""Issue-21 figures of the studio window: ``python benchmarks/studio.py [--resolves N]``.

Opens the window (1280x720, under its own Xvfb, Mesa llvmpipe) on a run folder of
``walk_scuff`` (its footage, its true markers as the tracked overlay, its true motion),
and prints:

* frame time while playing, ghost, HUD and the three plots on (median, p90 of 300);
* re-solve latency, from a slider's change (``StudioApp.set``) to the first frame
  drawn with the new motion, while playing: clearance, step length, rate (median of 7
  distinct values each, none served from the worker's cache);
* resident memory over ``N`` (default 500) clearance re-solves, every one a new value.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]
SAMPLES = REPO / "sample_videos"


def _xvfb() -> subprocess.Popen:
    read, write = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x720x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as f:
        os.environ["DISPLAY"] = ":" + f.readline().strip()
    return proc


def _run_dir(root: Path) -> Path:
    run = root / "run"
    (run / "track").mkdir(parents=True)
    shutil.copy(SAMPLES / "walk_scuff_truth.csv", run / "track" / "markers.csv")
    shutil.copy(SAMPLES / "walk_scuff_motion.csv", run / "track" / "motion.csv")
    shutil.copy(SAMPLES / "walk_scuff_motion.json", run / "track" / "motion.json")
    (run / "run_report.json").write_text(json.dumps({"input": str(SAMPLES / "walk_scuff.mp4")}))
    return run


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _until_shown(app, generation: int, timeout_s: float = 60.0) -> float:
    deadline = time.monotonic() + timeout_s
    while generation not in app.shown_at:
        if time.monotonic() > deadline:
            raise TimeoutError(f"request {generation} not shown in {timeout_s} s")
        app.run_frame()
    return app.shown_at[generation]


def latency_s(app, key: str, values) -> list[float]:
    out = []
    for v in values:
        t0 = time.perf_counter()
        assert app.set(f"{key}={v}"), app.error
        shown = _until_shown(app, app.requested)
        if app.error:
            raise RuntimeError(app.error)
        out.append(shown - t0)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolves", type=int, default=500)
    args = parser.parse_args()
    xvfb = _xvfb()
    try:
        from studio import StudioState, apply_all, open_source
        from studio.window import StudioApp, create_window

        with tempfile.TemporaryDirectory() as tmp:
            source = open_source(_run_dir(Path(tmp)))
            state = StudioState(source="run", n_frames=source.n_frames)
            state = apply_all(state, ["clearance=0.02", "playing=true"])
            wnd = create_window((1280, 720))
            app = StudioApp(wnd, source, state)
            try:
                _until_shown(app, app.requested)
                print(f"renderer: {wnd.ctx.info['GL_RENDERER']}, window {wnd.buffer_size}")
                app.frame_times_s.clear()
                for _ in range(300):
                    app.run_frame()
                ft = np.array(app.frame_times_s) * 1e3
                print(
                    f"frame time playing (ghost, HUD, plots): median {np.median(ft):.1f} ms, "
                    f"p90 {np.percentile(ft, 90):.1f} ms ({1e3 / np.median(ft):.0f} fps)"
                )
                for key, values in (
                    ("clearance", [0.021, 0.022, 0.023, 0.024, 0.025, 0.026, 0.027]),
                    ("step_length_scale", [1.05, 1.1, 1.15, 1.2, 0.95, 0.9, 0.85]),
                    ("rate_scale", [1.05, 1.1, 1.15, 1.2, 0.95, 0.9, 0.85]),
                ):
                    lat = latency_s(app, key, values)
                    print(
                        f"re-solve latency {key}: median {statistics.median(lat):.3f} s, "
                        f"max {max(lat):.3f} s"
                    )
                    app.set(f"{key}={1.0 if key != 'clearance' else 0.02}")
                    _until_shown(app, app.requested)
                values = np.round(np.linspace(0.015, 0.03, 31), 4)  # > the worker's 8 kept
                rss = {}
                t0 = time.perf_counter()
                for k in range(1, args.resolves + 1):
                    latency_s(app, "clearance", [values[k % len(values)]])
                    if k % 50 == 0 or k == 10:
                        rss[k] = _rss_mb()
                spent = time.perf_counter() - t0
                marks = ", ".join(f"{k}: {v:.0f}" for k, v in rss.items())
                first = rss[min(k for k in rss if k >= 100)] if len(rss) > 2 else rss[10]
                print(
                    f"memory over {args.resolves} clearance re-solves ({spent:.0f} s): RSS MB "
                    f"{marks}; growth after the first 100: {rss[max(rss)] - first:+.0f} MB"
                )
            finally:
                app.close()
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
