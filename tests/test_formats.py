"""motion.csv/json, markers.csv and TRC round trips; malformed input."""

import numpy as np
import pytest

from pipeline.core.errors import BadInput
from pipeline.core.skeleton import MARKERS
from pipeline.formats.markers_io import (
    FILLED,
    MEASURED,
    MISSING,
    MarkerTable,
    read_markers,
    write_markers,
)
from pipeline.formats.motion_io import read_motion, write_motion
from pipeline.formats.trc import read_trc, write_trc

from .conftest import standing_motion


def test_motion_round_trip(tmp_path):
    m = standing_motion(12).with_(
        stairs=({"x0_m": 1.0, "x1_m": 1.28, "height_m": 0.17},),
        extra={"calibration": {"px_per_m": 200.0}},
    )
    out = tmp_path / "deep" / "motion.csv"
    write_motion(out, m)
    assert (tmp_path / "deep" / "motion.json").is_file()
    back = read_motion(out)
    assert np.max(np.abs(back.angles_rad - m.angles_rad)) < 1e-8
    assert np.allclose(back.time_s, m.time_s, atol=1e-6)
    assert np.array_equal(back.contact, m.contact)
    assert list(back.phase) == list(m.phase)
    assert back.skeleton == m.skeleton
    assert back.stairs == m.stairs
    assert back.events == m.events
    assert back.extra["calibration"] == {"px_per_m": 200.0}
    assert back.fps == pytest.approx(60.0)


def test_markers_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    n, k = 7, len(MARKERS)
    uv = rng.uniform(0, 900, (n, k, 2))
    xy = rng.uniform(-1, 2, (n, k, 2))
    status = rng.choice([MEASURED, FILLED, MISSING], (n, k)).astype(np.int8)
    uv[status == MISSING] = np.nan
    xy[status == MISSING] = np.nan
    table = MarkerTable(MARKERS, np.arange(n), np.arange(n) / 60, uv, xy, status)
    write_markers(tmp_path / "markers.csv", table)
    back = read_markers(tmp_path / "markers.csv")
    assert back.names == MARKERS
    assert np.array_equal(back.status, status)
    assert np.allclose(back.uv_px, uv, atol=1e-3, equal_nan=True)
    assert np.allclose(back.xy_m, xy, atol=1e-6, equal_nan=True)


def test_trc_round_trip_with_gaps(tmp_path):
    rng = np.random.default_rng(1)
    xyz = rng.normal(size=(9, 3, 3))
    xyz[4, 1] = np.nan
    write_trc(tmp_path / "m.trc", names=["a", "b", "c"], time_s=np.arange(9) / 100, xyz_m=xyz)
    back = read_trc(tmp_path / "m.trc")
    assert back.names == ("a", "b", "c")
    assert back.rate_hz == pytest.approx(100.0)
    assert back.units == "m"
    assert np.allclose(back.xyz, xyz, atol=1e-6, equal_nan=True)
    assert np.isnan(back.xyz[4, 1]).all()


def test_trc_forms_labs_write(tmp_path):
    """OpenSim's double-tab header line, and gaps written as 0 0 0 (both read as the
    file means them: the header's values, the gap as missing)."""
    rows = [
        "PathFileType  4\t(X/Y/Z)\tlab.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate",
        "  100.0\t\t  100.0\t\t    3\t\t     2\t\t mm\t  100.0",
        "Frame#\tTime\tA\t\t\tB\t\t",
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2",
        "",
        "1\t0.00\t1.0\t2.0\t3.0\t4.0\t5.0\t6.0",
        "2\t0.01\t0.000\t0.000\t0.000\t4.5\t5.5\t6.5",
        "3\t0.02\t1.2\t2.2\t3.2\t\t\t",
    ]
    (tmp_path / "lab.trc").write_text("\n".join(rows) + "\n")
    back = read_trc(tmp_path / "lab.trc")
    assert back.rate_hz == 100.0 and back.units == "mm" and back.names == ("A", "B")
    assert np.isnan(back.xyz[1, 0]).all()  # 0 0 0: a gap
    assert np.isnan(back.xyz[2, 1]).all()  # empty cells: a gap
    assert back.xyz[1, 1] == pytest.approx([4.5, 5.5, 6.5])


@pytest.mark.parametrize(
    "text, match",
    [
        ("time_s,hip_x_m\n0,0\n", "missing column"),
        (None, "not a number"),
        (None, "NaN"),
    ],
)
def test_malformed_motion_csv(tmp_path, text, match):
    m = standing_motion(5)
    path = tmp_path / "motion.csv"
    write_motion(path, m)
    lines = path.read_text().splitlines()
    if text is not None:
        path.write_text(text)
    elif match == "not a number":
        lines[2] = lines[2].replace(lines[2].split(",")[4], "abc", 1)
        path.write_text("\n".join(lines) + "\n")
    else:
        cells = lines[3].split(",")
        cells[5] = "nan"
        lines[3] = ",".join(cells)
        path.write_text("\n".join(lines) + "\n")
    with pytest.raises(BadInput, match=match):
        read_motion(path)


def test_failed_write_keeps_old_file(tmp_path, monkeypatch):
    m = standing_motion(5)
    path = tmp_path / "motion.csv"
    write_motion(path, m)
    before = path.read_text()
    import pipeline.formats.motion_io as mio

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(mio.json, "dumps", boom)
    with pytest.raises(RuntimeError):
        write_motion(path, m.with_(hip_xy_m=m.hip_xy_m + 1))
    assert path.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv", "motion.json"]


def test_model_json_one_reader_one_phase_rule(tmp_path, capsys):
    """``model.json`` is read by one reader that names the bad field, and every reader
    picks a DOF's model by one rule: the phase asked for, identified, the role asked
    for first (else the first listed)."""
    import json

    from pipeline.app.cli import main
    from pipeline.formats.model_io import ModelFileError, pick_phase, read_model
    from synth.control.model import model_from_json
    from synth.stairs.climb import identified_swing_terms

    def entry(phase, coef, **kw):
        return {"phase": phase, "rhs": [["u_shank_r", 1.0], ["cos(shank_r)", coef]], **kw}

    phases = [
        entry("SS", -1.0, identified=False, role="swing"),
        entry("SS", -2.0, role="stance"),
        entry("SS", -3.0, role="swing"),
        entry("DS", -4.0),
    ]
    good = tmp_path / "model.json"
    good.write_text(json.dumps({"dofs": {"shank_r": {"phases": phases}}}))
    read = read_model(good).phases("shank_r")
    assert pick_phase(read, phase="SS", role="swing").rhs[1][1] == -3.0
    assert pick_phase(read, phase="SS").rhs[1][1] == -2.0
    assert pick_phase(read).rhs[1][1] == -2.0
    assert pick_phase(read[:1], phase="SS") is None
    assert model_from_json(good, phase="SS").f_terms == ((("cos(shank_r)", 2.0),),)
    assert identified_swing_terms(read_model(good)) == {"shank_r": [("cos(shank_r)", 3.0)]}
    for doc, field in [
        ({"dof": {}}, "dofs"),
        ({"dofs": {"shank_r": {}}}, "phases"),
        ({"dofs": {"shank_r": {"phases": [{"rhs": []}]}}}, "phase"),
        ({"dofs": {"shank_r": {"phases": [{"phase": "SS", "rhs": [["x", "1"]]}]}}}, "rhs"),
    ]:
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps(doc))
        with pytest.raises(ModelFileError, match=field):
            read_model(bad)
        stairs = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "2"]
        assert main([*stairs, "-o", str(tmp_path / "c.csv"), "--model", str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(bad) in err and field in err
    assert not (tmp_path / "c.csv").exists()
