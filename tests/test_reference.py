"""The real reference gait derived from OpenSim's subject01_walk1 trial."""

import numpy as np
import pytest

from pipeline.core.motion import clinical_angles_deg
from pipeline.exchange.reference import (
    fill_gaps,
    reference_motion,
    reference_points,
    segment_lengths_3d,
)
from pipeline.formats.trc import TrcData


def test_reads_the_opensim_trial(opensim_trc):
    assert opensim_trc.xyz.shape == (151, 41, 3)
    assert opensim_trc.rate_hz == 60.0
    assert opensim_trc.units == "mm"
    assert opensim_trc.time_s[-1] == pytest.approx(2.5)
    assert "R.Toe.Tip" in opensim_trc.names


def test_gaps_are_filled_smoothly(opensim_trc):
    xyz = opensim_trc.in_metres().copy()
    truth = xyz.copy()
    xyz[60:66, 3] = np.nan  # a 0.1 s gap in R.Thigh.Upper
    filled, gap = fill_gaps(xyz, opensim_trc.time_s)
    assert gap[60:66, 3].all() and gap.sum() == 6 * 3
    # real skin-marker data: a 0.1 s gap comes back within 1 cm (the marker moves ~0.6 m/s)
    assert np.max(np.abs(filled[60:66, 3] - truth[60:66, 3])) < 0.01


def test_gap_fill_is_exact_on_smooth_curves():
    t = np.arange(120) / 60
    x = np.sin(2 * np.pi * 0.9 * t)[:, None]
    holed = x.copy()
    holed[50:62] = np.nan
    holed[:3] = np.nan
    filled, _ = fill_gaps(holed, t)
    assert np.max(np.abs(filled[50:62] - x[50:62])) < 0.01  # 0.2 s gap: < 1 % of amplitude
    assert np.all(filled[:3] == x[3])  # leading gap holds the first valid value


def test_reference_with_gaps_still_derives(opensim_trc):
    xyz = opensim_trc.xyz.copy()
    xyz[30:34, opensim_trc.names.index("L.Shank.Front")] = np.nan
    trc = TrcData(
        opensim_trc.names,
        opensim_trc.frame,
        opensim_trc.time_s,
        xyz,
        opensim_trc.units,
        opensim_trc.rate_hz,
    )
    m = reference_motion(trc)
    assert m.extra["reference"]["filled"]["L.Shank.Front"] == 4
    assert np.all(np.isfinite(m.angles_rad))


def test_segment_lengths_within_two_percent(opensim_trc):
    _, _, points3, _ = reference_points(opensim_trc)
    for name, length in segment_lengths_3d(points3).items():
        dev = np.max(np.abs(length / np.median(length) - 1))
        assert dev <= 0.02, f"{name} varies {100 * dev:.2f} %"


def test_joint_angles_have_the_shape_of_normal_gait(opensim_trc):
    m = reference_motion(opensim_trc)
    clinical = clinical_angles_deg(m)
    for i, side in enumerate("lr"):
        knee = clinical[f"knee_flexion_{side}"]
        swing, stance = m.contact[:, i] == 0, m.contact[:, i] == 1
        assert 50 <= knee[swing].max() <= 75
        # stance: the knee comes near extension (0-20 degrees), no hyperextension
        assert -5 <= knee[stance].min() <= 20
        assert np.median(knee[stance]) <= 25
    # two heel strikes of each foot, alternating sides, ~1.2 s stride
    hs = m.events["heel_strike_r"]
    assert len(hs) >= 2 and 1.0 <= hs[1] - hs[0] <= 1.4
    # stance soles rest on the ground
    pts = m.points()
    for side in "lr":
        low = np.minimum(pts[f"heel_{side}"][:, 1], pts[f"toe_{side}"][:, 1])
        assert np.median(low[m.contact[:, "lr".index(side)] == 1]) == pytest.approx(0, abs=0.01)
