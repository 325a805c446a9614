"""Biped model: forward/inverse kinematics and anthropometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pipeline.core.motion import (
    Motion,
    clinical_angles_deg,
    estimate_skeleton,
    forward_kinematics,
    inverse_kinematics,
)
from pipeline.core.skeleton import ANTHROPOMETRY, MARKERS, SEGMENTS, Skeleton, segment_masses_kg

from .conftest import SAMPLES, standing_motion


@settings(max_examples=60, deadline=None)
@given(
    arrays(float, (5, 7), elements=st.floats(-3.0, 3.0)),
    arrays(float, (5, 2), elements=st.floats(-5.0, 5.0)),
    st.floats(1.2, 2.1),
)
def test_fk_inverse_round_trip(angles, hip, height):
    # keep consecutive frames within pi so unwrapping is unambiguous
    angles = np.cumsum(np.clip(np.diff(angles, axis=0, prepend=0), -1.5, 1.5), axis=0)
    sk = Skeleton.from_height(height)
    pts = forward_kinematics(angles, hip, sk)
    hip2, ang2, sk2 = inverse_kinematics(pts)
    wrapped = (ang2 - angles + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(wrapped)) < 1e-9
    assert np.allclose(hip2, hip, atol=1e-12)
    for s in SEGMENTS:
        assert sk2.length(s) == pytest.approx(sk.length(s), abs=1e-9)
    assert np.allclose(sk2.ankle_in_foot_m, sk.ankle_in_foot_m, atol=1e-9)


def test_fk_conventions():
    sk = Skeleton.from_height(1.75)
    m = standing_motion(1 + 1)
    pts = forward_kinematics(m.angles_rad, m.hip_xy_m, sk)
    assert set(MARKERS) <= set(pts)
    # standing: shoulder straight above the hip, heel and toe on the ground
    assert pts["shoulder"][0, 1] - pts["hip"][0, 1] == pytest.approx(sk.length("trunk"))
    assert pts["heel_l"][0, 1] == pytest.approx(0.0, abs=1e-12)
    assert pts["toe_l"][0, 1] == pytest.approx(0.0, abs=1e-12)
    assert pts["toe_l"][0, 0] - pts["heel_l"][0, 0] == pytest.approx(sk.length("foot_l"))
    assert pts["ankle_l"][0, 0] - pts["heel_l"][0, 0] == pytest.approx(sk.ankle_in_foot_m[0])
    clinical = clinical_angles_deg(m)
    assert clinical["knee_flexion_l"][0] == pytest.approx(0.0, abs=1e-9)
    assert clinical["hip_flexion_l"][0] == pytest.approx(0.0, abs=1e-9)
    assert clinical["ankle_dorsiflexion_l"][0] == pytest.approx(0.0, abs=1e-9)


def test_anthropometry_is_winter():
    assert ANTHROPOMETRY["thigh"]["mass_fraction"] == 0.100
    masses = segment_masses_kg(70.0)
    # HAT + 2 x (thigh + shank + foot) is the whole body
    assert sum(masses.values()) == pytest.approx(70.0, rel=1e-3)
    assert Skeleton.from_height(1.8).height_m == pytest.approx(1.8, rel=1e-9)


def test_motion_rejects_nan_and_bad_shapes():
    m = standing_motion()
    bad = m.angles_rad.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="frame 3"):
        Motion(time_s=m.time_s, hip_xy_m=m.hip_xy_m, angles_rad=bad, skeleton=m.skeleton)
    with pytest.raises(ValueError):
        Motion(
            time_s=m.time_s[::-1], hip_xy_m=m.hip_xy_m, angles_rad=m.angles_rad, skeleton=m.skeleton
        )
    with pytest.raises(ValueError):
        Motion(
            time_s=m.time_s,
            hip_xy_m=m.hip_xy_m[:, :1],
            angles_rad=m.angles_rad,
            skeleton=m.skeleton,
        )


def test_estimate_skeleton_from_points():
    m = standing_motion(20)
    sk = estimate_skeleton(m.points())
    for s in SEGMENTS:
        assert sk.length(s) == pytest.approx(m.skeleton.length(s), rel=1e-12)


def test_marker_placement_matches_kinematics():
    from pipeline.core.skeleton import MARKER_PLACEMENT, SEGMENT_POINTS

    m = standing_motion(3)
    pts = m.points()
    for marker, (segment, frac) in MARKER_PLACEMENT.items():
        a, b = SEGMENT_POINTS[segment]
        assert np.allclose(pts[marker], pts[a] + frac * (pts[b] - pts[a]), atol=1e-12), marker
    assert set(MARKER_PLACEMENT) == set(MARKERS)


def test_frames_slice_keeps_times_and_events():
    m = standing_motion(20).with_(events={"heel_strike_l": [0.05, 0.1, 0.3]})
    part = m.frames(5, 12)  # 5/60 .. 11/60 s
    assert part.n_frames == 7
    assert part.time_s[0] == m.time_s[5]
    assert part.events["heel_strike_l"] == [0.1]
    assert np.array_equal(part.angles_rad, m.angles_rad[5:12])


def test_toe_contact_ends_the_frame_it_starts_to_slide():
    """A toe resting on the ground, then sliding off fast while still low (no lift): its
    contact ends on its last still frame, not a frame before (a central difference would
    already see the next frame's move there)."""
    from pipeline.core.phases import ContactRule, gait_phases

    n, fps = 40, 60.0
    t = np.arange(n) / fps
    still = 20  # last frame at rest
    x = np.where(np.arange(n) <= still, 0.0, (np.arange(n) - still) * 0.03)  # 1.8 m/s
    low = np.stack([x, np.full(n, 0.005)], axis=-1)
    far = np.stack([np.full(n, 5.0), np.full(n, 0.005)], axis=-1)  # the other foot rests
    points = {"heel_l": low + np.array([0.0, 0.05]), "toe_l": low, "heel_r": far, "toe_r": far}
    contact, _ = gait_phases(points, t, rule=ContactRule())
    assert contact[still, 0] == 1 and contact[still + 1, 0] == 0
    assert contact[:, 1].all()


def test_motion_file_rows_of_time_alone_at_its_ends(tmp_path):
    """A tracked video's frames without the whole body in view are rows of time alone
    before and after the motion; the reader takes the rows between, and a blank row
    inside a motion is bad input naming its line."""
    from pipeline.core.errors import BadInput
    from pipeline.formats.motion_io import read_motion, write_motion

    m = read_motion(SAMPLES / "walk_clean_motion.csv").frames(10, 40)
    dt = 1.0 / m.fps
    before = m.time_s[0] - dt * np.arange(3, 0, -1)
    after = m.time_s[-1] + dt * np.arange(1, 3)
    write_motion(tmp_path / "m.csv", m, blank_times_s=np.r_[after, before])
    lines = (tmp_path / "m.csv").read_text().splitlines()
    assert len(lines) == 1 + 3 + m.n_frames + 2
    assert lines[1].split(",")[1:] == [""] * 12 and lines[-1].split(",")[1:] == [""] * 12
    back = read_motion(tmp_path / "m.csv")
    np.testing.assert_allclose(back.time_s, m.time_s, atol=1e-9)
    np.testing.assert_allclose(back.angles_rad, m.angles_rad, atol=1e-8)
    with pytest.raises(ValueError):
        write_motion(tmp_path / "x.csv", m, blank_times_s=[m.time_s[5]])
    lines[10] = lines[10].split(",")[0] + "," * 12
    (tmp_path / "m.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(BadInput, match=r"m\.csv:11: column hip_x_m is empty"):
        read_motion(tmp_path / "m.csv")
