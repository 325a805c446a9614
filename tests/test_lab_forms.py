"""Lab-file forms (issue 22): a C3D's own EVENT group, trial ends where a used marker is
unseen, trials that turn; synthetic files made here from a known walk."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.core.cycles import double_support_fraction, events_double_support
from pipeline.exchange.importing import import_markers
from pipeline.exchange.labfiles import marker_points_m
from pipeline.exchange.labread import read_c3d_events
from pipeline.formats.motion_io import read_motion
from pipeline.formats.trc import write_trc

from .conftest import REPO, SAMPLES

LAB = REPO.parent / "shared" / "data" / "lab"
#: C3D event labels and contexts of the biped's events
C3D_NAMES = {"heel_strike": "Foot Strike", "toe_off": "Foot Off"}


@pytest.fixture(scope="module")
def walk():
    return read_motion(SAMPLES / "walk_clean_motion.csv")


def _map(tmp_path, names) -> str:
    path = tmp_path / "map.toml"
    path.write_text("[markers]\n" + "\n".join(f'{n} = "{n}"' for n in names) + "\n")
    return str(path)


def write_c3d_with_events(path, names, xyz_m, rate_hz, events, *, first_frame):
    """A C3D of ``xyz_m`` (n, m, 3) in mm with an EVENT group; ``events``: biped event
    name -> times from the trial's first frame, stored as Vicon does (seconds from the
    capture's frame 1)."""
    import c3d

    writer = c3d.Writer(point_rate=rate_hz, point_units="mm  ")
    frames = []
    for i in range(len(xyz_m)):
        pts = np.zeros((len(names), 5), np.float32)
        pts[:, :3] = 1000 * xyz_m[i]
        frames.append((pts, np.zeros((0, 0), np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(list(names))
    writer.set_start_frame(first_frame)
    items = [
        ("Left" if key.endswith("_l") else "Right", C3D_NAMES[key[:-2]], t)
        for key, times in events.items()
        for t in times
    ]
    group = writer.get_create("EVENT")
    group.add("USED", "", 2, "<H", len(items))
    group.add_str("CONTEXTS", "", "".join(c.ljust(16) for c, _, _ in items), 16, len(items))
    group.add_str("LABELS", "", "".join(lb.ljust(16) for _, lb, _ in items), 16, len(items))
    start_s = (first_frame - 1) / rate_hz
    times = np.array([[0.0, start_s + t] for _, _, t in items], "<f4")
    group.add("TIMES", "", 4, None, times.tobytes(), 2, len(items))
    with open(path, "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data"
        writer.write(fh)


def test_c3d_events_set_the_phases_and_are_compared(tmp_path, walk):
    """The file's events (a subset, one moved 3 frames from the feet's) set the phases;
    the detected ones are reported beside them; the trial's start frame is honoured."""
    names, xyz = marker_points_m(walk)
    dt = 1.0 / walk.fps
    given = {k: v[:2] for k, v in walk.events.items()}
    given["heel_strike_l"] = [given["heel_strike_l"][0] + 3 * dt, given["heel_strike_l"][1]]
    src = tmp_path / "trial.c3d"
    write_c3d_with_events(src, names, xyz, walk.fps, given, first_frame=301)
    read = read_c3d_events(src)
    for key, times in given.items():
        np.testing.assert_allclose(read[key], times, atol=1e-4)
    report = import_markers(src, tmp_path / "out", map_path=_map(tmp_path, names))
    source = report["events_source"]
    assert "EVENT" in source["phases_from"]
    assert len(source["per_event"]) == sum(map(len, given.values()))
    # the feet give the moved strike 3 frames (50 ms) earlier than the file says
    moved = next(r for r in source["per_event"] if r["event"] == "heel_strike_l")
    assert moved["difference_ms"] == pytest.approx(-50.0, abs=1.0)
    motion = read_motion(tmp_path / "out" / "motion.csv")
    for key, times in given.items():
        for t in times:
            assert np.min(np.abs(np.asarray(motion.events[key]) - t)) < 0.5 * dt, (key, t)
    # events the file does not give stay where the feet put them
    later = walk.events["heel_strike_r"][2]
    assert np.min(np.abs(np.asarray(motion.events["heel_strike_r"]) - later)) < 3 * dt
    assert report["double_support_fraction"] == pytest.approx(
        np.mean(motion.contact.sum(axis=1) == 2), abs=0.06
    )
    # the feet alone find the walk's own double support (its phases from its soles)
    assert source["double_support_fraction_detected"] == pytest.approx(
        double_support_fraction(walk.contact, walk.events, walk.time_s), abs=0.01
    )
    # the file's events alone: the share over the cycles they bound, read back
    assert source["double_support_fraction_file"] == pytest.approx(
        events_double_support(given), abs=1e-4
    )


def test_unseen_trial_ends_are_trimmed(tmp_path, walk):
    names, xyz = marker_points_m(walk)
    xyz = xyz.copy()
    k = names.index("ankle_l")
    xyz[:12, k] = np.nan
    xyz[-5:, k] = 0.0  # a lab's "0 0 0" gap
    src = tmp_path / "trial.trc"
    write_trc(src, names=names, time_s=walk.time_s, xyz_m=xyz)
    report = import_markers(src, tmp_path / "out", map_path=_map(tmp_path, names))
    assert report["details"]["trimmed_unseen"] == {"start_frames": 12, "end_frames": 5}
    assert report["frames"] == walk.n_frames - 17
    motion = read_motion(tmp_path / "out" / "motion.csv")
    assert motion.time_s[0] == 0.0
    np.testing.assert_allclose(motion.angles_rad, walk.angles_rad[12:-5], atol=2e-3)


def _turned(walk, degrees: float) -> tuple[list, np.ndarray]:
    """The walk's markers with its second half turned about the vertical (y) through the
    hip at the middle frame, the body 0.2 m wide."""
    names, xyz = marker_points_m(walk)
    xyz = xyz.copy()
    xyz[..., 2] = np.where([n.endswith("_l") for n in names], -0.1, 0.1)
    mid = walk.n_frames // 2
    pivot = xyz[mid, names.index("hip")].copy()
    a = np.radians(degrees)
    rot = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    xyz[mid:] = (xyz[mid:] - pivot) @ rot.T + pivot
    return names, xyz


def test_a_trial_that_turns_is_refused_or_cut(tmp_path, walk, capsys):
    names, xyz = _turned(walk, 90.0)
    src = tmp_path / "turn.trc"
    write_trc(src, names=names, time_s=walk.time_s, xyz_m=xyz)
    args = ["import", str(src), "--map", _map(tmp_path, names)]
    assert main([*args, "-o", str(tmp_path / "refused")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a straight walk" in err[0] and "--straight-part" in err[0]
    assert not (tmp_path / "refused").exists()
    assert main([*args, "--straight-part", "-o", str(tmp_path / "cut")]) == 0
    report = json.loads((tmp_path / "cut" / "import_report.json").read_text())
    heading = report["details"]["heading"]
    assert heading["trial_turn_deg"] == pytest.approx(90.0, abs=5.0)
    assert heading["kept_turn_deg"] <= 20.0
    a, b = heading["kept_frames"]
    mid = walk.n_frames // 2
    # one of the two straight halves, most of it
    assert b < mid + 40 or a > mid - 40
    assert b - a >= 0.6 * mid
    # a slight drift stays a straight walk
    names, xyz = _turned(walk, 8.0)
    write_trc(src, names=names, time_s=walk.time_s, xyz_m=xyz)
    report = import_markers(src, tmp_path / "drift", map_path=_map(tmp_path, names))
    assert report["frames"] == walk.n_frames
    assert report["details"]["heading"]["trial_turn_deg"] == pytest.approx(8.0, abs=3.0)


#: Detected events against the file's EVENT group, largest difference, ms (README).
EVENT_AGREEMENT_MS = {"pig_walk_HC055A09.c3d": 20.0, "pig_lower_walk.c3d": 10.0}


@pytest.mark.parametrize("name", sorted(EVENT_AGREEMENT_MS))
def test_plugin_gait_events_against_the_file(name, tmp_path):
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path)
    source = report["events_source"]
    assert "EVENT" in source["phases_from"] and not source["not_detected"]
    assert source["max_abs_difference_ms"] <= EVENT_AGREEMENT_MS[name] + 0.5  # float32 times
    given = read_c3d_events(path)
    for key, times in given.items():
        for t in times:
            assert np.min(np.abs(np.asarray(report["events"][key]) - t)) <= 0.005 + 1e-9


@pytest.mark.parametrize(
    ("name", "ok"),
    [
        ("figure8_walk_inches.bvh", False),
        ("cmu_131_02_start_walk_stop.bvh", True),
        ("opensim_moco_markers_walk.trc", True),
        ("walk_no_toe_joint.bvh", True),
    ],
)
def test_lab_trials_straight_or_refused(name, ok, tmp_path, capsys):
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    code = main(["import", str(path), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == (0 if ok else 2)
    assert err.count("\n") == (0 if ok else 1)
    if not ok:
        assert "not a straight walk" in err
        assert main(["import", str(path), "--straight-part", "-o", str(tmp_path / "cut")]) == 0


def test_opensim_rajagopal_set(tmp_path):
    path = LAB / "opensim_moco_markers_walk.trc"
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path)
    assert report["details"]["marker_set"] == "OpenSim Rajagopal walking set full body"
    motion = read_motion(tmp_path / "motion.csv")
    from pipeline.core.motion import clinical_angles_deg

    clinical = clinical_angles_deg(motion)
    for side in "lr":
        assert 50.0 <= np.max(clinical[f"knee_flexion_{side}"]) <= 75.0
        assert 35.0 <= np.ptp(clinical[f"hip_flexion_{side}"]) <= 55.0


def test_run_refuses_a_scale_for_a_lab_file(tmp_path, walk, capsys):
    """``run --height-m`` / ``--calibration`` on a lab file (in its own units): exit 2,
    one line, nothing written, rather than the option silently ignored (item 8)."""
    names, xyz = marker_points_m(walk)
    src = tmp_path / "trial.trc"
    write_trc(src, names=names, time_s=walk.time_s, xyz_m=xyz)
    capsys.readouterr()
    for option in (["--height-m", "1.8"], ["--calibration", str(tmp_path / "cal.json")]):
        out = tmp_path / "out"
        assert main(["run", str(src), *option, "-o", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(src) in err[0] and "own units" in err[0]
        assert not out.exists()
