"""Fuzzing the readers through the commands that read them (hypothesis, derandomised).

Each case mutates a valid input file (lines dropped, doubled or cut; a field replaced
by garbage, a non-finite or an out-of-range number; a key renamed; bytes truncated,
overwritten, zeroed, dropped or repeated in a C3D or an H.264 video)
and runs the command in-process: motions through ``export``, ``edit``, ``render``,
``identify``, ``blend`` and ``synth``; ``model.json`` through ``edit``, ``synth`` and
``stairs``; videos (damaged, and odd ones: empty, text, a picture, one frame, black, a
still scene, a header alone) through ``track`` and ``run``; solve specs, calibrations,
TRC/BVH/C3D files and marker maps through theirs. Every case must end in exit 0 or 2
(one stderr line), never 1 (an internal error) and never a hang; on exit 2 nothing is
written (``run``: no finished run, no half-written file) and the inputs are unchanged.

``CASES`` is the number of cases per reader (a share of it for the slower commands):
a few here, so the suite stays fast; ``benchmarks/fuzz.py`` runs the full sweep
(``ROTOSYNTH_FUZZ_CASES=400``, over 2 000 cases).
"""

from __future__ import annotations

import io
import json
import os
import re
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.app.cli import main
from pipeline.core.skeleton import MARKERS as MARKER_NAMES

from .conftest import SAMPLES

#: per reader (the lab files, C3D, maps, videos and edits a half or less; see _cases)
CASES = int(os.environ.get("ROTOSYNTH_FUZZ_CASES", "8"))
SECONDS_PER_CASE = 5.0
# an edit's own work: 0.3 s alone, over 5 s once at a load average of 11 on 2 cores
SECONDS_PER_EDIT = 15.0
# a whole stage (identify, blend, synth, stairs, run): 1-12 s alone on 2 cores
SECONDS_PER_STAGE = 60.0


def _cases(share: float) -> int:
    """``share`` of :data:`CASES`, at least 2."""
    return max(2, round(CASES * share))


WEIRD = [
    "",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-1",
    "abc",
    '"',
    "[",
    "{",
    "1,2",
    "\x00",
    "é",
    "true",
    "9" * 40,
]
FUZZ = settings(
    max_examples=CASES,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _mutate_lines(text: str, data) -> str:
    """``text`` with a few line- or field-level mutations drawn from ``data``."""
    lines = text.split("\n")
    for _ in range(data.draw(st.integers(1, 3))):
        if not lines:
            break
        i = data.draw(st.integers(0, len(lines) - 1))
        kind = data.draw(st.sampled_from(["drop", "double", "cut", "field", "swap", "bytes"]))
        if kind == "drop":
            del lines[i]
        elif kind == "double":
            lines.insert(i, lines[i])
        elif kind == "cut":
            lines[i] = lines[i][: data.draw(st.integers(0, max(len(lines[i]) - 1, 0)))]
        elif kind == "swap" and len(lines) > 1:
            j = data.draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "bytes":
            lines[i] = data.draw(st.text(max_size=12))
        else:
            sep = "," if "," in lines[i] else "="
            parts = lines[i].split(sep)
            k = data.draw(st.integers(0, len(parts) - 1))
            parts[k] = data.draw(st.sampled_from(WEIRD))
            lines[i] = sep.join(parts)
    return "\n".join(lines)


def _mutate_json(doc, data):
    """``doc`` with one value somewhere replaced, or one key renamed or dropped."""
    paths = []

    def walk(node, path):
        paths.append(path)
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, (*path, k))
        elif isinstance(node, list):
            for k, v in enumerate(node[:6]):
                walk(v, (*path, k))

    walk(doc, ())
    path = data.draw(st.sampled_from(paths))
    value = data.draw(
        st.sampled_from(
            [None, "x", -1, 0, 1e308, float("nan"), float("inf"), [], {}, [1, "a"], True]
        )
    )
    if not path:
        return value
    node = doc
    for k in path[:-1]:
        node = node[k]
    action = data.draw(st.sampled_from(["set", "drop", "rename"]))
    last = path[-1]
    if action == "drop" and isinstance(node, dict):
        del node[last]
    elif action == "rename" and isinstance(node, dict):
        node[f"{last}_x"] = node.pop(last)
    elif isinstance(node, list) and action == "drop":
        del node[last]
    else:
        node[last] = value
    return doc


def _record(command: str, code: int, seconds: float) -> None:
    """One case's outcome, for ``benchmarks/fuzz.py`` (``ROTOSYNTH_FUZZ_LOG``: its file)."""
    if os.environ.get("ROTOSYNTH_FUZZ_LOG"):
        test = os.environ.get("PYTEST_CURRENT_TEST", "?").split("::")[-1].split(" ")[0]
        line = {"test": test, "command": command, "exit": code, "s": seconds}
        with open(os.environ["ROTOSYNTH_FUZZ_LOG"], "a", encoding="utf-8") as log:
            log.write(json.dumps(line) + "\n")


def _run(
    args: list[str],
    outputs: list[Path],
    inputs: list[Path],
    *,
    seconds: float = SECONDS_PER_CASE,
    folder: Path | None = None,
) -> int:
    """Run the command; check the exit, the time, and what it left on disk (``folder``:
    where it writes, which must hold no new file after a refusal and no temporary
    ``.name.*`` file after either outcome)."""
    before = {p: p.read_bytes() for p in inputs}
    listed = set(folder.rglob("*")) if folder is not None else set()
    t0 = time.perf_counter()
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()) as err:
        code = main(args)
    took = time.perf_counter() - t0
    _record(args[0], code, took)
    assert took < seconds, args
    assert code in (0, 2), (args, err.getvalue())
    if code == 2:
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
        assert not any(p.exists() for p in outputs), args
        assert folder is None or set(folder.rglob("*")) == listed, args
    else:  # what was written holds numbers only
        for p in outputs:
            if p.is_file() and p.suffix in (".bvh", ".trc", ".json", ".csv", ".mot"):
                text = p.read_text(errors="replace").lower()
                assert not re.search(r"\b(nan|inf|infinity)\b", text), p
    if folder is not None:
        assert not [p for p in folder.rglob(".*") if p not in listed], args
    assert {p: p.read_bytes() for p in inputs} == before
    return code


@pytest.fixture(scope="module")
def walk_files(tmp_path_factory):
    """A short valid motion (CSV and its JSON sidecar) to mutate."""
    from pipeline.formats.motion_io import read_motion, write_motion

    folder = tmp_path_factory.mktemp("walk")
    write_motion(folder / "walk.csv", read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 20))
    with redirect_stdout(io.StringIO()):  # once untimed, as every command's first run
        for to in ("bvh", "trc"):
            assert (
                main(
                    ["export", str(folder / "walk.csv"), "--to", to, "-o", str(folder / f"w.{to}")]
                )
                == 0
            )
    return (folder / "walk.csv").read_text(), json.loads((folder / "walk.json").read_text())


@FUZZ
@given(data=st.data())
def test_fuzz_motion_csv(walk_files, tmp_path_factory, data):
    csv_text, sidecar = walk_files
    folder = tmp_path_factory.mktemp("m")
    (folder / "m.csv").write_text(_mutate_lines(csv_text, data))
    (folder / "m.json").write_text(json.dumps(sidecar))
    out = folder / "out.bvh"
    _run(
        ["export", str(folder / "m.csv"), "--to", "bvh", "-o", str(out)], [out], [folder / "m.csv"]
    )


@FUZZ
@given(data=st.data())
def test_fuzz_motion_sidecar(walk_files, tmp_path_factory, data):
    csv_text, sidecar = walk_files
    folder = tmp_path_factory.mktemp("j")
    (folder / "m.csv").write_text(csv_text)
    text = json.dumps(_mutate_json(json.loads(json.dumps(sidecar)), data))
    if data.draw(st.booleans()):
        text = text[: data.draw(st.integers(0, len(text)))]
    (folder / "m.json").write_text(text)
    out = folder / "out.trc"
    _run(
        ["export", str(folder / "m.csv"), "--to", "trc", "-o", str(out)], [out], [folder / "m.json"]
    )


@pytest.fixture(scope="module")
def scuff_walk(tmp_path_factory):
    """walk_scuff's first 90 frames (two swings), edited once untimed (compiles)."""
    from pipeline.formats.motion_io import read_motion, write_motion

    folder = tmp_path_factory.mktemp("scuff")
    write_motion(folder / "w.csv", read_motion(SAMPLES / "walk_scuff_motion.csv").frames(0, 90))
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        args = ["edit", str(folder / "w.csv"), "--clearance", "0.02"]
        assert main([*args, "-o", str(folder / "e.csv")]) == 0
    return (folder / "w.csv").read_text(), json.loads((folder / "w.json").read_text())


@settings(FUZZ, max_examples=_cases(1 / 4))
@given(data=st.data())
def test_fuzz_motion_through_edit(scuff_walk, tmp_path_factory, data):
    """A mutated motion CSV or its sidecar through ``edit --clearance 0.02``."""
    csv_text, sidecar = scuff_walk
    folder = tmp_path_factory.mktemp("e")
    if data.draw(st.booleans()):
        csv_text = _mutate_lines(csv_text, data)
    else:
        sidecar = _mutate_json(json.loads(json.dumps(sidecar)), data)
    (folder / "m.csv").write_text(csv_text)
    (folder / "m.json").write_text(json.dumps(sidecar))
    out = folder / "out.csv"
    args = ["edit", str(folder / "m.csv"), "--clearance", "0.02", "-o", str(out)]
    inputs = [folder / "m.csv", folder / "m.json"]
    _run(args, [out, folder / "out.json"], inputs, seconds=SECONDS_PER_EDIT)


SPEC = """objective = "energy"
control = "bang-slope-bang"
T_s = 1.0
n_steps = 50
[dof.x]
q0 = 0.0
qf = 0.5
u_max = 4.0
f = "0"
"""


@pytest.fixture(scope="module")
def warm_solver(tmp_path_factory):
    """``solve`` run once on the valid spec: the first run compiles the learner's
    kernels (numba; tens of seconds on a fresh clone), which is not what is timed."""
    folder = tmp_path_factory.mktemp("warm")
    (folder / "s.toml").write_text(SPEC)
    with redirect_stdout(io.StringIO()):
        assert main(["solve", str(folder / "s.toml"), "-o", str(folder / "out.json")]) == 0


@FUZZ
@given(data=st.data())
def test_fuzz_solve_spec(warm_solver, tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("s")
    (folder / "s.toml").write_text(_mutate_lines(SPEC, data))
    out = folder / "out.json"
    _run(["solve", str(folder / "s.toml"), "-o", str(out)], [out], [folder / "s.toml"])


@FUZZ
@given(data=st.data())
def test_fuzz_model_json(tmp_path_factory, data):
    """A mutated ``model.json`` through the stairs' reader (refused in well under a
    second, or read: then the climb is not run, only the model checked)."""
    from pipeline.formats.model_io import read_model
    from synth.control.model import model_from_json
    from synth.stairs.climb import identified_swing_terms

    doc = json.loads((SAMPLES / "swing_known_model.json").read_text())
    folder = tmp_path_factory.mktemp("mj")
    path = folder / "model.json"
    path.write_text(json.dumps(_mutate_json(doc, data)))
    # every reader either reads it or refuses it as input (BadInput / ValueError,
    # which the commands turn into exit 2): nothing else escapes
    t0, code = time.perf_counter(), 0
    for read in (read_model, model_from_json, lambda p: identified_swing_terms(read_model(p))):
        try:
            read(path)
        except ValueError:
            code = 2
    _record("model.json readers", code, time.perf_counter() - t0)


@settings(FUZZ, max_examples=_cases(1 / 8))
@given(data=st.data())
def test_fuzz_model_json_through_edit(scuff_walk, tmp_path_factory, data):
    """A mutated ``model.json`` through ``edit --clearance 0.02 --model`` (its terms
    bound the edit's controls)."""
    csv_text, sidecar = scuff_walk
    doc = json.loads((SAMPLES / "swing_known_model.json").read_text())
    folder = tmp_path_factory.mktemp("me")
    (folder / "m.csv").write_text(csv_text)
    (folder / "m.json").write_text(json.dumps(sidecar))
    model = folder / "model.json"
    model.write_text(json.dumps(_mutate_json(doc, data)))
    out = folder / "out.csv"
    args = ["edit", str(folder / "m.csv"), "--clearance", "0.02", "--model", str(model)]
    inputs = [model, folder / "m.csv"]
    _run([*args, "-o", str(out)], [out, folder / "out.json"], inputs, seconds=SECONDS_PER_EDIT)


@FUZZ
@given(data=st.data())
def test_fuzz_calibration(tmp_path_factory, data):
    """A mutated calibration file: refused before a frame is decoded, or accepted."""
    doc = {
        "camera_matrix": [[900.0, 0.0, 479.5], [0.0, 900.0, 269.5], [0.0, 0.0, 1.0]],
        "dist_coeffs": [0.01, 0.0, 0.0, 0.0, 0.0],
        "px_per_m": 400.0,
    }
    folder = tmp_path_factory.mktemp("c")
    cal = folder / "cal.json"
    cal.write_text(json.dumps(_mutate_json(doc, data)))
    missing = folder / "no_such_video.mp4"  # a good calibration then fails on the video
    out = folder / "t"
    command = data.draw(st.sampled_from(["track", "run"]))
    extra = ["--no-overlay"] if command == "track" else ["--no-compare"]
    code = _run(
        [command, str(missing), "-o", str(out), "--calibration", str(cal), *extra],
        [out],
        [cal],
    )
    assert code == 2


@pytest.fixture(scope="module")
def lab_files(tmp_path_factory):
    """The short walk as TRC and BVH, written by ``export`` (importable as they are)."""
    from pipeline.formats.motion_io import read_motion, write_motion

    folder = tmp_path_factory.mktemp("lab")
    write_motion(folder / "w.csv", read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 90))
    with redirect_stdout(io.StringIO()):
        for to in ("trc", "bvh"):
            path = folder / f"w.{to}"
            assert main(["export", str(folder / "w.csv"), "--to", to, "-o", str(path)]) == 0
            # imported once untimed: the first import compiles what it uses (numba)
            assert main(["import", str(path), "-o", str(folder / f"imported_{to}")]) == 0
    return {to: folder / f"w.{to}" for to in ("trc", "bvh")}


@settings(FUZZ, max_examples=_cases(1 / 2))
@given(data=st.data(), kind=st.sampled_from(["trc", "bvh"]))
def test_fuzz_lab_file_import(lab_files, tmp_path_factory, data, kind):
    """A mutated TRC or BVH (headers and rows alike) through ``import``."""
    folder = tmp_path_factory.mktemp("l")
    path = folder / f"f.{kind}"
    text = lab_files[kind].read_text()
    if kind == "trc":
        text = text.replace("\t", ",")  # fields split alike by the mutator, then back
        path.write_text(_mutate_lines(text, data).replace(",", "\t"))
    else:
        path.write_text(_mutate_lines(text.replace(" ", ","), data).replace(",", " "))
    out = folder / "imp"
    _run(["import", str(path), "-o", str(out)], [out], [path])


MAP = "\n".join(["[markers]"] + [f'{m} = "{m}"' for m in MARKER_NAMES] + ["[plane]", 'up = "y"'])


@pytest.fixture(scope="module")
def c3d_file(tmp_path_factory):
    """The short walk as a C3D written by ``export`` (importable as it is)."""
    from pipeline.formats.motion_io import read_motion, write_motion

    folder = tmp_path_factory.mktemp("c3d")
    write_motion(folder / "w.csv", read_motion(SAMPLES / "walk_clean_motion.csv").frames(0, 90))
    path = folder / "w.c3d"
    with redirect_stdout(io.StringIO()):
        assert main(["export", str(folder / "w.csv"), "--to", "c3d", "-o", str(path)]) == 0
        assert main(["import", str(path), "-o", str(folder / "imported")]) == 0
    return path


@pytest.mark.filterwarnings("error::RuntimeWarning")  # a warning would reach stderr
@settings(FUZZ, max_examples=_cases(1 / 2))
@given(data=st.data())
def test_fuzz_c3d_import(c3d_file, tmp_path_factory, data):
    """A C3D with bytes overwritten, dropped or cut (header, parameters, points)."""
    raw = bytearray(c3d_file.read_bytes())
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["cut", "overwrite", "drop", "header"]))
        at = data.draw(st.integers(0, len(raw) - 1))
        if kind == "cut":
            del raw[at:]
        elif kind == "drop":
            del raw[at : at + data.draw(st.integers(1, 64))]
        else:  # random bytes, anywhere or in the header and parameter blocks
            at = at % 1024 if kind == "header" else at
            chunk = data.draw(st.binary(min_size=1, max_size=8))
            raw[at : at + len(chunk)] = chunk
        if not raw:
            break
    folder = tmp_path_factory.mktemp("c")
    path = folder / "f.c3d"
    path.write_bytes(bytes(raw))
    out = folder / "imp"
    _run(["import", str(path), "-o", str(out)], [out], [path])


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(FUZZ, max_examples=_cases(1 / 4))
@given(data=st.data())
def test_fuzz_marker_map(lab_files, tmp_path_factory, data):
    """A mutated marker map (labels, keys, sections, values) for the TRC's import."""
    folder = tmp_path_factory.mktemp("m")
    path = folder / "map.toml"
    path.write_text(_mutate_lines(MAP, data))
    out = folder / "imp"
    args = ["import", str(lab_files["trc"]), "-o", str(out), "--map", str(path)]
    _run(args, [out], [path, lab_files["trc"]])


@pytest.fixture(scope="module")
def short_video(tmp_path_factory):
    """The sample walk's first 40 frames at half size, an H.264 MP4 (tracked once untimed)."""
    import cv2

    from pipeline.formats.video import VideoWriter, iter_frames

    folder = tmp_path_factory.mktemp("video")
    path = folder / "walk.mp4"
    writer = None
    for i, (_, rgb) in enumerate(iter_frames(SAMPLES / "walk_clean.mp4")):
        if i == 40:
            break
        small = cv2.resize(rgb, (rgb.shape[1] // 2 // 2 * 2, rgb.shape[0] // 2 // 2 * 2))
        if writer is None:
            writer = VideoWriter(path, width=small.shape[1], height=small.shape[0], fps=60.0)
        writer.write(small)
    writer.close()
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        args = ["track", str(path), "-o", str(folder / "t"), "--height-m", "1.75"]
        assert main([*args, "--no-overlay"]) == 0
    return path


@settings(FUZZ, max_examples=_cases(1 / 4))
@given(data=st.data())
def test_fuzz_video_track(short_video, tmp_path_factory, data):
    """A video cut short, with bytes overwritten, zeroed, dropped or repeated (its
    container and its coded frames alike), through ``track``."""
    folder = tmp_path_factory.mktemp("v")
    path = folder / "f.mp4"
    path.write_bytes(_damaged(bytearray(short_video.read_bytes()), data))
    out = folder / "t"
    _run(["track", str(path), "-o", str(out), "--height-m", "1.75", "--no-overlay"], [out], [path])


def _mutated_motion(csv_text: str, sidecar: dict, folder: Path, data, name: str = "m") -> list:
    """``folder/name.csv`` and its sidecar, one of the two mutated; both paths."""
    if data.draw(st.booleans()):
        csv_text = _mutate_lines(csv_text, data)
    else:
        sidecar = _mutate_json(json.loads(json.dumps(sidecar)), data)
    (folder / f"{name}.csv").write_text(csv_text)
    (folder / f"{name}.json").write_text(json.dumps(sidecar))
    return [folder / f"{name}.csv", folder / f"{name}.json"]


@settings(FUZZ, max_examples=_cases(1 / 4))
@given(data=st.data())
def test_fuzz_motion_through_render(walk_files, tmp_path_factory, data):
    """A mutated motion (20 frames) through ``render``."""
    csv_text, sidecar = walk_files
    folder = tmp_path_factory.mktemp("r")
    inputs = _mutated_motion(csv_text, sidecar, folder, data)
    out = folder / "out" / "clip.mp4"
    (folder / "out").mkdir()
    args = ["render", str(inputs[0]), "--size", "320x180", "--msaa", "0", "-o", str(out)]
    _run(args, [out], inputs, seconds=SECONDS_PER_STAGE, folder=folder / "out")


#: the 90-frame walk's synthesis stays within envelopes widened by 3 x their range (at the
#: default 0.5 its first TO movement is refused), so the cases reach the whole synthesis
SYNTH_MARGIN = ["--envelope-margin", "3"]


@pytest.fixture(scope="module")
def walk_model(scuff_walk, tmp_path_factory):
    """The 90-frame walk's identified ``model.json`` document; ``identify``, ``blend``,
    ``synth`` and ``stairs`` run once on it untimed (their first runs compile)."""
    csv_text, sidecar = scuff_walk
    folder = tmp_path_factory.mktemp("model")
    (folder / "w.csv").write_text(csv_text)
    (folder / "w.json").write_text(json.dumps(sidecar))
    model = folder / "model.json"
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        assert main(["identify", str(folder / "w.csv"), "--no-plot", "-o", str(model)]) == 0
        synth = ["synth", str(folder / "w.csv"), "--model", str(model), *SYNTH_MARGIN]
        assert main([*synth, "-o", str(folder / "s.csv")]) == 0
        stairs = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "2"]
        assert main([*stairs, "--model", str(model), "-o", str(folder / "c.csv")]) == 0
        w = str(folder / "w.csv")
        assert main(["blend", w, w, "--model", str(model), "-o", str(folder / "b.csv")]) == 0
    return json.loads(model.read_text())


@settings(FUZZ, max_examples=_cases(1 / 16))
@given(data=st.data())
def test_fuzz_motion_through_identify(scuff_walk, walk_model, tmp_path_factory, data):
    """A mutated motion (90 frames) through ``identify``."""
    folder = tmp_path_factory.mktemp("i")
    inputs = _mutated_motion(*scuff_walk, folder, data)
    (folder / "out").mkdir()
    out = folder / "out" / "model.json"
    args = ["identify", str(inputs[0]), "-o", str(out)]
    _run(args, [out], inputs, seconds=SECONDS_PER_STAGE, folder=folder / "out")


@settings(FUZZ, max_examples=_cases(1 / 8))
@given(data=st.data(), modelled=st.booleans())
def test_fuzz_motion_through_blend(scuff_walk, walk_model, tmp_path_factory, data, modelled):
    """A mutated motion as ``blend``'s A (into the valid walk), with or without its model."""
    csv_text, sidecar = scuff_walk
    folder = tmp_path_factory.mktemp("b")
    inputs = _mutated_motion(csv_text, sidecar, folder, data)
    (folder / "w.csv").write_text(csv_text)
    (folder / "w.json").write_text(json.dumps(sidecar))
    (folder / "model.json").write_text(json.dumps(walk_model))
    (folder / "out").mkdir()
    out = folder / "out" / "b.csv"
    args = ["blend", str(inputs[0]), str(folder / "w.csv"), "-o", str(out)]
    args += ["--model", str(folder / "model.json")] if modelled else []
    _run(args, [out], inputs, seconds=SECONDS_PER_STAGE, folder=folder / "out")


@settings(FUZZ, max_examples=_cases(1 / 8))
@given(data=st.data())
def test_fuzz_motion_through_synth(scuff_walk, walk_model, tmp_path_factory, data):
    """A mutated motion through ``synth`` on its (valid) identified model."""
    folder = tmp_path_factory.mktemp("s")
    inputs = _mutated_motion(*scuff_walk, folder, data)
    (folder / "model.json").write_text(json.dumps(walk_model))
    (folder / "out").mkdir()
    out = folder / "out" / "s.csv"
    args = ["synth", str(inputs[0]), "--model", str(folder / "model.json"), *SYNTH_MARGIN]
    args += ["-o", str(out)]
    _run(
        args,
        [out],
        [*inputs, folder / "model.json"],
        seconds=SECONDS_PER_STAGE,
        folder=folder / "out",
    )


@settings(FUZZ, max_examples=_cases(1 / 8))
@given(data=st.data(), command=st.sampled_from(["synth", "stairs"]))
def test_fuzz_model_json_through_synth_and_stairs(
    scuff_walk, walk_model, tmp_path_factory, data, command
):
    """A mutated identified ``model.json`` through ``synth`` (on the valid walk) or
    ``stairs --model`` (a 2-step climb)."""
    csv_text, sidecar = scuff_walk
    folder = tmp_path_factory.mktemp("ms")
    (folder / "w.csv").write_text(csv_text)
    (folder / "w.json").write_text(json.dumps(sidecar))
    model = folder / "model.json"
    model.write_text(json.dumps(_mutate_json(json.loads(json.dumps(walk_model)), data)))
    (folder / "out").mkdir()
    out = folder / "out" / "o.csv"
    if command == "synth":
        args = ["synth", str(folder / "w.csv"), "--model", str(model), *SYNTH_MARGIN]
        args += ["-o", str(out)]
    else:
        args = ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "2"]
        args += ["--model", str(model), "-o", str(out)]
    inputs = [model, folder / "w.csv", folder / "w.json"]
    _run(args, [out], inputs, seconds=SECONDS_PER_STAGE, folder=folder / "out")


def _damaged(raw: bytearray, data) -> bytes:
    """A video's bytes cut short, overwritten, zeroed, dropped or repeated."""
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["cut", "overwrite", "zero", "drop", "repeat"]))
        at = data.draw(st.integers(0, len(raw) - 1))
        size = data.draw(st.integers(1, 4096))
        if kind == "cut":
            del raw[at:]
        elif kind == "drop":
            del raw[at : at + size]
        elif kind == "repeat":
            raw[at:at] = raw[at : at + size]
        elif kind == "zero":
            raw[at : at + size] = bytes(len(raw[at : at + size]))
        else:
            chunk = data.draw(st.binary(min_size=1, max_size=16))
            raw[at : at + len(chunk)] = chunk
        if not raw:
            break
    return bytes(raw)


def _run_video(video: Path, folder: Path) -> int:
    """``run`` on ``video`` into ``folder/R``: exit 0 or 2 (one line), the video untouched,
    a finished run's report only on exit 0, no temporary file left either way (the
    stages before a refusal keep their files: each is whole, written atomically)."""
    out = folder / "R"
    args = ["run", str(video), "-o", str(out), "--height-m", "1.75", "--no-compare"]
    code = _run(args, [out / "run_report.json"], [video], seconds=SECONDS_PER_STAGE)
    assert not [p for p in folder.rglob(".*")], args
    return code


@settings(FUZZ, max_examples=_cases(1 / 8))
@given(data=st.data())
def test_fuzz_video_run(short_video, tmp_path_factory, data):
    """A damaged video (as :func:`test_fuzz_video_track`'s) through the whole ``run``."""
    folder = tmp_path_factory.mktemp("vr")
    path = folder / "f.mp4"
    path.write_bytes(_damaged(bytearray(short_video.read_bytes()), data))
    _run_video(path, folder)


def _odd_video(kind: str, like: Path, path: Path) -> None:
    """A video file of an odd ``kind``, written at ``path`` (``like``: a valid one)."""
    import cv2
    import numpy as np

    from pipeline.formats.video import VideoWriter, iter_frames

    if kind in ("empty", "text", "picture", "header"):
        raw = {
            "empty": b"",
            "text": b"not a video\n",
            "picture": cv2.imencode(".png", np.full((90, 160, 3), 128, np.uint8))[1].tobytes(),
            "header": like.read_bytes()[:4096],
        }[kind]
        path.write_bytes(raw)
        return
    first = next(iter(iter_frames(like)))[1]
    frames = {"one_frame": [first], "black": [first * 0] * 30, "still": [first] * 40}[kind]
    with VideoWriter(path, width=first.shape[1], height=first.shape[0], fps=60.0) as writer:
        for frame in frames:
            writer.write(frame)


ODD = ["empty", "text", "picture", "header", "one_frame", "black", "still"]


@pytest.mark.parametrize("command", ["track", "run"])
@pytest.mark.parametrize("kind", ODD)
def test_odd_video(short_video, tmp_path, kind, command):
    """An odd video (empty, text, a PNG, the first 4 KB, one frame, black frames, a
    still scene) through ``track`` and ``run``: refused in one line, or done."""
    path = tmp_path / "odd.mp4"
    _odd_video(kind, short_video, path)
    if command == "run":
        assert _run_video(path, tmp_path) in (0, 2)
        return
    out = tmp_path / "t"
    args = ["track", str(path), "-o", str(out), "--height-m", "1.75", "--no-overlay"]
    _run(args, [out], [path], seconds=SECONDS_PER_STAGE)
