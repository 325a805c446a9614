"""A fast disc's streak measured at mid-exposure (``pipeline.track.streaks``)."""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.track.streaks import _others_on, _streak_centres, measured_streak, streak_targets

MAGENTA = (230, 0, 200)
HUE = 154.0  # OpenCV's hue of MAGENTA
DISC_PX = 10.0


def _copies(centres, *, size=(60, 140)) -> np.ndarray:
    """A grey frame with one faint magenta copy of a disc at each of ``centres``
    (a disc seen for a third of the exposure each: its colour a third mixed in)."""
    grey = np.full((*size, 3), 120.0)
    frame = grey.copy()
    for u, v in centres:
        mask = np.zeros(size, np.uint8)
        cv2.circle(mask, (round(u), round(v)), int(DISC_PX // 2), 1, -1)
        frame[mask > 0] += (np.asarray(MAGENTA) - 120.0) / 3.0
    return np.clip(cv2.GaussianBlur(frame, (3, 3), 0.8), 0, 255).astype(np.uint8)


def test_an_end_copy_is_measured_at_the_streak_middle():
    # three copies 12 px apart along u (a disc moving 36 px a frame): the labels took
    # the leading copy, 12 px off mid-exposure
    centres = [(50.0, 30.0), (62.0, 30.0), (74.0, 30.0)]
    frame = _copies(centres)
    row = np.array([50.0, 30.0, np.pi * 25.0, 1.0, HUE])
    got = measured_streak(frame, row, np.array([-36.0, 0.0]), hue_deg=HUE, disc_px=DISC_PX)
    assert got is not None
    assert np.hypot(got[0] - 62.0, got[1] - 30.0) < 0.5
    assert abs(got[3] - got[2] - (24.0 + DISC_PX)) <= 2.0  # its length along the motion


def test_a_lone_disc_is_its_own_measurement():
    # nothing beside the blob along its motion: the blob is the measurement already
    frame = _copies([(50.0, 30.0)])
    row = np.array([50.0, 30.0, np.pi * 25.0, 1.0, HUE])
    assert measured_streak(frame, row, np.array([-36.0, 0.0]), hue_deg=HUE, disc_px=DISC_PX) is None


def test_only_fast_leg_markers_are_measured_again():
    n = 5
    rows = np.full((n, 3, 5), np.nan)
    rows[..., 2] = np.pi * 25.0  # discs of 10 px
    rows[:, 0, :2] = np.c_[np.arange(n) * 25.0, np.zeros(n)]  # 2.5 diameters a frame
    rows[:, 1, :2] = np.c_[np.arange(n) * 5.0, np.zeros(n)]  # half a diameter
    rows[:, 2, :2] = np.c_[np.arange(n) * 25.0, np.zeros(n)]  # fast, not a leg's
    targets = streak_targets(rows, [[0, 1]])
    # the first and last frames have no motion from both sides
    assert targets == {t: [0] for t in range(1, n - 1)}


def test_two_discs_overlapping_streaks_are_each_measured_from_their_own_end():
    # the clip's lone streaks give its shutter (24 px of a 36 px frame's motion)
    step = np.array([-36.0, 0.0])
    found = []
    for t in range(3):
        row = np.array([50.0, 30.0, np.pi * 25.0, 1.0, HUE])
        streak = measured_streak(
            _copies([(50.0, 30.0), (62.0, 30.0), (74.0, 30.0)]),
            row,
            step,
            hue_deg=HUE,
            disc_px=DISC_PX,
        )
        found.append((t, 0, row[:2], streak, []))
    # a foot's two discs 20 px apart along the motion: their streaks make one; the
    # labels took the front disc's front copy and the rear disc's rear copy
    frame = _copies(
        [(50.0, 30.0), (62.0, 30.0), (74.0, 30.0), (70.0, 30.0), (82.0, 30.0), (94.0, 30.0)]
    )
    rows = np.array([[50.0, 30.0, np.pi * 25.0, 1.0, HUE], [94.0, 30.0, np.pi * 25.0, 1.0, HUE]])
    for j in (0, 1):
        streak = measured_streak(frame, rows[j], step, hue_deg=HUE, disc_px=DISC_PX)
        others = _others_on(streak, rows, j, [0, 1], step)
        assert len(others) == 1
        found.append((3, j, rows[j, :2], streak, others))
    steps = np.broadcast_to(step, (4, 2, 2))
    centres = _streak_centres(found, steps, DISC_PX)
    assert np.hypot(*(centres[(3, 0)] - (62.0, 30.0))) < 1.0
    assert np.hypot(*(centres[(3, 1)] - (82.0, 30.0))) < 1.0
    for t in range(3):  # the lone streaks at their middle
        assert np.hypot(*(centres[(t, 0)] - (62.0, 30.0))) < 0.5
