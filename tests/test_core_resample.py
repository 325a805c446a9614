"""The one resampler and gap filler of the core (pipeline.core.resample)."""

import numpy as np
import pytest

from pipeline.core.motion import Motion
from pipeline.core.resample import fill_gaps, frames_at, gap_runs, resampled, states_at
from pipeline.core.skeleton import SEGMENTS, Skeleton


def _cubic(t):
    return np.stack([1.0 - 2.0 * t + 0.5 * t**3, 0.3 * t**2 - t**3], -1)


def test_cubic_fill_reproduces_a_cubic_and_holds_the_ends():
    t = np.linspace(0.0, 2.0, 41)
    truth = _cubic(t)
    holed = truth.copy()
    holed[[0, 1, 10, 11, 12, 30, 40]] = np.nan
    fill = fill_gaps(holed, t)
    inner = [10, 11, 12, 30]
    # a not-a-knot cubic spline through samples of a cubic is that cubic
    np.testing.assert_allclose(fill.values[inner], truth[inner], atol=1e-12)
    np.testing.assert_array_equal(fill.values[[0, 1]], np.repeat(truth[[2]], 2, 0))
    np.testing.assert_allclose(fill.values[40], truth[39], atol=1e-12)
    assert fill.filled.sum() == 7 and fill.open_runs == []


def test_long_gaps_stay_open_and_ends_follow_the_fitted_line():
    t = np.arange(50) * 0.01
    line = np.stack([2.0 + 3.0 * t, -1.0 + 0.5 * t], -1)
    holed = line.copy()
    holed[[0, 1]] = np.nan  # 0.01 s at the start: filled by the line
    holed[20:40] = np.nan  # 0.21 s from known to known: left open
    fill = fill_gaps(holed, t, max_gap_s=0.1, max_end_gap_s=0.05, end_fit_samples=5)
    np.testing.assert_allclose(fill.values[:2], line[:2], atol=1e-12)
    assert fill.open_runs == [(20, 40)]
    assert np.isnan(fill.values[20:40]).all()
    assert fill.filled[:2].all() and not fill.filled[2:].any()


def test_linear_fill_and_too_few_known_rows():
    p = np.array([[0.0, 0.0], [np.nan, np.nan], [np.nan, np.nan], [3.0, 6.0]])
    fill = fill_gaps(p, np.arange(4), kind="linear")
    np.testing.assert_allclose(fill.values, [[0, 0], [1, 2], [2, 4], [3, 6]], atol=1e-15)
    few = fill_gaps(p, np.arange(4), min_known=3)
    assert few.open_runs == [(0, 4)] and not few.filled.any()
    assert gap_runs(np.array([1, 1, 0, 1, 0, 0, 1], bool)) == [(0, 2), (3, 4), (6, 7)]


def test_states_frames_and_resampled_motion():
    t = np.arange(30) / 30.0
    angles = np.tile(np.linspace(-1.5, -1.6, len(SEGMENTS)), (30, 1)) + 0.1 * t[:, None] ** 2
    hip = np.stack([1.2 * t, 0.9 + 0.0 * t], -1)
    contact = np.zeros((30, 2), int)
    contact[15:, 0] = 1
    motion = Motion(
        time_s=t,
        hip_xy_m=hip,
        angles_rad=angles,
        skeleton=Skeleton.from_height(1.75),
        contact=contact,
    )
    at = np.array([-0.1, 0.05, 0.5, 2.0])
    h, _ = states_at(motion, at)
    np.testing.assert_allclose(h[:, 0], 1.2 * np.clip(at, 0, t[-1]), atol=1e-12)
    _, ac = states_at(motion, at[1:3], kind="cubic")
    np.testing.assert_allclose(ac[:, 0], angles[0, 0] + 0.1 * at[1:3] ** 2, atol=1e-12)
    # nearest frame with half a frame's lead; the frame at or after with a tiny one
    assert frames_at(t, [0.49 / 30, 0.51 / 30], lead_s=0.5 / 30).tolist() == [0, 1]
    assert frames_at(t, [0.49 / 30, 5.0], lead_s=1e-9).tolist() == [1, 29]
    half = resampled(motion, t[::2], time_s=np.arange(15) / 15.0)
    assert half.contact[:, 0].tolist() == [0] * 8 + [1] * 7
    np.testing.assert_allclose(half.hip_xy_m, hip[::2], atol=1e-12)


def test_resampled_refuses_times_out_of_order():
    t = np.arange(10) / 10.0
    motion = Motion(
        time_s=t,
        hip_xy_m=np.zeros((10, 2)),
        angles_rad=np.zeros((10, 7)),
        skeleton=Skeleton.from_height(1.75),
    )
    with pytest.raises(ValueError):
        resampled(motion, t[::-1], time_s=t[::-1])
