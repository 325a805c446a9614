"""What the tracker keeps of its detections: jumps, fixed objects, tracks that break."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from pipeline.formats.markers_io import read_markers
from pipeline.track.chain import label_group
from pipeline.track.distractors import at_places, still_blobs
from pipeline.track.postprocess import drop_jumps
from pipeline.track.structure import StructureModel

from .conftest import SAMPLES


def _gait_tracks(fps: float, *, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The committed sample's true marker tracks at ``fps``, ``scale`` times larger
    in the image: ``(n,)`` s, ``(n, 10, 2)`` px."""
    truth = read_markers(SAMPLES / "walk_clean_truth.csv")
    t = np.arange(0.0, truth.time_s[-1], 1.0 / fps)
    return t, CubicSpline(truth.time_s, truth.uv_px, axis=0)(t) * scale


@pytest.mark.parametrize(("fps", "false_drops", "caught"), [(25.0, 9, 22), (60.0, 4, 40)])
def test_drop_jumps_on_a_real_gait(fps, false_drops, caught):
    """A real gait's ten tracks, filmed twice as large as the sample (a 1280-wide
    view), 0.3 px noise: at 25 fps a fast foot's own path leaves the line between its
    neighbours by several px, and at most 9 of its 1130 samples are dropped; at 60 fps
    4 of 2700. Of 40 jumps of 10 px, each
    to a random side, 22 are dropped at 25 fps (in a fast swing the test cannot tell
    them from the motion; the labels' structure must) and all 40 at 60 fps."""
    t, uv = _gait_tracks(fps, scale=2.0)
    rng = np.random.default_rng(0)
    dropped = found = 0
    for j in range(uv.shape[1]):
        track = uv[:, j] + rng.normal(0.0, 0.3, uv[:, j].shape)
        dropped += int(np.isnan(drop_jumps(track, t)[:, 0]).sum())
        at = rng.choice(np.arange(5, len(t) - 5), 4, replace=False)
        side = rng.uniform(0.0, 2 * np.pi, 4)
        track[at] += 10.0 * np.stack([np.cos(side), np.sin(side)], axis=1)
        found += int(np.isnan(drop_jumps(track, t)[at, 0]).sum())
    assert dropped <= false_drops
    assert found >= caught


def test_fixed_object_set_aside_in_a_short_clip():
    """A blob that stays put through a 1.2 s clip while the group's four markers move
    is a fixed object, also in the frames where the markers are not seen; a foot
    standing for 0.6 s (a stance) is not."""
    fps, n = 30.0, 36
    blobs = np.full((n, 6, 2), np.nan)
    blobs[:, 0] = (229.4, 69.7)  # the object
    for j in range(4):  # the markers, moving
        blobs[:, 1 + j] = np.stack([300.0 + 5 * np.arange(n) + 30 * j, np.full(n, 400.0)], 1)
    blobs[25:31, 1:5] = np.nan  # not seen for six frames
    blobs[5:23, 5] = (500.0, 450.0)  # a heel standing for 0.6 s
    still = still_blobs(blobs, fps=fps)
    assert still[12:24, 0].all() and not still[:, 1:].any()
    moving = (np.isfinite(blobs[..., 0]) & ~still).sum(axis=1) >= 4
    fixed = at_places(blobs, blobs[still & moving[:, None]])
    assert fixed[:, 0].all() and not fixed[:, 1:].any()


def test_a_blob_after_a_gap_goes_to_the_marker_its_motion_predicts():
    """A swinging foot's heel and toe move on fast; after a frame with neither seen,
    one blob appears where the heel's motion carries it, nearer the toe's last place
    than the heel's. Predicted one step ahead (last place moved on by the velocity for
    the frames since), it goes to the marker that followed the heel, and stays with it
    while the foot moves on (which of the two is called heel, only the foot's other
    markers tell)."""
    names = ["heel_l", "toe_l"]
    model = StructureModel(
        {("heel_l", "toe_l"): 40.0},
        {("heel_l", "toe_l"): 3.0},
        step_px={"heel_l": 40.0, "toe_l": 40.0},
        accel_px={"heel_l": 4.0, "toe_l": 4.0},
    )
    n = 10
    heel = np.stack([200.0 + 30.0 * np.arange(n), np.full(n, 300.0)], axis=1)
    blobs = np.full((n, 2, 2), np.nan)
    blobs[:5, 0] = heel[:5]
    blobs[:5, 1] = heel[:5] + np.array([40.0, 0.0])  # the toe, seen until frame 4
    blobs[6:, 0] = heel[6:]  # frame 5: nothing seen; then the heel alone
    # the lone blob lies 20 px from the toe's last place, 60 px from the heel's
    assert np.linalg.norm(heel[6] - blobs[4, 1]) < np.linalg.norm(heel[6] - heel[4])
    index = label_group(blobs, names, model).index
    j = int(index[0, 1] == 0)  # the marker that followed the heel
    assert (index[:5, j] == 0).all() and (index[:5, 1 - j] == 1).all()
    assert (index[5] == -1).all()
    assert (index[6:, j] == 0).all() and (index[6:, 1 - j] == -1).all()


def test_a_lone_blob_continues_one_track():
    """Two markers of a group seen together, then one blob only, moving on. Every lone
    blob goes to the same marker: a marker seen in one frame of two costs as much as
    half a capped jump, so the two markers cannot take turns at the blob (which would
    check no step at all)."""
    names = ["heel_l", "toe_l"]
    model = StructureModel(
        {("heel_l", "toe_l"): 40.0},
        {("heel_l", "toe_l"): 3.0},
        step_px={"heel_l": 8.0, "toe_l": 8.0},
    )
    n = 12
    toe = np.stack([200.0 + 10.0 * np.arange(n), np.full(n, 300.0)], axis=1)
    blobs = np.full((n, 2, 2), np.nan)
    blobs[:, 0] = toe
    blobs[:4, 1] = toe[:4] - (40.0, 0.0)  # the heel, seen at first only
    index = label_group(blobs, names, model).index
    taker = index[:4, 0] != 0  # the marker that took blob 0 while both were seen
    assert (index[:4, :] >= 0).all() and len(set(taker.tolist())) == 1
    j = int(taker[0])
    assert (index[4:, j] == 0).all() and (index[4:, 1 - j] == -1).all()


def test_walking_direction_from_the_feet_andswapped_feet():
    """Relative to the hip, the feet move backwards for most of a stride, overground
    (stance still, the hip passing) and on a treadmill (stance carried back by the
    belt, the hip in place), either way, so the foot triangle's handedness is known
    before its labels, also through a first pass's label jumps (here the heel taken
    for the toe in every fourth frame: jumps that leave the velocities' skew
    undecided); without the hip, the skew of the feet's velocities; a leg labelled
    heel-for-toe throughout is turned back."""
    from pipeline.track.handedness import swapped_feet, walking_handedness

    fps, n = 25.0, 30
    phase = (np.arange(n) / fps / 1.1) % 1.0
    swing = phase >= 0.6
    for belt in (False, True):
        for sign in (1.0, -1.0):
            walk = 0.0 if belt else 2.0  # the hip's px per frame
            du = np.where(swing, 5.0 + walk, walk - 2.0 if belt else 0.0) * sign
            u = 300.0 + np.concatenate([[0.0], np.cumsum(du[1:])])
            heel = np.stack([u, np.full(n, 400.0)], 1)
            toe = heel + np.array([60.0 * sign, 0.0])
            ankle = heel + np.array([15.0 * sign, -25.0])
            hip = np.stack([300.0 + walk * sign * np.arange(n), np.full(n, 100.0)], 1)
            labelled = {"heel_l": heel, "toe_l": toe, "ankle_l": ankle}
            expected = -1 if sign > 0 else 1
            assert walking_handedness(labelled) == expected, (belt, sign)
            hand = walking_handedness({**labelled, "hip": hip})
            assert hand == expected, (belt, sign)
            jumpy = heel.copy()
            jumpy[::4] = toe[::4] + np.array([40.0 * sign, 0.0])
            assert walking_handedness({**labelled, "heel_l": jumpy, "hip": hip}) == expected
            assert walking_handedness({**labelled, "heel_l": jumpy}) == 0
            swapped = {"heel_l": toe, "toe_l": heel, "ankle_l": ankle}
            fixed = swapped_feet(swapped, hand)
            assert fixed["heel_l"] is heel and fixed["toe_l"] is toe
            assert swapped_feet(labelled, hand)["heel_l"] is heel


def test_frame_times_that_do_not_increase_are_rebuilt_from_the_rate():
    """A damaged container's repeated or backward timestamps: the frames are timed by
    the stream's frame rate (else their median step); good times are kept."""
    from pipeline.track.run import _increasing_times

    good = np.arange(6) / 30.0
    times, retimed = _increasing_times(good, 30.0)
    assert times is good and not retimed
    broken = good.copy()
    broken[3] = broken[2]
    times, retimed = _increasing_times(broken, 25.0)
    assert retimed == "rebuilt" and np.allclose(times, np.arange(6) / 25.0)
    times, retimed = _increasing_times(broken, None)
    assert retimed == "rebuilt" and np.allclose(times, np.arange(6) / 30.0)


def test_frame_times_rounded_by_the_container_are_put_back_on_their_rate():
    """60 fps in a millisecond clock (WebM): 0, 17, 33, 50 ms ... back on k / 60 s
    (to 1e-12 s); a dropped frame (one step of two frames) and a real change of rate
    (30 fps, then 24) are kept as the file has them."""
    from pipeline.track.run import _increasing_times

    exact = np.arange(120) / 60.0
    times, retimed = _increasing_times(np.round(exact, 3), 60.0)
    assert retimed == "rounded" and np.abs(times - exact).max() < 1e-12
    dropped = np.delete(exact, 50)
    times, retimed = _increasing_times(dropped, 60.0)
    assert times is dropped and not retimed
    varied = np.concatenate([np.arange(60) / 30.0, 2.0 + np.arange(1, 49) / 24.0])
    times, retimed = _increasing_times(varied, 30.0)
    assert times is varied and not retimed


def test_a_disc_on_a_body_that_barely_moves_is_no_fixed_object():
    """A treadmill walker's hip filmed small bobs 1.7 px up and down and never across:
    within ``STILL_PX`` of itself at most offsets, but not at nearly all, as a poster
    is (hidden for a moment and passed by a disc, still every time it is seen)."""
    from pipeline.track.distractors import fixed_places

    fps, n = 60.0, 300
    t = np.arange(n) / fps
    rng = np.random.default_rng(3)
    blobs = np.full((n, 3, 2), np.nan)
    blobs[:, 0] = np.stack([np.full(n, 240.0), 137.7 + 0.85 * np.sin(2 * np.pi * 1.8 * t)], 1)
    blobs[:, 1] = np.array([60.0, 40.0]) + rng.normal(0.0, 0.1, (n, 2))  # the poster
    blobs[100:120, 1] = np.nan  # hidden by the walker
    blobs[:, 2] = np.stack([300.0 - 2.0 * np.arange(n), np.full(n, 45.0)], 1)  # passing
    still = still_blobs(blobs, fps=fps)
    moving = np.isfinite(blobs[..., 0]).sum(axis=1) >= 1
    dropped = at_places(blobs, fixed_places(blobs, still & moving[:, None]))
    assert not dropped[:, 0].any()  # the hip is kept in every frame
    seen = np.isfinite(blobs[:, 1, 0])
    assert dropped[seen, 1].all()  # the poster set aside wherever it is seen
    assert not dropped[:, 2].any()
