"""motion.csv/json, markers.csv and TRC round trips; malformed input."""

import numpy as np
import pytest

from pipeline.errors import BadInput
from pipeline.markers_io import FILLED, MEASURED, MISSING, MarkerTable, read_markers, write_markers
from pipeline.motion_io import read_motion, write_motion
from pipeline.skeleton import MARKERS
from pipeline.trc import read_trc, write_trc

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
    import pipeline.motion_io as mio

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(mio.json, "dumps", boom)
    with pytest.raises(RuntimeError):
        write_motion(path, m.with_(hip_xy_m=m.hip_xy_m + 1))
    assert path.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.csv", "motion.json"]
