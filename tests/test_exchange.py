"""Import / export: BVH, MOT, C3D, TRC read back by libraries; lab files in; bad input."""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.core.motion import clinical_angles_deg
from pipeline.core.skeleton import MARKERS, SEGMENTS
from pipeline.exchange import export_motion, write_bvh
from pipeline.exchange.importing import import_markers
from pipeline.exchange.labfiles import marker_points_m
from pipeline.formats.markers_io import FILLED, MEASURED, read_markers
from pipeline.formats.motion_io import read_motion, write_motion
from pipeline.formats.trc import read_trc, write_trc

from .conftest import SAMPLES, SHARED_TRC


@pytest.fixture(scope="module")
def walk():
    return read_motion(SAMPLES / "walk_clean_motion.csv")


def _bvh_angles_by_library(path, skeleton) -> dict[str, np.ndarray]:
    """Segment angles from bvhio's world joint positions (its own forward kinematics)."""
    import bvhio

    root = bvhio.readAsHierarchy(str(path))
    joints = {j.Name: j for j, _, _ in root.layout()}
    names = ["hip", "shoulder"] + [f"{p}_{s}" for s in "lr" for p in ("knee", "ankle", "toe")]
    n = len(root.Keyframes)
    pos = {k: np.zeros((n, 2)) for k in names}
    for i in range(n):
        root.loadPose(i)
        for k in names:
            p = joints[k].PositionWorld
            pos[k][i] = (p.x, p.y)

    def angle(a, b):
        d = pos[b] - pos[a]
        return np.arctan2(d[:, 1], d[:, 0])

    ax, ay = skeleton.ankle_in_foot_m
    out = {"trunk": angle("hip", "shoulder")}
    for s in "lr":
        out[f"thigh_{s}"] = angle("hip", f"knee_{s}")
        out[f"shank_{s}"] = angle(f"knee_{s}", f"ankle_{s}")
        rest = np.arctan2(-ay, skeleton.length(f"foot_{s}") - ax)
        out[f"foot_{s}"] = angle(f"ankle_{s}", f"toe_{s}") - rest
    return out


def _assert_angles(got: dict, motion, tol: float) -> None:
    for k, name in enumerate(SEGMENTS):
        diff = np.angle(np.exp(1j * (got[name] - motion.angles_rad[:, k])))
        assert np.abs(diff).max() < tol, (name, np.abs(diff).max())


def test_bvh_read_back_by_bvhio(tmp_path, walk):
    import bvhio

    path = tmp_path / "walk.bvh"
    write_bvh(path, walk)
    bvh = bvhio.readAsBvh(str(path))
    assert bvh.FrameCount == walk.n_frames
    assert bvh.FrameTime == pytest.approx(1 / walk.fps, rel=1e-6)
    # joint rotations as the library parsed them: z only, relative to the parent
    rot = {}
    stack = [bvh.Root]
    while stack:
        j = stack.pop()
        stack.extend(j.Children)
        q = np.array(
            [[k.Rotation.w, k.Rotation.x, k.Rotation.y, k.Rotation.z] for k in j.Keyframes]
        )
        assert np.abs(q[:, 1:3]).max() < 1e-6  # no rotation out of the sagittal plane
        rot[j.Name] = np.degrees(2 * np.arctan2(q[:, 3], q[:, 0]))
    from pipeline.exchange import bvh_segment_angles

    _assert_angles(bvh_segment_angles(rot), walk, 1e-6)
    # and the joints where the library's own forward kinematics puts them
    _assert_angles(_bvh_angles_by_library(path, walk.skeleton), walk, 1e-5)
    hip = np.array([[k.Position.x, k.Position.y] for k in bvh.Root.Keyframes])
    np.testing.assert_allclose(hip, walk.hip_xy_m, atol=1e-6)


def test_mot_c3d_and_trc_exports(tmp_path, walk):
    import c3d

    mot = tmp_path / "walk.mot"
    assert (
        main(["export", str(SAMPLES / "walk_clean_motion.csv"), "--to", "mot", "-o", str(mot)]) == 0
    )
    lines = mot.read_text().splitlines()
    end = lines.index("endheader")
    assert f"nRows={walk.n_frames}" in lines[:end] and "inDegrees=yes" in lines[:end]
    cols = lines[end + 1].split("\t")
    table = np.loadtxt(lines[end + 2 :], delimiter="\t")
    clinical = clinical_angles_deg(walk)
    np.testing.assert_allclose(table[:, cols.index("time")], walk.time_s, atol=1e-7)
    np.testing.assert_allclose(
        table[:, cols.index("knee_angle_r")], clinical["knee_flexion_r"], atol=1e-6
    )
    path = tmp_path / "walk.c3d"
    export_motion(walk, path, to="c3d")
    with open(path, "rb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data"
        reader = c3d.Reader(fh)
        assert reader.point_rate == pytest.approx(walk.fps)
        assert reader.get("POINT:UNITS").string_value.strip() == "m"
        labels = [s.strip() for s in reader.point_labels]
        got = np.stack([p[:, :3] for _, p, _ in reader.read_frames()])
    names, truth = marker_points_m(walk)
    assert labels == names
    np.testing.assert_allclose(got, truth, atol=1e-5)  # C3D stores float32
    trc = tmp_path / "walk.trc"
    export_motion(walk, trc, to="trc")
    back = read_trc(trc)
    assert list(back.names) == list(MARKERS)
    np.testing.assert_allclose(back.in_metres(), truth, atol=1e-6)


def test_c3d_with_a_map_in_a_z_up_lab(tmp_path, walk):
    """A known gait in a lab whose vertical is z and whose walkway runs along -y."""
    import c3d

    names, xyz = marker_points_m(walk)
    lab = np.zeros_like(xyz)
    lab[..., 0] = np.where([n.endswith("_l") for n in names], -0.1, 0.1)  # body width
    lab[..., 1] = -xyz[..., 0] + 2.0  # forward is -y
    lab[..., 2] = xyz[..., 1]  # up is z
    labels = [f"M{k:02d}" for k in range(len(names))]
    writer = c3d.Writer(point_rate=float(walk.fps), point_units="mm  ")
    frames = []
    for i in range(walk.n_frames):
        pts = np.zeros((len(names), 5), np.float32)
        pts[:, :3] = 1000 * lab[i]
        if 20 <= i < 26:  # a short gap in one marker
            pts[3, 3] = -1
        frames.append((pts, np.zeros((0, 0), np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(labels)
    src = tmp_path / "lab.c3d"
    with open(src, "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data"
        writer.write(fh)
    # without a map: one line, exit 2, nothing written
    assert main(["import", str(src), "-o", str(tmp_path / "none")]) == 2
    assert not (tmp_path / "none").exists()
    mapping = "\n".join(f'{n} = "{lb}"' for n, lb in zip(names, labels, strict=True))
    (tmp_path / "map.toml").write_text("[markers]\n" + mapping + "\n")
    out = tmp_path / "imported"
    report = import_markers(src, out, map_path=tmp_path / "map.toml")
    got = read_motion(out / "motion.csv")
    assert got.n_frames == walk.n_frames and report["frames_with_filled_markers"] == 6
    # the gap is marked on the markers drawn from the gapped one (it and those below it
    # in its chain), the others stay measured
    status = read_markers(out / "markers.csv").status
    assert names[3] == "ankle_l"
    for k, marker in enumerate(MARKERS):
        below = marker in ("ankle_l", "heel_l", "toe_l")
        assert np.all(status[20:26, k] == (FILLED if below else MEASURED)), marker
    assert np.all(status[:20] == MEASURED) and np.all(status[26:] == MEASURED)
    gap = np.zeros(walk.n_frames, bool)
    gap[20:26] = True
    np.testing.assert_allclose(got.angles_rad[~gap], walk.angles_rad[~gap], atol=2e-3)
    np.testing.assert_allclose(got.angles_rad[gap], walk.angles_rad[gap], atol=0.02)  # filled
    for seg in SEGMENTS:
        assert got.skeleton.length(seg) == pytest.approx(walk.skeleton.length(seg), rel=0.01)
    assert got.events.keys() == walk.events.keys()


def test_a_marker_never_seen(tmp_path, walk, capsys):
    """An unused marker never seen changes nothing; a used one is refused by name."""
    names, xyz = marker_points_m(walk)
    xyz3 = np.concatenate([xyz, np.full((len(xyz), 1, 3), np.nan)], axis=1)
    src = tmp_path / "lab.trc"
    write_trc(src, names=[*names, "EXTRA"], time_s=walk.time_s, xyz_m=xyz3)
    mapping = dict(zip(names, names, strict=True))
    (tmp_path / "map.toml").write_text(
        "[markers]\n" + "\n".join(f'{k} = "{v}"' for k, v in mapping.items()) + "\n"
    )
    args = ["import", str(src), "--map", str(tmp_path / "map.toml")]
    assert main([*args, "-o", str(tmp_path / "ok")]) == 0
    mapping["toe_l"] = "EXTRA"
    (tmp_path / "map.toml").write_text(
        "[markers]\n" + "\n".join(f'{k} = "{v}"' for k, v in mapping.items()) + "\n"
    )
    capsys.readouterr()
    assert main([*args, "-o", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "marker EXTRA" in err[0] and str(src) in err[0]
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize(
    "leg, unit",
    [(0.85, "m"), (85.0, "cm"), (45.0, "cm"), (33.5, "in"), (850.0, "mm")],
)
def test_bvh_units_from_the_leg(leg, unit):
    """A hip-to-ankle distance in the file's units tells them (a child in cm stays cm)."""
    from pipeline.exchange.bvhread import bvh_unit

    assert bvh_unit(leg)[0] == unit


def test_bvh_promising_more_frames_than_it_holds(tmp_path, walk):
    """``Frames:`` above the rows present: what is there is read (bvhio alone hangs)."""
    bvh = tmp_path / "walk.bvh"
    write_bvh(bvh, walk)
    text = bvh.read_text()
    count = int(re.search(r"Frames:\s*(\d+)", text).group(1))
    bvh.write_text(text.replace(f"Frames: {count}", f"Frames: {count + 40}"))
    assert main(["import", str(bvh), "-o", str(tmp_path / "in")]) == 0
    got = read_motion(tmp_path / "in" / "motion.csv")
    assert got.n_frames == count
    details = json.loads((tmp_path / "in" / "import_report.json").read_text())["details"]
    assert (details["frames_declared"], details["frames_present"]) == (count + 40, count)


def test_bvh_import_of_an_exported_walk(tmp_path, walk):
    bvh = tmp_path / "walk.bvh"
    write_bvh(bvh, walk)
    assert main(["import", str(bvh), "-o", str(tmp_path / "in")]) == 0
    got = read_motion(tmp_path / "in" / "motion.csv")
    # the joints come back through bvhio's float32 poses; the heel from the rest pose
    np.testing.assert_allclose(got.angles_rad, walk.angles_rad, atol=1e-4)
    for seg in SEGMENTS:
        assert got.skeleton.length(seg) == pytest.approx(walk.skeleton.length(seg), rel=1e-4)
    # a BVH as other tools write it (bvhio here): Mixamo joint names, no heel joints
    import bvhio

    container = bvhio.readAsBvh(str(bvh))
    rename = {"hip": "Hips", "trunk": "Spine", "shoulder": "Neck"}
    for s, side in (("l", "Left"), ("r", "Right")):
        rename |= {f"hip_{s}": f"{side}UpLeg", f"knee_{s}": f"{side}Leg"}
        rename |= {f"ankle_{s}": f"{side}Foot", f"toe_{s}": f"{side}ToeBase"}
    stack = [container.Root]
    while stack:
        j = stack.pop()
        j.Children = [c for c in j.Children if not c.Name.startswith("heel")]
        j.Name = rename.get(j.Name, j.Name)
        stack.extend(j.Children)
    bvhio.writeBvh(str(tmp_path / "mixamo.bvh"), container)
    assert main(["import", str(tmp_path / "mixamo.bvh"), "-o", str(tmp_path / "mx")]) == 0
    got = read_motion(tmp_path / "mx" / "motion.csv")
    # the rest pose's flat feet give the foot angle; the heel sits by proportion
    np.testing.assert_allclose(got.angles_rad, walk.angles_rad, atol=1e-4)
    # no toe joints either: the ankle's End Site is the toe (as a skeleton that ends at
    # the foot writes it)
    stack = [container.Root]
    while stack:
        j = stack.pop()
        toes = [c for c in j.Children if c.Name.endswith("ToeBase")]
        if toes:
            j.Children = []
            j.EndSite = toes[0].Offset
        stack.extend(j.Children)
    bvhio.writeBvh(str(tmp_path / "no_toe.bvh"), container)
    assert main(["import", str(tmp_path / "no_toe.bvh"), "-o", str(tmp_path / "nt")]) == 0
    got = read_motion(tmp_path / "nt" / "motion.csv")
    np.testing.assert_allclose(got.angles_rad, walk.angles_rad, atol=1e-4)
    # a BVH without a leg chain
    text = bvh.read_text().replace("knee_l", "elbow_a").replace("knee_r", "elbow_b")
    (tmp_path / "arm.bvh").write_text(text)
    assert main(["import", str(tmp_path / "arm.bvh"), "-o", str(tmp_path / "arm")]) == 2


def test_bad_lab_files(tmp_path, capsys):
    import c3d

    empty = tmp_path / "empty.c3d"
    empty.write_bytes(b"\x00" * 512)
    assert main(["import", str(empty), "-o", str(tmp_path / "o")]) == 2
    # a well-formed C3D with analog channels only
    writer = c3d.Writer(point_rate=60.0, analog_rate=60.0)
    writer.add_frames(
        [(np.zeros((0, 5), np.float32), np.zeros((1, 1), np.float32)) for _ in range(5)]
    )
    writer.set_analog_labels(["EMG1"])
    with open(tmp_path / "emg.c3d", "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(fh)
    assert main(["import", str(tmp_path / "emg.c3d"), "-o", str(tmp_path / "o")]) == 2
    trc = tmp_path / "odd.trc"
    t = np.arange(10) / 60
    write_trc(
        trc, names=["A", "B"], time_s=t, xyz_m=np.random.default_rng(0).normal(size=(10, 2, 3))
    )
    assert main(["import", str(trc), "-o", str(tmp_path / "o")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 3 and "holds no points" in err[1] and "unknown markers" in err[2]
    assert not (tmp_path / "o").exists()


def test_opensim_trial_import_and_round_trip(tmp_path, opensim_trc):
    out = tmp_path / "trial"
    assert main(["import", str(SHARED_TRC), "-o", str(out)]) == 0
    motion = read_motion(out / "motion.csv")
    for name in ("markers.csv", "markers.trc", "motion.json", "import_report.json"):
        assert (out / name).is_file()
    clinical = clinical_angles_deg(motion)
    for i, side in enumerate("lr"):
        swing = motion.contact[:, i] == 0
        peak = clinical[f"knee_flexion_{side}"][swing].max()
        assert 50 <= peak <= 75, (side, peak)
    from pipeline.exchange.reference import reference_points, segment_lengths_3d

    _, _, points3, _ = reference_points(opensim_trc)
    for name, lengths in segment_lengths_3d(points3).items():
        assert np.max(np.abs(lengths / np.median(lengths) - 1)) < 0.02, name
    # the same trial starting 1 s later imports the same, events included
    shifted = tmp_path / "later.trc"
    write_trc(
        shifted,
        names=opensim_trc.names,
        time_s=opensim_trc.time_s + 1.0,
        xyz_m=opensim_trc.in_metres(),
        rate_hz=opensim_trc.rate_hz,
    )
    assert main(["import", str(shifted), "-o", str(tmp_path / "later")]) == 0
    later = read_motion(tmp_path / "later" / "motion.csv")
    np.testing.assert_allclose(later.time_s, motion.time_s, atol=1e-6)
    for key, times in motion.events.items():
        np.testing.assert_allclose(later.events[key], times, atol=1e-6)
    # TRC -> motion -> BVH -> (bvhio) -> the same angles
    bvh = tmp_path / "trial.bvh"
    assert main(["export", str(out / "motion.csv"), "--to", "bvh", "-o", str(bvh)]) == 0
    import bvhio

    container = bvhio.readAsBvh(str(bvh))
    rot = {}
    stack = [container.Root]
    while stack:
        j = stack.pop()
        stack.extend(j.Children)
        q = np.array([[k.Rotation.w, k.Rotation.z] for k in j.Keyframes])
        rot[j.Name] = np.degrees(2 * np.arctan2(q[:, 1], q[:, 0]))
    from pipeline.exchange import bvh_segment_angles

    _assert_angles(bvh_segment_angles(rot), motion, 1e-6)


def test_bvh_joint_names_of_other_tools():
    from pipeline.exchange.bvhread import _find_joints

    names = ["Hips", "Spine", "Neck"] + [
        f"{s}{part}" for s in "LR" for part in ("Femur", "Tibia", "Foot", "Toe", "Heel")
    ]
    found = _find_joints(names)
    assert found["upleg_l"] == "LFemur" and found["knee_r"] == "RTibia"
    assert found["ankle_l"] == "LFoot" and found["toe_r"] == "RToe"
    assert found["heel_l"] == "LHeel" and found["shoulder"] == "Neck"


def test_own_trc_imports_back(tmp_path):
    """``export --to trc`` then ``import``: the biped's own marker names are a built-in
    map; the angles come back exactly (the markers are the joints), the events within
    a frame."""
    motion = tmp_path / "w.csv"
    write_motion(motion, read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 150))
    assert main(["export", str(motion), "--to", "trc", "-o", str(tmp_path / "w.trc")]) == 0
    assert main(["import", str(tmp_path / "w.trc"), "-o", str(tmp_path / "imp")]) == 0
    a, b = read_motion(motion), read_motion(tmp_path / "imp" / "motion.csv")
    assert b.n_frames == a.n_frames
    d = np.angle(np.exp(1j * (a.angles_rad - b.angles_rad)))
    assert np.abs(d).max() <= 1e-5
    for key, times in a.events.items():
        assert np.allclose(times, b.events[key], atol=1.0 / a.fps), key


def test_a_c3d_cut_short(tmp_path, walk, capsys):
    """A C3D whose bytes end before the frames its header gives: exit 2, one line
    naming the file (the reader alone stops quietly at the end of the bytes)."""
    import c3d

    names, xyz = marker_points_m(walk)
    writer = c3d.Writer(point_rate=float(walk.fps), point_units="mm  ")
    frames = []
    for i in range(walk.n_frames):
        pts = np.zeros((len(names), 5), np.float32)
        pts[:, :3] = 1000 * xyz[i]
        frames.append((pts, np.zeros((0, 0), np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(list(names))
    whole = tmp_path / "whole.c3d"
    with open(whole, "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data"
        writer.write(fh)
    assert main(["import", str(whole), "-o", str(tmp_path / "whole")]) == 0
    data = whole.read_bytes()
    capsys.readouterr()
    for share in (0.3, 0.9):
        cut = tmp_path / f"cut{share}.c3d"
        cut.write_bytes(data[: int(share * len(data))])
        assert main(["import", str(cut), "-o", str(tmp_path / f"o{share}")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(cut) in err[0] and "cut short" in err[0]
        assert f"gives {walk.n_frames} frames" in err[0]


def test_a_bvh_in_inches(tmp_path, walk):
    """The walk's BVH written in inches (offsets and root positions): read at its size."""
    bvh = tmp_path / "walk.bvh"
    write_bvh(bvh, walk)
    head, _, motion = bvh.read_text().partition("MOTION")
    inch = 0.0254

    def offset(match):
        return "OFFSET " + " ".join(f"{float(v) / inch:.6f}" for v in match.group(1).split())

    head = re.sub(r"OFFSET\s+(\S+\s+\S+\s+\S+)", offset, head)
    lines = motion.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Frame Time")) + 1
    for i in range(start, len(lines)):
        values = lines[i].split()
        if values:  # the root's position channels come first
            values[:3] = [f"{float(v) / inch:.6f}" for v in values[:3]]
            lines[i] = " ".join(values)
    (tmp_path / "inches.bvh").write_text(head + "MOTION" + "\n".join(lines) + "\n")
    assert main(["import", str(tmp_path / "inches.bvh"), "-o", str(tmp_path / "in")]) == 0
    report = json.loads((tmp_path / "in" / "import_report.json").read_text())
    assert report["details"]["units"] == "in"
    got = read_motion(tmp_path / "in" / "motion.csv")
    for seg in SEGMENTS:
        assert got.skeleton.length(seg) == pytest.approx(walk.skeleton.length(seg), rel=1e-4)
