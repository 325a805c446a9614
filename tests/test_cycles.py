"""Gait cycles (``pipeline.core.cycles``): the double-support share from the events
alone against a walk of known stance and swing times, and against the contact record
those events make."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.core.cycles import double_support_fraction, events_double_support
from pipeline.core.phases import gait_events

FPS = 100.0


def _walk(stride_s: float, stance: tuple[float, float], n_strides: int = 4):
    """Times ``(n,)``, s, and per-foot contact, ``(n, 2)`` int8, of a steady walk whose
    left foot strikes at 0.1 s and every ``stride_s`` after, the right half a stride
    later, each foot down for its ``stance`` share of the stride."""
    t = np.arange(round((n_strides + 1) * stride_s * FPS)) / FPS
    contact = np.zeros((len(t), 2), np.int8)
    for i, share in enumerate(stance):
        phase = (t - 0.1 - 0.5 * i * stride_s) % stride_s
        contact[:, i] = phase < share * stride_s
    return t, contact


@pytest.mark.parametrize("stance", [(0.62, 0.62), (0.60, 0.65)])
def test_events_alone_give_the_walks_double_support(stance):
    # each foot's stance past half a stride overlaps the other's: DS = sum(stance) - 1
    t, contact = _walk(1.08, stance)
    events = gait_events(t, contact)
    truth = sum(stance) - 1.0
    assert events_double_support(events) == pytest.approx(truth, abs=0.02 / 1.08)
    assert double_support_fraction(contact, events, t) == pytest.approx(truth, abs=0.02)


def test_events_without_a_whole_cycle_give_none():
    # one strike per side (a C3D that marks only the steps on its force plates)
    events = {
        "heel_strike_l": [0.64],
        "heel_strike_r": [0.2],
        "toe_off_l": [1.12],
        "toe_off_r": [0.7],
    }
    assert events_double_support(events) is None
    # a cycle missing the other foot's toe off is not counted
    gap = {"heel_strike_l": [0.1, 1.1], "heel_strike_r": [0.6], "toe_off_l": [0.72]}
    assert events_double_support(gap) is None
