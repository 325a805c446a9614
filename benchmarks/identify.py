"""Identification speed and the derivative methods' errors.

1. Speed: a 10-s, 60-fps gait (the walk_clean sample's true motion, one stride looped
   as the samples are, 0.3° Gaussian angle noise, then the tracker's 6 Hz zero-lag
   Butterworth) identified with every DOF, every phase and 20-model ensembling; median of repeats.
2. Derivatives: each method of ``identify.derivatives`` on the tracked swing_known
   clip against the true velocity and acceleration of its simulation (RMS, and time).

    .venv/bin/python benchmarks/identify.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

# this script's own name would shadow the ``identify`` package: import from the repo root
REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from identify import DERIVATIVE_METHODS, ReducedModelIdentifier, differentiate  # noqa: E402
from pipeline.core.filters import lowpass_record, zero_lag_lowpass  # noqa: E402
from pipeline.film.filming import prepare_motion  # noqa: E402
from pipeline.film.samples import looped_gait, simulate_swing, with_overground  # noqa: E402
from pipeline.formats.motion_io import read_motion  # noqa: E402
from pipeline.track import track_video  # noqa: E402


def long_gait(seconds: float = 10.0, *, noise_deg: float = 0.3, seed: int = 0):
    """walk_clean's true gait looped to ``seconds`` (contacts and phases of the truth),
    its angles noisy and then low-passed as the tracker does."""
    clean = read_motion(REPO / "sample_videos/walk_clean_motion.csv")
    gait = with_overground(looped_gait(prepare_motion(clean, "treadmill"), seconds=seconds))
    rng = np.random.default_rng(seed)
    noisy = gait.angles_rad + np.radians(noise_deg) * rng.standard_normal(gait.angles_rad.shape)
    angles = zero_lag_lowpass(noisy, fps=gait.fps, cutoff_hz=6.0)
    return gait.with_(angles_rad=angles, extra={"filter": lowpass_record(6.0)})


def bench_speed(repeats: int) -> None:
    motion = long_gait()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        est = ReducedModelIdentifier().fit(motion)
        times.append(time.perf_counter() - t0)
    n_models = sum(len(v) for v in est.models_.values())
    print(
        f"identify 10-s 60-fps gait ({len(motion.time_s)} frames, {len(est.models_)} DOFs, "
        f"{n_models} phase models, {est.n_models}-model ensembles): "
        f"median {statistics.median(times):.2f} s, best {min(times):.2f} s (aim <= 2 s)"
    )


def bench_derivatives() -> None:
    t, states, controls = simulate_swing()
    th, sh = states[:, 0, 0], states[:, 1, 0]
    thd, shd = states[:, 0, 1], states[:, 1, 1]
    true_v = np.c_[thd, shd]
    true_a = np.c_[
        -9 * np.cos(th) - 1.2 * thd - 0.35 * np.sin(th - sh) * shd**2 + controls["thigh_r"],
        -16 * np.cos(sh) - 0.9 * shd + controls["shank_r"],
    ]
    with tempfile.TemporaryDirectory() as tmp:
        track_video(REPO / "sample_videos/swing_known.mp4", tmp, height_m=1.8, overlay=False)
        tracked = read_motion(Path(tmp) / "motion.csv").angles_rad[:, [4, 5]]
    noisy = np.c_[th, sh] + np.radians(0.3) * np.random.default_rng(0).standard_normal((len(t), 2))
    for label, q in (
        ("tracked swing_known (6 Hz filtered)", tracked),
        ("truth + 0.3 deg noise, unfiltered", noisy),
    ):
        _compare(label, q, t, true_v, true_a)


def _compare(label, q, t, true_v, true_a) -> None:
    print(f"derivatives of thigh_r, shank_r, {label}, vs the simulation's truth:")
    print(
        f"{'method':18s} {'options':34s} {'vel RMS rad/s':>14s} {'acc RMS rad/s2':>15s} {'ms':>7s}"
    )
    inner = slice(3, -3)
    for name in DERIVATIVE_METHODS:
        opts = dict(DERIVATIVE_METHODS[name].defaults)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            v, a = differentiate(q, t, method=name)
            ms = 1e3 * (time.perf_counter() - t0)
        ev = np.sqrt(np.mean((v - true_v)[inner] ** 2))
        ea = np.sqrt(np.mean((a - true_a)[inner] ** 2))
        print(f"{name:18s} {opts!s:34s} {ev:14.4f} {ea:15.3f} {ms:7.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    bench_speed(args.repeats)
    bench_derivatives()


if __name__ == "__main__":
    main()
