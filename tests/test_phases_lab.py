"""The lab's contact rule (``phases.LAB_RULE``): slip limits that scale with the pace."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.core.phases import LAB_RULE, ContactRule, gait_events, gait_phases, swing_speed_mps

FPS = 100.0
LANDS = 69  #: the first frame whose move to the next is under a tenth of the swing speed


def _landing_heel(swing_mps: float) -> dict[str, np.ndarray]:
    """One foot resting, swinging (frames 30-69) and landing with a heel that still
    slides a little, as a marker above the heel's contact does while the foot turns
    about it; its horizontal steps scale with ``swing_mps``, its heights do not."""
    k = np.arange(120)
    phase = np.clip((k - 30) / 40.0, 0.0, 1.0)
    swing = (k >= 30) & (k < 70)
    speed = np.where(swing, 0.25 + 0.75 * np.sin(np.pi * phase), 0.0)
    speed = np.where(k >= 70, 0.1 * 0.6 ** (k - 70), speed) * swing_mps
    x = np.cumsum(speed) / FPS
    rest_m = 0.01
    y = rest_m + np.where(swing, 0.05 * np.sin(np.pi * phase), 0.0)
    heel = np.stack([x, y], axis=-1)
    toe = heel + np.array([0.15, 0.06])  # held up: the heel alone decides the landing
    far = np.stack([np.full(k.size, 5.0), np.full(k.size, rest_m)], axis=-1)
    return {"heel_l": heel, "toe_l": toe, "heel_r": far, "toe_r": far + np.array([0.15, 0.0])}


def _strikes(points, rule) -> list[int]:
    t = np.arange(len(points["heel_l"])) / FPS
    contact, _ = gait_phases(points, t, rule=rule)
    return [round(s * FPS) for s in gait_events(t, contact)["heel_strike_l"]]


@pytest.mark.parametrize("swing_mps", [2.0, 3.0, 4.5])
def test_a_heel_lands_at_the_same_frame_at_any_pace(swing_mps):
    points = _landing_heel(swing_mps)
    t = np.arange(120) / FPS
    assert swing_speed_mps(points["heel_l"][:, 0], t, 0.0) == pytest.approx(swing_mps, rel=0.05)
    assert _strikes(points, LAB_RULE) == [LANDS]


def test_a_fixed_slip_limit_moves_the_landing_with_the_pace():
    """The tracker's fixed 0.8 m/s limit: a slow walk's heel passes under it a frame
    before it lands (what the share avoids)."""
    rule = ContactRule()
    assert _strikes(_landing_heel(2.0), rule) == [LANDS - 1]
    assert _strikes(_landing_heel(4.5), rule) == [LANDS]
