"""The command line: success paths and bad input (exit 2, one line, nothing written)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.formats.motion_io import write_motion
from pipeline.formats.video import probe_video

from .conftest import SAMPLES, standing_motion


def run_cli(*args):
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.app.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return proc.returncode, proc.stdout, proc.stderr


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture()
def motion_csv(tmp_path):
    path = tmp_path / "in" / "motion.csv"
    write_motion(path, standing_motion(12))
    return path


def test_render_and_film_commands(tmp_path, motion_csv):
    out = tmp_path / "out" / "clip.mp4"
    assert (
        main(
            [
                "render",
                str(motion_csv),
                "-o",
                str(out),
                "--size",
                "320x180",
                "--ghost",
                str(motion_csv),
            ]
        )
        == 0
    )
    assert probe_video(out)["width"] == 320
    video = tmp_path / "film" / "v.mp4"
    assert (
        main(
            [
                "film",
                str(motion_csv),
                "-o",
                str(video),
                "--size",
                "320x240",
                "--direction",
                "rtl",
                "--seed",
                "3",
            ]
        )
        == 0
    )
    for suffix in ("_truth.csv", "_motion.csv", "_motion.json", "_film.json"):
        assert (tmp_path / "film" / f"v{suffix}").is_file()


@pytest.mark.parametrize("case", ["missing", "malformed", "nan", "option", "size", "sidecar"])
def test_bad_input_exits_2_with_one_line(tmp_path, motion_csv, case):
    out = tmp_path / "result" / "clip.mp4"
    args = ["render", str(motion_csv), "-o", str(out)]
    if case == "missing":
        args[1] = str(tmp_path / "nope.csv")
    elif case == "malformed":
        motion_csv.write_text("time_s,hip_x_m\n0,zero\n")
    elif case == "nan":
        lines = motion_csv.read_text().splitlines()
        cells = lines[4].split(",")
        cells[6] = "nan"
        lines[4] = ",".join(cells)
        motion_csv.write_text("\n".join(lines) + "\n")
    elif case == "option":
        args.append("--frobnicate")
    elif case == "size":
        args += ["--size", "301x200"]
    elif case == "sidecar":
        motion_csv.with_suffix(".json").write_text("{not json")
    code, _, err = run_cli(*args)
    assert code == 2
    line = _one_line(err)
    assert line.startswith("rotosynth")
    assert not (tmp_path / "result").exists() or not any((tmp_path / "result").iterdir())


def test_nan_message_names_the_line(tmp_path, motion_csv):
    lines = motion_csv.read_text().splitlines()
    cells = lines[4].split(",")
    cells[6] = "nan"
    lines[4] = ",".join(cells)
    motion_csv.write_text("\n".join(lines) + "\n")
    code, _, err = run_cli("render", str(motion_csv), "-o", str(tmp_path / "c.mp4"))
    assert code == 2 and ":5:" in err and "foot_l_rad" in err


def test_existing_output_survives_a_failed_render(tmp_path, motion_csv):
    out = tmp_path / "clip.mp4"
    out.write_bytes(b"previous result")
    bad = tmp_path / "bad.csv"
    bad.write_text("garbage\n")
    code, _, _ = run_cli("render", str(bad), "-o", str(out))
    assert code == 2
    assert out.read_bytes() == b"previous result"


def test_missing_gl_driver_is_one_line(monkeypatch, motion_csv, tmp_path, capsys):
    import moderngl

    from pipeline.render import context

    context.gl_context.cache_clear()

    def no_driver(*a, **k):
        raise Exception("eglGetDisplay failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", no_driver)
    try:
        code = main(["render", str(motion_csv), "-o", str(tmp_path / "c.mp4")])
    finally:
        context.gl_context.cache_clear()
    err = capsys.readouterr().err
    assert code == 2
    assert "install" in _one_line(err) and "libegl1" in err
    assert not (tmp_path / "c.mp4").exists()


def test_no_command_and_help():
    code, _, err = run_cli()
    assert code == 2
    _one_line(err)
    code, out, _ = run_cli("--help")
    assert code == 0 and "render" in out and "film" in out


def test_help_imports_no_stage():
    """Issue 20: building the parser imports no stage and no heavy library (PySINDy,
    numpy, SciPy, CasADi, OpenCV, moderngl, ...), so `rotosynth --help` is quick; and
    the choices it spells out are the stages' own."""
    import subprocess
    import sys

    from identify.derivatives import METHODS
    from pipeline.app.cli import DERIVATIVE_METHODS, EXPORT_NAMES
    from pipeline.exchange import EXPORT_FORMATS

    assert DERIVATIVE_METHODS == tuple(sorted(METHODS))
    assert EXPORT_NAMES == tuple(sorted(EXPORT_FORMATS))
    probe = (
        "import sys; from pipeline.app.cli import build_parser; build_parser(); "
        "print(' '.join(m for m in ('numpy', 'scipy', 'scipy.optimize', 'pysindy', 'casadi', "
        "'cv2', 'av', 'moderngl', 'matplotlib', 'numba', 'dask', 'synth', 'identify', "
        "'pipeline.track', 'pipeline.render', 'studio') if m in sys.modules))"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    ).stdout.split()
    assert loaded == []


@pytest.mark.parametrize(
    "argv",
    [
        ["track", "v.mp4", "-o", "out", "--height-m", "1.8"],
        ["edit", "m.csv", "-o", "e.csv", "--clearance", "0.03"],
        ["run", "v.mp4", "-o", "out"],
        ["render", "m.csv", "-o", "c.mp4", "--size", "640x360", "--hud"],
        ["solve", "spec.toml", "-o", "o.json"],
    ],
)
def test_one_command_parser_parses_as_the_whole(argv):
    """`main` builds only the named command's arguments (the others by name and help):
    the same namespace as the whole parser's, and the same top-level help."""
    from pipeline.app.cli import build_parser

    whole = vars(build_parser().parse_args(argv))
    one = vars(build_parser(command=argv[0]).parse_args(argv))
    assert whole.keys() == one.keys()
    assert {k: v for k, v in whole.items() if k != "func"} == {
        k: v for k, v in one.items() if k != "func"
    }
    assert build_parser(command="").format_help() == build_parser().format_help()
    with pytest.raises(SystemExit):  # another command's options are not built
        build_parser(command="track").parse_args(["edit", "m.csv", "-o", "e.csv"])


def test_demo_renders_the_sample(tmp_path):
    assert (SAMPLES / "walk_scuff_motion.csv").is_file()
    code, out, err = run_cli("demo", "-o", str(tmp_path / "demo"))
    assert code == 0, err
    meta = probe_video(tmp_path / "demo" / "clip.mp4")
    assert meta["codec"] == "h264" and np.isclose(meta["fps"], 60.0, rtol=1e-3)
    for name in ("markers.csv", "motion.csv", "overlay.mp4", "track_report.json"):
        assert (tmp_path / "demo" / "track" / name).is_file()
    for name in ("model.json", "edited.csv", "edited.json", "edited_report.json", "edited.png"):
        assert (tmp_path / "demo" / name).is_file()
    # compare.mp4: the tracked overlay | the corrected render, frame for frame
    source = probe_video(SAMPLES / "walk_scuff.mp4")
    compare = probe_video(tmp_path / "demo" / "compare.mp4")
    assert compare["codec"] == "h264"
    assert (compare["width"], compare["height"]) == (2 * source["width"], source["height"])
    assert compare["frames"] == source["frames"]
    # clip.mp4 is drawn at the footage's size, pixel for pixel
    assert (meta["width"], meta["height"]) == (source["width"], source["height"])
    report = json.loads((tmp_path / "demo" / "run_report.json").read_text())
    assert set(report["stages"]) == {"track", "identify", "edit", "render", "compare"}
    assert report["stages"]["edit"]["clip"]["min_swing_clearance_m"]["after"] > 0.0
    for rel in report["outputs"].values():
        for name in [rel] if isinstance(rel, str) else rel:
            assert (tmp_path / "demo" / name).is_file(), name
    assert report["timings_s"]["total_s"] > 0  # its time is a benchmark's figure, not a test's
    assert "demo: whole run" in out and "compare.mp4" in out
