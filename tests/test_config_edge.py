"""Issue 19 item 6: every configuration file is checked where the command reads it. A
malformed one is refused with exit 2 and one stderr line naming the file, before a
video frame is decoded and before anything is written, in well under a second of the
command's own work (the stage packages imported beforehand: the first import of
``pipeline.track`` alone takes about a second on the shared machine; RESULTS records
the fresh-process times, ``benchmarks/config_edge.py``)."""

from __future__ import annotations

import time

import pytest

from pipeline.app.cli import main

from .conftest import SAMPLES
from .decodes import counting_open

VIDEO = str(SAMPLES / "walk_scuff.mp4")
MOTION = str(SAMPLES / "walk_scuff_motion.csv")

CASES = [
    ("t.toml", "[filter\ncutoff_hz = 6\n", ["track", VIDEO, "--height-m", "1.8", "--config"]),
    ("t.toml", "cutoff_hz = -6.0\n", ["run", VIDEO, "--height-m", "1.8", "--config"]),
    ("t.toml", 'cutoff_hz = "six"\n', ["track", VIDEO, "--height-m", "1.8", "--config"]),
    ("t.toml", "min_area_px = 2.5\n", ["run", VIDEO, "--height-m", "1.8", "--config"]),
    (
        "c.json",
        '{"px_per_m": 300, "camera_matrix": [[1, 0], [0, 1]]}',
        ["run", VIDEO, "--calibration"],
    ),
    (
        "c.json",
        '{"px_per_m": 300, "dist_coeffs": [0.1, 0, 0, 0, 0]}',
        ["track", VIDEO, "--calibration"],
    ),
    ("c.json", '{"px_per_m": 3', ["track", VIDEO, "--calibration"]),
    ("model.json", "{not json", ["edit", MOTION, "--clearance", "0.02", "--model"]),
    ("model.json", '{"dofs": {}}', ["synth", MOTION, "--model"]),
    (
        "model.json",
        '{"dofs": {"thigh_l": {"phases": [{"phase": "SS"}]}}}',
        ["blend", MOTION, MOTION, "--model"],
    ),
    (
        "model.json",
        '{"dofs": 3}',
        ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "2", "--model"],
    ),
    ("seg.json", '{"segment_lengths_m": {"trunk": 0.5}}', ["edit", MOTION, "--segment-lengths"]),
    ("s.toml", 'objective = "energy"\nT_s = "x"\n', ["solve"]),
]


@pytest.fixture(scope="module", autouse=True)
def imported():
    """The stages the commands import, imported once (what is timed is the command)."""
    import pipeline.track  # noqa: F401
    import synth.edit.blend
    import synth.edit.editing
    import synth.gait.resynth
    import synth.stairs.climb  # noqa: F401


@pytest.fixture
def decodes(monkeypatch):
    """How often a video container's ``decode`` is called (``av.open`` wrapped)."""
    import av

    calls = []
    monkeypatch.setattr(av, "open", counting_open(av.open, calls))
    return calls


@pytest.mark.parametrize(
    ("name", "text", "args"), CASES, ids=[" ".join(c[2][:1]) + " " + c[0] for c in CASES]
)
def test_malformed_configuration_is_refused_at_the_edge(
    tmp_path, capsys, decodes, name, text, args
):
    path = tmp_path / name
    path.write_text(text)
    out = tmp_path / ("out.csv" if args[0] in ("edit", "synth", "blend", "stairs") else "out")
    t0 = time.perf_counter()
    code = main([*args, str(path), "-o", str(out)])
    took = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert str(path) in err[0], err
    assert decodes == []  # refused before a frame is decoded
    assert not out.exists() and list(tmp_path.iterdir()) == [path]
    assert took < 1.0


@pytest.mark.parametrize(
    ("command", "module", "name"),
    [
        (["identify", MOTION], "identify.identifier", "differentiate"),
        (
            ["synth", MOTION, "--model", str(SAMPLES / "swing_known_model.json")],
            "synth.gait.resynth",
            "task_template",
        ),
    ],
)
def test_an_internal_error_is_not_blamed_on_the_input(
    tmp_path, capsys, monkeypatch, command, module, name
):
    """Issue 19 item 6: a ``ValueError`` inside a stage that is none of its refusals
    exits 1, "internal error", never 2 naming the input."""
    import importlib

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(importlib.import_module(module), name, broken)
    out = tmp_path / ("out.csv" if command[0] == "synth" else "model.json")
    code = main([*command, "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "internal error: ValueError" in err[0], err
    assert not out.exists()


TOML_SIX = ("t.toml", 'cutoff_hz = "six"\n', "cutoff_hz must be a number, got 'six'")
MAP_SHORT = ("m.toml", "[markers]\nshoulder = 'C7'\n", "[markers] lacks hip, knee_l")


@pytest.mark.parametrize(
    ("command", "given", "bad"),
    [
        ("track", [VIDEO, "--height-m", "1.8", "--config"], TOML_SIX),
        ("run", [VIDEO, "--height-m", "1.8", "--config"], TOML_SIX),
        ("import", [str(SAMPLES / "walk_scuff_truth.csv"), "--map"], MAP_SHORT),
    ],
)
def test_a_malformed_file_is_refused_before_the_stage_is_loaded(tmp_path, command, given, bad):
    """In a fresh process, ``track``, ``run`` and ``import`` refuse a malformed tracking
    TOML or marker map before importing their stage (the tracker's numba kernels, OpenCV
    and SciPy; the lab reader's SciPy: about a second of a fresh process's start), so
    the refusal takes a fraction of a second; the line names the file and the fault."""
    import subprocess
    import sys

    name, text, said = bad
    (tmp_path / name).write_text(text)
    args = [command, *given, str(tmp_path / name), "-o", str(tmp_path / "out")]
    probe = (
        "import sys\n"
        "from pipeline.app.cli import main\n"
        f"code = main({args!r})\n"
        "heavy = ('pipeline.track.run', 'pipeline.exchange.importing', 'numba', 'scipy.signal')\n"
        "print(code, [m for m in heavy if m in sys.modules])\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "2 []", done.stdout + done.stderr
    assert done.stderr.startswith(f"rotosynth {command}: {tmp_path / name}: {said}"), done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_model_json_is_parsed_once_into_frozen_dataclasses():
    """``model.json`` is read into a frozen :class:`ModelFile` whose fields hold what the
    file says (terms and coefficients, control levels in their units), so a stage is
    handed parsed values, never the document."""
    import dataclasses
    import json

    from pipeline.formats.model_io import ModelFile, PhaseEntry, pick_phase, read_model

    path = SAMPLES / "swing_known_model.json"
    doc = json.loads(path.read_text())
    model = read_model(path)
    assert isinstance(model, ModelFile) and model.where == str(path)
    assert model.names() == tuple(doc["dofs"])
    for dof, table in doc["dofs"].items():
        entry = pick_phase(model.phases(dof), phase="SS")
        assert isinstance(entry, PhaseEntry)
        raw = table["phases"][0]
        assert entry.rhs == tuple((t, float(c)) for t, c in raw["rhs"])
        assert entry.control_levels == tuple(tuple(v) for v in raw["control"]["levels"])
    assert model.phases("no_such_dof") is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.where = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        entry.rhs = ()


@pytest.mark.parametrize(
    ("entry", "field"),
    [
        ({"phase": "SS", "identified": "no", "rhs": []}, "identified"),
        ({"phase": "SS", "role": 3, "rhs": []}, "role"),
        ({"phase": "SS", "identified": False, "reason": 7}, "reason"),
    ],
)
def test_a_model_json_field_of_the_wrong_type_is_refused(tmp_path, capsys, entry, field):
    """Fields the stages read are checked where the file is read: an ``identified`` that
    is no boolean (it was taken as true), a ``role`` that is no name, a ``reason`` that
    is no text: exit 2, one line naming the file and the field, nothing written."""
    import json

    path = tmp_path / "model.json"
    path.write_text(json.dumps({"dofs": {"shank_r": {"phases": [entry]}}}))
    out = tmp_path / "out.csv"
    code = main(["edit", MOTION, "--clearance", "0.02", "--model", str(path), "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and str(path) in err[0] and field in err[0], err
    assert not out.exists()


def test_calibration_is_parsed_once_into_frozen_dataclasses(tmp_path):
    """A calibration is read into a frozen :class:`Calibration` (scale px/m, a
    :class:`Lens` with its matrix in px), and ``run`` hands the tracker that lens."""
    import dataclasses
    import json

    from pipeline.app.cli import build_parser
    from pipeline.app.commands.common import run_options_of
    from pipeline.formats.calibration_io import Calibration, Lens, read_calibration

    path = tmp_path / "c.json"
    k = [[900, 0, 479.5], [0, 901, 269.5], [0, 0, 1]]
    path.write_text(json.dumps({"px_per_m": 143, "camera_matrix": k, "dist_coeffs": [0.01] * 4}))
    cal = read_calibration(path)
    assert cal == Calibration(
        px_per_m=143.0,
        lens=Lens(tuple(tuple(float(v) for v in row) for row in k), (0.01,) * 4),
    )
    assert cal.lens.principal_px == (479.5, 269.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.px_per_m = 1.0
    args = build_parser().parse_args(["run", VIDEO, "-o", str(tmp_path / "r")])
    args.calibration = str(path)
    options = run_options_of(args, overwrite=False)
    assert options.lens == cal.lens and options.px_per_m == 143.0
    path.write_text(json.dumps({"px_per_m": 143}))
    assert read_calibration(path) == Calibration(px_per_m=143.0, lens=None)
