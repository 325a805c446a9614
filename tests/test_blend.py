"""Blending one gait clip into another: continuity at both junctions, B's state reached."""

from __future__ import annotations

import json

import numpy as np

from pipeline.app.cli import main
from pipeline.formats.motion_io import read_motion, write_motion
from synth.edit.blend import BlendOptions, blend_motions, heel_strikes
from synth.edit.editing import retime

from .conftest import SAMPLES, standing_motion


def _clips():
    a = read_motion(SAMPLES / "walk_clean_motion.csv")
    b = retime(a, rate_scale=1.2)  # a faster walk, entered a third of a second in
    return a, b.frames(20, b.n_frames)


def test_blend_reaches_b_continuously(tmp_path):
    a, b = _clips()
    result = blend_motions(a, b)
    m = result.motion
    i0, i1 = result.transition
    # A unchanged up to the transition; B's angles unchanged after it, its hip moved
    np.testing.assert_array_equal(m.angles_rad[:i0], a.angles_rad[:i0])
    j0 = result.info["b_frame"]
    np.testing.assert_allclose(m.angles_rad[i1:], b.angles_rad[j0 : j0 + m.n_frames - i1])
    shift = m.hip_xy_m[i1] - b.hip_xy_m[j0]
    np.testing.assert_allclose(m.hip_xy_m[i1:], b.hip_xy_m[j0 : j0 + m.n_frames - i1] + shift)
    # the transition starts at A's state and ends at B's (angles exactly, velocity closely)
    assert result.info["end_state_error"]["angle_rad"] < 1e-9
    assert result.info["end_state_error"]["velocity_radps"] < 0.05
    # no jumps: frame-to-frame angle steps and accelerations at the junctions are no
    # larger than the clips' own
    v = np.gradient(m.angles_rad, m.time_s, axis=0)
    acc = np.abs(np.diff(v, axis=0)) * m.fps
    own = max(
        np.percentile(np.abs(np.diff(np.gradient(c.angles_rad, c.time_s, axis=0), axis=0)), 99.5)
        * c.fps
        for c in (a, b)
    )
    for f in (i0, i1):
        assert acc[f - 2 : f + 2].max() <= own
    # the displacement is small and within its bounds; times run on without a gap
    assert result.info["max_abs_du_radps2"] <= result.info["bounds"]["du_max_radps2"]
    assert np.allclose(np.diff(m.time_s), 1 / a.fps, atol=1e-6)
    # the heel strike the transition leaves from is one of A's, of the side it names
    assert i0 in heel_strikes(a, result.info["side"])


def test_blend_cli_outputs_and_bad_input(tmp_path, capsys):
    a, b = _clips()
    write_motion(tmp_path / "a.csv", a)
    write_motion(tmp_path / "b.csv", b)
    out = tmp_path / "out" / "blend.csv"
    assert main(["blend", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "-o", str(out)]) == 0
    report = json.loads((tmp_path / "out" / "blend_report.json").read_text())
    assert report["penetration_m"]["transition"] < 0.01
    assert (tmp_path / "out" / "blend.png").is_file()
    assert read_motion(out).n_frames == report["frames"]
    # a clip with no gait cycle: exit 2, one line, nothing written
    write_motion(tmp_path / "stand.csv", standing_motion(30))
    code = main(
        [
            "blend",
            str(tmp_path / "stand.csv"),
            str(tmp_path / "b.csv"),
            "-o",
            str(tmp_path / "x" / "o.csv"),
        ]
    )
    assert code == 2 and not (tmp_path / "x").exists()
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "gait cycle" in err[0]
    assert BlendOptions(cycles=2).cycles == 2
