"""Identification speed and the derivative methods' errors.

1. Speed: a 10-s, 60-fps gait (the walk_clean sample's true motion, whole strides
   repeated, 0.3° Gaussian angle noise, then the tracker's 6 Hz zero-lag Butterworth)
   identified with every DOF, every phase and 20-model ensembling; median of repeats.
2. Derivatives: each method of ``identify.derivatives`` on the tracked swing_known
   clip against the true velocity and acceleration of its simulation (RMS, and time).

    .venv/bin/python benchmarks/identify.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.signal import butter, filtfilt

# this script's own name would shadow the ``identify`` package: import from the repo root
REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from identify import DERIVATIVE_METHODS, ReducedModelIdentifier, differentiate  # noqa: E402
from pipeline.motion import forward_kinematics  # noqa: E402
from pipeline.motion_io import read_motion  # noqa: E402
from pipeline.phases import gait_events, gait_phases  # noqa: E402
from pipeline.samples import simulate_swing  # noqa: E402


def long_gait(seconds: float = 10.0, *, noise_deg: float = 0.3, seed: int = 0):
    """Whole strides of walk_clean's true motion repeated to ``seconds``, noisy + filtered."""
    m = read_motion(REPO / "sample_videos/walk_clean_motion.csv")
    strikes = m.events["heel_strike_r"]
    i0, i1 = (int(np.searchsorted(m.time_s, s)) for s in strikes[:2])
    ang, hip = m.angles_rad[i0:i1], m.hip_xy_m[i0:i1]
    advance = m.hip_xy_m[i1, 0] - m.hip_xy_m[i0, 0]
    n = round(seconds * m.fps) + 1
    reps = int(np.ceil(n / len(ang)))
    angles = np.concatenate([ang] * reps)[:n]
    hip_xy = np.concatenate([hip + np.array([k * advance, 0.0]) for k in range(reps)])[:n]
    rng = np.random.default_rng(seed)
    angles = angles + np.radians(noise_deg) * rng.standard_normal(angles.shape)
    b, a = butter(4, 6.0 / (m.fps / 2))
    angles = filtfilt(b, a, angles, axis=0)
    time_s = np.arange(n) / m.fps
    contact, phase = gait_phases(forward_kinematics(angles, hip_xy, m.skeleton), time_s)
    return m.with_(
        time_s=time_s,
        hip_xy_m=hip_xy,
        angles_rad=angles,
        contact=contact,
        phase=phase,
        events=gait_events(time_s, contact),
        extra={"filter": {"kind": "butterworth", "order": 4, "cutoff_hz": 6.0}},
    )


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
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pipeline.cli",
                "track",
                str(REPO / "sample_videos/swing_known.mp4"),
                "-o",
                tmp,
                "--height-m",
                "1.8",
                "--no-overlay",
            ],
            check=True,
            capture_output=True,
        )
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
