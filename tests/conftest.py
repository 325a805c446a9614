"""Shared fixtures: the OpenSim trial (skipped when ../shared is absent) and small motions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from pipeline.core.motion import Motion
from pipeline.core.skeleton import SEGMENTS, Skeleton

# property tests draw the same examples on every run (fixed seed, no example database),
# so a suite that passes here passes in CI
settings.register_profile("fixed", derandomize=True, database=None)
settings.load_profile("fixed")

REPO = Path(__file__).resolve().parents[1]
SHARED_TRC = REPO.parent / "shared" / "data" / "opensim_subject01_walk1.trc"
SAMPLES = REPO / "sample_videos"


@pytest.fixture(scope="session")
def opensim_trc():
    if not SHARED_TRC.is_file():
        pytest.skip("../shared/data/opensim_subject01_walk1.trc not present")
    from pipeline.formats.trc import read_trc

    return read_trc(SHARED_TRC)


def standing_motion(n: int = 10, *, height_m: float = 1.75, fps: float = 60.0) -> Motion:
    """A figure standing upright with a slight sway: trunk up, legs straight down."""
    sk = Skeleton.from_height(height_m)
    t = np.arange(n) / fps
    ang = np.zeros((n, len(SEGMENTS)))
    ang[:, 0] = np.pi / 2
    ang[:, 1:] = -np.pi / 2
    ang[:, SEGMENTS.index("foot_l")] = ang[:, SEGMENTS.index("foot_r")] = 0.0
    ang[:, SEGMENTS.index("thigh_r")] += 0.3 * np.sin(2 * np.pi * t)
    stand = sk.length("thigh_l") + sk.length("shank_l") + sk.ankle_in_foot_m[1]
    hip = np.stack([0.5 * t, np.full(n, stand)], axis=-1)
    return Motion(
        time_s=t,
        hip_xy_m=hip,
        angles_rad=ang,
        skeleton=sk,
        contact=np.tile([1, 1], (n, 1)),
        phase=np.full(n, "DS"),
        events={"heel_strike_l": [0.1]},
        source={"kind": "test"},
    )


def stride_motion(n: int = 8, *, fps: float = 60.0) -> Motion:
    """Mid-stride posture drifting forward: legs apart, near knee flexed, no markers overlap."""
    m = standing_motion(n, fps=fps)
    ang = m.angles_rad.copy()
    t = m.time_s
    ang[:, SEGMENTS.index("thigh_l")] = -np.pi / 2 + 0.35
    ang[:, SEGMENTS.index("shank_l")] = -np.pi / 2 + 0.30
    ang[:, SEGMENTS.index("thigh_r")] = -np.pi / 2 - 0.30 + 0.4 * t
    ang[:, SEGMENTS.index("shank_r")] = -np.pi / 2 - 0.75
    ang[:, SEGMENTS.index("foot_r")] = -0.35
    return m.with_(angles_rad=ang)


def identified_subject(folder: Path, sample: str):
    """A sample's true motion low-passed at 6 Hz (as the tracker smooths) and its
    identified model: ``(motion path, motion, model.json path, model document)``."""
    from identify import ReducedModelIdentifier, write_model
    from pipeline.core.filters import zero_lag_lowpass
    from pipeline.formats.motion_io import read_motion, write_motion

    raw = read_motion(SAMPLES / f"{sample}_motion.csv")
    motion = raw.with_(
        angles_rad=zero_lag_lowpass(raw.angles_rad, fps=raw.fps, cutoff_hz=6.0),
        hip_xy_m=zero_lag_lowpass(raw.hip_xy_m, fps=raw.fps, cutoff_hz=6.0),
    )
    write_motion(folder / "motion.csv", motion)
    est = ReducedModelIdentifier().fit(motion)
    doc = write_model(est, folder / "model.json", source={}, plots=False)
    return folder / "motion.csv", motion, folder / "model.json", doc
