"""Zeni et al.'s coordinate-based detector, the import's check on its events (issue 22)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.exchange.event_check import agreement, zeni_events
from pipeline.exchange.importing import import_markers
from pipeline.exchange.labfiles import write_c3d
from pipeline.formats.motion_io import read_motion

from .conftest import SAMPLES

PERIOD_S, RATE_HZ = 1.1, 100.0


def _feet(t):
    """Feet swinging about a pelvis walking at 1.3 m/s: the heel furthest ahead at
    (k + 1/4) periods on the left, half a period later on the right; the toe furthest
    behind at (k + 3/4) periods, 0.2 m ahead of the heel."""
    hip = np.c_[1.3 * t, np.full_like(t, 0.9)]
    out = {"hip": hip}
    for side, lag in (("l", 0.0), ("r", 0.5)):
        rel = 0.3 * np.sin(2 * np.pi * (t / PERIOD_S - lag))
        out[f"heel_{side}"] = np.c_[hip[:, 0] + rel, np.zeros_like(t)]
        out[f"toe_{side}"] = np.c_[hip[:, 0] + rel + 0.2, np.zeros_like(t)]
    return out


def test_zeni_events_at_the_feet_extremes():
    t = np.arange(0, 4.0, 1 / RATE_HZ)
    got = zeni_events(_feet(t), t)
    for side, lag in (("l", 0.0), ("r", 0.5)):
        for kind, phase in (("heel_strike", 0.25), ("toe_off", 0.75)):
            truth = [(k + phase + lag) * PERIOD_S for k in range(-1, 5)]
            truth = [x for x in truth if 0.05 < x < t[-1] - 0.05]
            np.testing.assert_allclose(got[f"{kind}_{side}"], truth, atol=0.5 / RATE_HZ)


def test_agreement_figures():
    ours = {"heel_strike_l": [1.00, 2.03], "toe_off_l": [1.5]}
    ref = {"heel_strike_l": [1.01, 2.00, 3.0], "toe_off_l": [1.52]}
    got = agreement(ours, ref, within_s=0.25)
    assert got["matched"] == 3 and got["unmatched"] == 1
    assert got["max_abs_ms"] == pytest.approx(30.0)
    assert got["median_abs_ms"] == pytest.approx(20.0)
    assert agreement({}, ref, within_s=0.25)["max_abs_ms"] is None


def test_import_report_states_the_check(tmp_path):
    """Without events in the file the report gives Zeni's events and their agreement
    with the feet's; on the sample walk (60 fps, true events from its soles) Zeni's
    strikes come 2 frames early and its toe offs 1 frame late (measured)."""
    walk = read_motion(SAMPLES / "walk_clean_motion.csv")
    write_c3d(tmp_path / "walk.c3d", walk)
    report = import_markers(tmp_path / "walk.c3d", tmp_path / "out")
    check = report["events_check"]
    assert "Zeni" in check["detector"]
    assert check["zeni_vs_file"] is None and check["feet_vs_file"] is None
    feet = check["feet_vs_zeni"]
    assert feet["matched"] >= 4 and feet["unmatched"] == 0
    assert feet["max_abs_ms"] <= 2 * 1000.0 / walk.fps + 1e-6
