"""Issue-21 figures of the studio window: ``python benchmarks/studio.py [--resolves N]``.

Opens the window (1280x720, under its own Xvfb, Mesa llvmpipe) on a run folder of
``walk_scuff`` (its footage, its true markers as the tracked overlay, its true motion),
and prints:

* frame time while playing, ghost, HUD and the three plots on: the time of
  ``StudioApp.step`` (one frame's work, the pauses between frames left out) over four
  loops of the clip after a solve, median and p90: all frames, those that drew the
  render anew (the first loop after a solve) and those shown from the kept frames
  (later loops; a frame the first loop skipped is drawn in a later one); and the
  process's CPU time per frame (every thread, llvmpipe's
  included);
* re-solve latency, from a slider's change (``StudioApp.set``) to the first frame
  drawn with the new motion, while playing: clearance (from 0.02 m), step length and
  rate alone, and each with the clearance edit on (median of 7 distinct values each,
  none served from the worker's cache);
* re-solve latency of the synthesis tasks, in a second window on a run folder of the
  same clip whose motion is low-passed at 6 Hz (as the tracker smooths; the unsmoothed
  truth is beyond its own model's control envelopes) with the model identified on it
  (defaults, as ``rotosynth run``) as its ``model.json``: ``task=synth`` with step-length
  scales and ``task=stairs`` with rises, from the change to the new motion on screen (7
  values each, the clip not playing);
* resident memory over ``N`` (default 500) clearance re-solves, every one a new value;
* the load average (1 min) before and after each part: other work on the machine
  slows every figure here.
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


def _model_run(root: Path) -> Path:
    """A run folder whose motion is walk_scuff's low-passed at 6 Hz, with the model
    identified on it (defaults) as its ``model.json``."""
    from identify import ReducedModelIdentifier, write_model
    from pipeline.core.filters import zero_lag_lowpass
    from pipeline.formats.motion_io import read_motion, write_motion

    run = _run_dir(root / "model")
    raw = read_motion(run / "track" / "motion.csv")
    motion = raw.with_(
        angles_rad=zero_lag_lowpass(raw.angles_rad, fps=raw.fps, cutoff_hz=6.0),
        hip_xy_m=zero_lag_lowpass(raw.hip_xy_m, fps=raw.fps, cutoff_hz=6.0),
    )
    write_motion(run / "track" / "motion.csv", motion)
    write_model(ReducedModelIdentifier().fit(motion), run / "model.json", source={}, plots=False)
    return run


def task_latencies(root: Path) -> None:
    """The synthesis tasks' re-solve latencies, in a window of their own."""
    from studio import StudioState, open_source
    from studio.window import StudioApp, create_window

    source = open_source(_model_run(root))
    wnd = create_window((1280, 720))
    app = StudioApp(wnd, source, StudioState(source="run", n_frames=source.n_frames))
    try:
        _until_shown(app, app.requested)
        _task_latencies(app)
    finally:
        app.close()


def _task_latencies(app) -> None:
    for task, key, values in (
        # (1.2 is beyond this model's envelopes: refused, so not timed)
        ("synth", "step_length_scale", [1.05, 1.1, 1.15, 0.95, 0.9, 0.85, 1.12]),
        ("stairs", "rise_m", [0.15, 0.16, 0.18, 0.19, 0.2, 0.14, 0.13]),
    ):
        app.set(f"task={task}")
        _until_shown(app, app.requested)
        lat, solves = latency_s(app, key, values)
        print(
            f"re-solve latency task={task} {key}: median {statistics.median(lat):.3f} s, "
            f"max {max(lat):.3f} s (the solve itself: median {statistics.median(solves):.3f} "
            f"s; {app.state.n_frames} frames shown); {_load()}"
        )
        app.set(f"{key}={1.0 if key != 'rise_m' else 0.17}")


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.2f} (1 min, {os.cpu_count()} CPUs)"


def _until_shown(app, generation: int, timeout_s: float = 60.0) -> float:
    deadline = time.monotonic() + timeout_s
    while generation not in app.shown_at:
        if time.monotonic() > deadline:
            raise TimeoutError(f"request {generation} not shown in {timeout_s} s")
        app.run_frame()
    return app.shown_at[generation]


def latency_s(app, key: str, values) -> tuple[list[float], list[float]]:
    """Per value: from the change to its motion on screen, and the solve's own time."""
    out, solves = [], []
    for v in values:
        t0 = time.perf_counter()
        assert app.set(f"{key}={v}"), app.error
        shown = _until_shown(app, app.requested)
        if app.error:
            raise RuntimeError(app.error)
        out.append(shown - t0)
        solves.append(app.solved.seconds)
    return out, solves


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
                print(f"partial redraw: {app.gui.partial}; {_load()}")
                app.frame_times_s.clear()
                app.frames_rendered.clear()
                cpu0, n0 = time.process_time(), 0
                loops_s = 4 * source.n_frames / source.motion.fps
                t_end = time.perf_counter() + loops_s
                while time.perf_counter() < t_end:
                    app.run_frame()
                    n0 += 1
                cpu_ms = (time.process_time() - cpu0) / n0 * 1e3
                ft = np.array(app.frame_times_s) * 1e3
                drew = np.array(app.frames_rendered)
                for name, sel in (
                    ("all", slice(None)),
                    ("render drawn", drew),
                    ("render kept", ~drew),
                ):
                    f = ft[sel]
                    if not len(f):  # a loaded machine may draw every frame anew
                        print(f"frame time playing (ghost, HUD, plots), {name}: no frames")
                        continue
                    print(
                        f"frame time playing (ghost, HUD, plots), {name}: median "
                        f"{np.median(f):.1f} ms, p90 {np.percentile(f, 90):.1f} ms "
                        f"({1e3 / np.median(f):.0f} fps, {len(f)} frames)"
                    )
                print(f"CPU per frame (all threads, pauses included): {cpu_ms:.1f} ms; {_load()}")
                scales = [1.05, 1.1, 1.15, 1.2, 0.95, 0.9, 0.85]
                for clearance, key, values in (
                    (0.02, "clearance", [0.021, 0.022, 0.023, 0.024, 0.025, 0.026, 0.027]),
                    (None, "step_length_scale", scales),
                    (None, "rate_scale", scales),
                    (0.02, "step_length_scale", scales),
                    (0.02, "rate_scale", scales),
                ):
                    app.set(f"clearance={clearance or 'none'}")
                    _until_shown(app, app.requested)
                    lat, solves = latency_s(app, key, values)
                    alone = "alone" if clearance is None else f"with clearance {clearance}"
                    print(
                        f"re-solve latency {key} ({alone}): median "
                        f"{statistics.median(lat):.3f} s, max {max(lat):.3f} s (the solve "
                        f"itself, in its process: median {statistics.median(solves):.3f} s); "
                        f"{_load()}"
                    )
                    app.set(f"{key}={1.0 if key != 'clearance' else 0.02}")
                    _until_shown(app, app.requested)
                app.set("clearance=0.02")
                _until_shown(app, app.requested)
                values = np.round(np.linspace(0.015, 0.03, 31), 4)  # > the worker's 8 kept
                rss, kept = {}, {}
                t0 = time.perf_counter()
                for k in range(1, args.resolves + 1):
                    latency_s(app, "clearance", [values[k % len(values)]])
                    if k % 50 == 0 or k == 10:
                        rss[k] = _rss_mb()
                        kept[k] = (len(app.view_cache), len(app.footage_cache))
                spent = time.perf_counter() - t0
                marks = ", ".join(f"{k}: {v:.0f}" for k, v in rss.items())
                first = rss[min(k for k in rss if k >= 100)] if len(rss) > 2 else rss[10]
                print(
                    f"memory over {args.resolves} clearance re-solves ({spent:.0f} s): RSS MB "
                    f"{marks}; growth after the first 100: {rss[max(rss)] - first:+.0f} MB; "
                    f"{_load()}"
                )
                print(
                    "frames kept then (render, footage; "
                    f"of {source.n_frames}): " + ", ".join(f"{k}: {v}" for k, v in kept.items())
                )
            finally:
                app.close()
            task_latencies(Path(tmp))
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
