"""Stair climbing by direct synthesis: the issue's geometry figures, other stairs, bad input."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.core.phases import surface_height_m
from pipeline.formats.motion_io import read_motion
from synth.stairs.climb import StairSpec, climb_stairs
from synth.stairs.report import depth_in_stairs_m, sole_points, stairs_report


def _deepest_brute_m(motion) -> float:
    """The deepest sole point inside the stairs, by brute force and apart from the
    report's code: the surface's outline (ground, risers, treads) sampled every 0.2 mm,
    the sole every 0.5 mm, each point under the surface at its distance to the nearest
    outline sample (k-d tree); good to 0.4 mm (the report's to 0.5 mm)."""
    from scipy.spatial import cKDTree

    pts = motion.points()
    soles = np.concatenate([sole_points(pts, s, n=600).reshape(-1, 2) for s in "lr"])
    lo = min(soles[:, 0].min(), motion.stairs[0]["x0_m"]) - 0.1
    hi = soles[:, 0].max() + 0.1
    corners, y = [(lo, 0.0)], 0.0
    for tread in motion.stairs:
        corners += [(tread["x0_m"], y), (tread["x0_m"], tread["height_m"])]
        y = tread["height_m"]
    corners.append((max(hi, corners[-1][0]), y))
    outline = np.concatenate(
        [
            np.linspace(a, b, int(np.hypot(*np.subtract(b, a)) / 2e-4) + 2)
            for a, b in itertools.pairwise(corners)
        ]
    )
    inside = soles[soles[:, 1] < surface_height_m(soles[:, 0], motion.stairs)]
    return float(cKDTree(outline).query(inside)[0].max()) if inside.size else 0.0


def test_depth_is_the_distance_inside_the_solid():
    """A point 3 mm behind a riser is 3 mm deep, not its depth under the tread above;
    near the foot of a riser, its distance to that corner."""
    treads = [{"x0_m": 0.6, "x1_m": 0.85, "height_m": 0.2}]
    xy = np.array([[0.603, 0.1], [0.601, -0.002], [0.5, -0.004], [0.59, 0.1], [0.7, 0.25]])
    assert depth_in_stairs_m(xy, treads) == pytest.approx([0.003, np.hypot(1e-3, 2e-3), 4e-3, 0, 0])


def _check_climb(report: dict, spec: StairSpec) -> None:
    # every landing: heel and toe on the tread, at its height within 5 mm
    assert len(report["contacts"]) == spec.steps + 1
    for c in report["contacts"]:
        assert c["within_tread"], c
        assert c["height_error_m"] <= 0.005
    assert report["max_penetration_m"] <= 0.002
    # the swing toe clears every nosing it passes by 2 cm
    assert len(report["nosing_clearance"]) >= spec.steps + 1
    assert report["min_nosing_clearance_m"] >= 0.02
    assert report["hip_rise_m"] == pytest.approx(spec.steps * spec.rise_m, abs=0.02)
    assert report["stance_skate_mm_per_frame"]["max"] <= 1.0


def test_issue_stairs_figures(tmp_path):
    out = tmp_path / "climb.csv"
    args = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "4", "-o", str(out)]
    assert main(args) == 0
    report = json.loads((tmp_path / "climb_report.json").read_text())
    _check_climb(report, StairSpec(rise_m=0.17, going_m=0.28, steps=4))
    motion = read_motion(out)
    # the stairs travel in motion.json, so render draws them
    assert [t["height_m"] for t in motion.stairs] == pytest.approx([0.17, 0.34, 0.51, 0.68])
    assert (tmp_path / "climb.png").is_file()
    # no frame puts a sole point inside the stairs (checked independently of the report)
    deepest_m = _deepest_brute_m(motion)
    assert deepest_m <= 0.002
    assert report["max_penetration_m"] == pytest.approx(deepest_m, abs=1e-3)
    # every DOF moves continuously (no jumps in angle or velocity between frames); the
    # bound on the hip's acceleration guards today's 34 m/s² peak at the via postures
    fps = motion.fps
    assert np.abs(np.diff(motion.angles_rad, axis=0)).max() < np.radians(10)
    assert np.abs(np.diff(motion.angles_rad, 2, axis=0)).max() * fps**2 < 400
    assert np.abs(np.diff(motion.hip_xy_m, 2, axis=0)).max() * fps**2 < 40


@pytest.mark.parametrize(
    ("rise", "going", "steps"),
    [(0.15, 0.30, 2), (0.19, 0.27, 3), (0.20, 0.25, 3), (0.18, 0.22, 4), (0.17, 0.16, 3)],
)
def test_other_stairs(rise, going, steps):
    spec = StairSpec(rise_m=rise, going_m=going, steps=steps)
    motion, stats = climb_stairs(spec)
    report = stairs_report(motion, stats)
    _check_climb(report, spec)
    # a going shorter than the foot (0.266 m; down to 0.6 of it): the heel over the
    # nosing, the toe 2 cm short of the next riser, at least half the foot bearing
    foot = motion.skeleton.length("foot_l")
    for c in report["contacts"][:-1]:
        expected = max(foot + 0.02 - going, 0.0) if going < foot + 0.004 else 0.0
        assert c["heel_over_nosing_m"] == pytest.approx(expected, abs=0.002)
        assert c["bearing_fraction"] >= 0.5


def test_impossible_stairs_exit_2(tmp_path, capsys):
    for args in (
        ["--rise", "0.17", "--going", "0.15", "--steps", "3"],  # under half the foot bears
        ["--rise", "0.25", "--going", "0.6", "--steps", "3"],  # out of reach
        ["--rise", "0.9", "--going", "0.3", "--steps", "3"],  # not a stair
    ):
        assert main(["stairs", *args, "-o", str(tmp_path / "x.csv")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 3 and "does not fit" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_climb_with_an_identified_model(tmp_path, capsys):
    """--model: the subject's terms that extend (marked by the identification, within a
    rigid segment's bound) drive the free segments, Winter's gravity the rest; phase-local
    fits are listed as unused, with why, and the climb stays a climb."""
    from identify.extent import mark_terms
    from pipeline.core.skeleton import Skeleton
    from synth.control.anthropometry import gravity_terms

    lengths = dict(Skeleton.from_height(1.75).segment_lengths_m)

    def model(name, f_terms, std=0.0):
        doc = {"dofs": {}}
        for dof, terms in f_terms.items():
            rhs = [[t, -c] for t, c in terms] + [[f"u_{dof}", 1.0]]
            entry = {"phase": "SS", "role": "swing", "rhs": rhs}
            entry |= {"coef_std": [std * abs(c) for _, c in rhs], "inclusion": [1.0] * len(rhs)}
            entry["extent"] = [m.as_json() for m in mark_terms(dof, entry)]
            doc["dofs"][dof] = {"phases": [entry]}
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(doc))
        return path

    winter = gravity_terms(lengths)
    # a gait's stance-leg models (identified on tracked walk_clean) taken as the swing
    # leg's: a weak hip, a shank pushed forward, a stiff swaying foot
    wrong = {
        "trunk": [("cos(trunk)", 14.6)],
        "thigh_l": [("cos(thigh_l)", 46.0)],
        "shank_l": [
            ("cos(shank_l)", -78.17),
            ("shank_l_dot", -19.73),
            ("sin(shank_l - thigh_l)*thigh_l_dot**2", 9.35),
            ("sin(shank_l - foot_l)*foot_l_dot**2", -22.8),
        ],
        "thigh_r": [("cos(thigh_r)", 11.2)],
        "foot_r": [("cos(foot_r)", -377.14), ("sin(foot_r)", 224.21), ("foot_r_dot", 58.34)],
    }
    args = ["--rise", "0.17", "--going", "0.28", "--steps", "4", "--height-m", "1.75"]
    reports = {}
    for name, terms in (("winter", winter), ("wrong", wrong)):
        out = tmp_path / name / "climb.csv"
        assert main(["stairs", *args, "--model", str(model(name, terms)), "-o", str(out)]) == 0
        reports[name] = json.loads((tmp_path / name / "climb_report.json").read_text())
        _check_climb(reports[name], StairSpec(rise_m=0.17, going_m=0.28, steps=4))
    # Winter's own gravity, marked physical: every free segment's term from the subject
    used = {t["dof"]: t for t in reports["winter"]["model_terms"]["subject"]}
    assert set(used) == set(winter)
    assert used["thigh_l"]["coef"] == pytest.approx(winter["thigh_l"][0][1])
    terms = reports["wrong"]["model_terms"]
    by = {(t["dof"], t["term"]): t for t in terms["unused"]}
    # the right sign within a rigid trunk's bound: the subject's; 46 > a thigh's 35.6
    assert [t["dof"] for t in terms["subject"]] == ["trunk", "thigh_r"]
    assert "beyond a rigid thigh_l" in by[("thigh_l", "cos(thigh_l)")]["why"]
    assert "sign contradicts" in by[("shank_l", "cos(shank_l)")]["why"]
    assert "damping" in by[("shank_l", "shank_l_dot")]["why"]
    assert "no rigid-body coupling" in by[("shank_l", "sin(shank_l - foot_l)*foot_l_dot**2")]["why"]
    assert "stiffness" in by[("foot_r", "sin(foot_r)")]["why"]
    defaults = {t["dof"] for t in terms["default"]}
    assert {"thigh_l", "shank_l", "foot_l", "shank_r", "foot_r"} <= defaults
    out_lines = capsys.readouterr().out
    assert "the subject's terms: trunk cos(trunk), thigh_r cos(thigh_r);" in out_lines
    # an ensemble that cannot tell the sign: nothing from the subject
    vague = tmp_path / "vague" / "climb.csv"
    assert (
        main(["stairs", *args, "--model", str(model("vague", winter, 0.6)), "-o", str(vague)]) == 0
    )
    report = json.loads((tmp_path / "vague" / "climb_report.json").read_text())
    assert report["model_terms"]["subject"] == []


def test_impossible_task_names_phase_dof_and_bound():
    """Steps out of the figure's reach are refused from the key postures, before any
    TPBVP is solved: the message names the phase, the DOFs and the bound."""
    import time

    from synth.stairs.climb import StairsInfeasible

    t0 = time.perf_counter()
    with pytest.raises(StairsInfeasible) as info:
        climb_stairs(StairSpec(rise_m=0.25, going_m=0.6, steps=3))
    assert time.perf_counter() - t0 <= 1.0
    msg = str(info.value)
    assert msg.startswith("lift-off of step 3 (the l swing)")
    assert "thigh_l, shank_l reach at most 0.846 m" in msg and "40 deg" in msg


def _check_continuity(motion) -> None:
    fps = motion.fps
    assert np.abs(np.diff(motion.angles_rad, axis=0)).max() < np.radians(10)
    assert np.abs(np.diff(motion.angles_rad, 2, axis=0)).max() * fps**2 < 400


@pytest.mark.parametrize(("rise", "going", "steps"), [(0.20, 0.25, 3), (0.18, 0.22, 4)])
def test_descent_figures(tmp_path, rise, going, steps):
    """Issue 19's descents (`--down`): each foot lands toe-first on the tread below, then
    settles on it within 5 mm; toe and heel >= 2 cm over every nosing they pass; nothing
    more than 2 mm inside the stairs."""
    out = tmp_path / "down.csv"
    args = ["stairs", "--rise", str(rise), "--going", str(going), "--steps", str(steps)]
    assert main([*args, "--down", "-o", str(out)]) == 0
    report = json.loads((tmp_path / "down_report.json").read_text())
    motion = read_motion(out)
    # the top landing, the treads below it, the ground after the last riser
    heights = [t["height_m"] for t in motion.stairs]
    assert heights == pytest.approx([rise * (steps - k) for k in range(steps + 1)])
    assert len(report["contacts"]) == steps + 1
    foot = motion.skeleton.length("foot_l")
    for c in report["contacts"]:
        assert c["within_tread"], c
        assert c["height_error_m"] <= 0.005
        assert c["touchdown_foot_deg"] < -10  # toe first (plantarflexed)
        assert c["touchdown_along_fraction"] >= 0.6  # on the ball or the toe
        assert c["bearing_fraction"] >= 0.5
    # on these goings (shorter than the foot) the toes stand over the edge of every tread
    # above the ground, the heel 2 cm in front of the riser behind
    for c in report["contacts"][:-2]:
        assert c["toes_over_edge_m"] == pytest.approx(foot + 0.02 - going, abs=0.002)
    assert report["max_penetration_m"] <= 0.002
    assert len(report["nosing_clearance"]) >= steps - 1
    assert report["min_nosing_clearance_m"] >= 0.02
    assert len(report["heel_nosing_clearance"]) >= steps + 1
    assert report["min_heel_nosing_clearance_m"] >= 0.02
    assert report["hip_rise_m"] == pytest.approx(-steps * rise, abs=0.02)
    assert report["stance_skate_mm_per_frame"]["max"] <= 1.0
    _check_continuity(motion)


def test_flat_landing_between_flights(tmp_path):
    """`--landing-after K`: a level stretch at K rises, crossed in steps of the flight's
    rhythm; the figures of a climb hold on it."""
    out = tmp_path / "landing.csv"
    args = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "3", "--landing-after", "1"]
    assert main([*args, "-o", str(out)]) == 0
    report = json.loads((tmp_path / "landing_report.json").read_text())
    treads = report["treads"]
    assert [t["height_m"] for t in treads] == pytest.approx([0.17, 0.34, 0.51])
    depth = treads[0]["x1_m"] - treads[0]["x0_m"]
    assert depth >= 0.8 and depth / 0.28 == pytest.approx(round(depth / 0.28))
    on_landing = [c for c in report["contacts"] if c["tread_height_m"] == pytest.approx(0.17)]
    assert len(on_landing) == round(depth / 0.28)
    for c in report["contacts"]:
        assert c["within_tread"] and c["height_error_m"] <= 0.005, c
    assert report["max_penetration_m"] <= 0.002
    assert report["min_nosing_clearance_m"] >= 0.02
    assert report["hip_rise_m"] == pytest.approx(0.51, abs=0.02)
    _check_continuity(read_motion(out))


def test_descent_across_a_landing_clears_its_edge():
    """Issue 19: down across a landing (0.18 x 0.22 m, 4 steps, after 2), the swing from
    the landing onto its edge place (the toes over the edge) passes the edge >= 2 cm."""
    spec = StairSpec(rise_m=0.18, going_m=0.22, steps=4, down=True, landing_after=2)
    motion, stats = climb_stairs(spec)
    report = stairs_report(motion, stats)
    assert report["min_nosing_clearance_m"] >= 0.02
    assert report["min_heel_nosing_clearance_m"] >= 0.02
    assert report["max_penetration_m"] <= 0.002
    for c in report["contacts"]:
        assert c["within_tread"] and c["height_error_m"] <= 0.005, c
    assert report["hip_rise_m"] == pytest.approx(-0.72, abs=0.02)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--going", "0.155"], "does not fit"),  # below 0.6 of the 0.266 m foot
        (["--going", "0.155", "--down"], "does not fit"),
        (["--going", "0.25", "--landing-after", "0"], "--landing-after must be 1 to 2"),
        (["--going", "0.25", "--landing-after", "3"], "--landing-after must be 1 to 2"),
    ],
)
def test_bad_stairs_input_exit_2(tmp_path, capsys, args, says):
    out = tmp_path / "out" / "x.csv"
    assert main(["stairs", "--rise", "0.17", "--steps", "3", *args, "-o", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and says in err[0], err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("landing_after", [None, 2])
def test_descent_of_a_going_the_foot_fits(tmp_path, landing_after):
    """Issue 19 item 5: down 0.17 x 0.28 m, 4 steps (a going the 0.266 m foot just fits:
    the heel some 7 mm in front of the riser behind), with and without a landing. Each
    foot lifts off its tread straight up before it swings on, so its heel never goes back
    into the riser behind: landings on the treads within 5 mm, toe and heel >= 2 cm over
    every nosing, nothing more than 2 mm inside the stairs."""
    out = tmp_path / "down.csv"
    args = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "4", "--down"]
    args += ["--landing-after", str(landing_after)] if landing_after else []
    assert main([*args, "-o", str(out)]) == 0
    report = json.loads((tmp_path / "down_report.json").read_text())
    motion = read_motion(out)
    assert report["hip_rise_m"] == pytest.approx(-0.68, abs=0.02)
    # one landing per tread below the top (a flat landing: one per going on it)
    assert len(report["contacts"]) == 5 + (2 if landing_after else 0)
    for c in report["contacts"]:
        assert c["within_tread"], c
        assert c["height_error_m"] <= 0.005
    assert report["min_nosing_clearance_m"] >= 0.02
    assert report["min_heel_nosing_clearance_m"] >= 0.02
    assert report["max_penetration_m"] <= 0.002
    # independently of the report: no sole point behind a riser below its top, nor
    # under a tread, in any frame
    deepest_m = _deepest_brute_m(motion)
    assert deepest_m <= 0.002
    assert report["max_penetration_m"] == pytest.approx(deepest_m, abs=1e-3)
    _check_continuity(motion)
