"""rotosynth studio's synthesis tasks (``task=synth``, ``task=stairs``) on a run folder's
identified model: the scripted mode saves what ``rotosynth synth`` / ``stairs`` write for
the same options, given by the command line the studio shows; refusals are theirs."""

from __future__ import annotations

import json
import shlex
import shutil

import cv2
import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.formats.motion_io import read_motion
from tests.conftest import SAMPLES, identified_subject


@pytest.fixture(scope="module")
def model_run(tmp_path_factory):
    """A run folder as ``rotosynth run`` leaves it, with its ``model.json``: walk_scuff's
    truth as the tracked markers, its low-passed motion and the model identified on it."""
    root = tmp_path_factory.mktemp("studio_tasks")
    motion_csv, _, model_json, _ = identified_subject(root, "walk_scuff")
    run = root / "run"
    (run / "track").mkdir(parents=True)
    shutil.copy(SAMPLES / "walk_scuff_truth.csv", run / "track" / "markers.csv")
    shutil.copy(motion_csv, run / "track" / "motion.csv")
    shutil.copy(motion_csv.with_suffix(".json"), run / "track" / "motion.json")
    shutil.copy(model_json, run / "model.json")
    report = {"input": str(SAMPLES / "walk_scuff.mp4")}
    (run / "run_report.json").write_text(json.dumps(report), encoding="utf-8")
    return run


def _shown_command(run, assignments) -> list[str]:
    """The task's command the studio shows for ``assignments`` (after its ``;``)."""
    from studio import StudioState, apply_all, command_line, open_source

    source = open_source(run)
    state = apply_all(StudioState(source=str(run), n_frames=source.n_frames), assignments)
    line = command_line(
        state, motion_path=str(source.motion_path), model_path=str(source.model_path)
    )
    studio, task = line.split(" ; ")
    assert shlex.split(studio)[:3] == ["rotosynth", "studio", str(run)]
    return shlex.split(task)


def _run_shown(command: list[str], out) -> None:
    assert command[0] == "rotosynth" and command[-2:] == ["-o", command[-1]]
    assert main([*command[1:-1], str(out)]) == 0


def _refusal(capsys, argv) -> str:
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_scripted_synth_saves_what_rotosynth_synth_writes(model_run, tmp_path, capsys):
    """A synthesis of another length (3 steps, 1.1 x step length): the studio's save is
    byte for byte the file ``rotosynth synth`` writes with the command line it shows."""
    sets = ["task=synth", "step_length_scale=1.1", "steps=3"]
    saved, ref = tmp_path / "studio.csv", tmp_path / "synth.csv"
    argv = ["studio", str(model_run)] + [x for s in sets for x in ("--set", s)]
    assert main([*argv, "--save", str(saved), "--frame", "0"]) == 0
    command = _shown_command(model_run, sets)
    assert command[:5] == [
        "rotosynth", "synth", str(model_run / "track" / "motion.csv"),
        "--model", str(model_run / "model.json"),
    ]  # fmt: skip
    assert "--steps" in command and "--step-length-scale" in command
    _run_shown(command, ref)
    captured = read_motion(model_run / "track" / "motion.csv")
    a = read_motion(saved)
    assert a.n_frames < captured.n_frames  # 3 of the capture's steps: a shorter motion
    assert saved.read_bytes() == ref.read_bytes()
    assert saved.with_suffix(".json").read_bytes() == ref.with_suffix(".json").read_bytes()
    report = json.loads((tmp_path / "studio_report.json").read_text())
    assert report["model"] == str(model_run / "model.json")
    assert report["frames_out"] == a.n_frames
    assert (tmp_path / "studio.png").is_file()
    # the window's plots of it: its angles beside the capture's, its soles' clearance
    from studio import Settings, open_source
    from studio.plots import plot_data, sole_clearance_m
    from studio.tasks import solve_task

    source = open_source(model_run)
    settings = Settings(task="synth", step_length_scale=1.1, steps=3)
    result = solve_task(source.motion, settings, where="m", model_path=str(source.model_path))
    plots = plot_data(source.motion, result)
    assert plots.before_deg.shape == (captured.n_frames, 7)
    assert plots.after_time_s.shape == (a.n_frames,) and plots.du_radps2 is None
    assert np.abs(plots.after_deg - np.degrees(a.angles_rad)).max() <= 1e-6
    for side, c in sole_clearance_m(a).items():
        assert np.allclose(plots.clearance_m[side], c, atol=1e-6, equal_nan=True)
    # the timeline follows the synthesised motion: its last frame, and none past it
    n = a.n_frames
    assert main([*argv, "--screenshot", str(tmp_path / "last.png"), "--frame", str(n - 1)]) == 0
    line = _refusal(capsys, [*argv, "--screenshot", str(tmp_path / "x.png"), "--frame", str(n)])
    assert line == f"rotosynth studio: frame must be 0 to {n - 1}, got {n}"


def test_scripted_stairs_saves_and_shows_what_rotosynth_stairs_writes(model_run, tmp_path):
    """A climb on the run's model: saved as ``rotosynth stairs --model`` writes it; the
    screenshot at a frame past the capture's last shows the figure on the stairs."""
    from pipeline.render.clip import ClipScene, RenderOptions

    sets = ["task=stairs", "rise_m=0.16", "going_m=0.3", "stair_steps=5"]
    saved, ref, png = tmp_path / "studio.csv", tmp_path / "stairs.csv", tmp_path / "s.png"
    argv = ["studio", str(model_run)] + [x for s in sets for x in ("--set", s)]
    captured = read_motion(model_run / "track" / "motion.csv")
    command = _shown_command(model_run, sets)
    assert command[:2] == ["rotosynth", "stairs"] and "--model" in command
    _run_shown(command, ref)
    climb_frames = read_motion(ref).n_frames
    k = climb_frames - 1
    assert k >= captured.n_frames  # a frame only the climb has
    assert main([*argv, "--save", str(saved), "--screenshot", str(png), "--frame", str(k)]) == 0
    assert saved.read_bytes() == ref.read_bytes()
    assert saved.with_suffix(".json").read_bytes() == ref.with_suffix(".json").read_bytes()
    climb = read_motion(saved)
    assert len(climb.stairs) == 5
    image = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB).astype(int)
    assert image.shape == (540, 1920, 3)
    right = image[:, 960:]
    scene = ClipScene(climb, options=RenderOptions(width=960, height=540), time_s=climb.time_s)
    view = scene.views[k]
    pts = {name: v[k] for name, v in scene.points.items()}
    mid = view.to_px(0.5 * (pts["hip"] + pts["shoulder"])).round().astype(int)
    trunk = right[mid[1], mid[0]]
    assert trunk[2] > trunk[0] + 60, trunk  # the figure's blue trunk, on the top landing
    top = climb.stairs[-1]
    tread = view.to_px(np.array([top["x0_m"] + 0.1, top["height_m"] - 0.03])).round().astype(int)
    stair = right[tread[1], tread[0]]
    wall = right[20, 940]
    assert np.abs(stair - wall).max() > 30 and np.ptp(stair) < 30, (stair, wall)  # grey stone


def test_a_bad_task_value_is_refused_with_the_commands_line(model_run, tmp_path, capsys):
    """Checked values (at ``--set``, as the command's parser and options check them) and a
    task the model cannot do (at the solve): the command's own line after its name."""
    motion, model = str(model_run / "track" / "motion.csv"), str(model_run / "model.json")
    out = str(tmp_path / "x.csv")
    studio = ["studio", str(model_run), "--save", out]
    cases = [
        (["task=synth", "step_length_scale=1.7"], ["synth", motion, "--model", model,
                                                   "--step-length-scale", "1.7"]),
        (["task=synth", "rate_scale=1.3"], ["synth", motion, "--model", model,
                                            "--rate-scale", "1.3"]),
        (["task=stairs", "rise_m=0.3"], ["stairs", "--rise", "0.3", "--going", "0.28",
                                         "--steps", "4"]),
        (["task=stairs", "stair_steps=4", "landing_after=4"],
         ["stairs", "--rise", "0.17", "--going", "0.28", "--steps", "4", "--landing-after", "4"]),
    ]  # fmt: skip
    for sets, command in cases:
        said = _refusal(capsys, [*studio, *[x for s in sets for x in ("--set", s)]])
        theirs = _refusal(capsys, [*command, "-o", out])
        name = f"rotosynth {command[0]}: "
        assert theirs.startswith(name) and said == "rotosynth studio: " + theirs[len(name) :]
    assert not (tmp_path / "x.csv").exists()
    # no model: a synth is refused as needing one
    said = _refusal(capsys, ["studio", motion, "--set", "task=synth", "--save", out])
    assert "task synth needs a model" in said


def test_task_settings_round_trip_and_the_edit_is_unchanged():
    """The tasks' settings spell themselves back (``assignments``); the edit's command
    line names none of them."""
    from studio import StudioState, apply_all, command_line

    sets = ["task=stairs", "rise_m=0.15", "going_m=0.32", "stair_steps=6", "down=true"]
    state = apply_all(StudioState(source="run", n_frames=10), sets)
    again = apply_all(StudioState(source="run", n_frames=10), state.settings.assignments())
    assert again.settings == state.settings
    line = command_line(state, motion_path="m.csv", model_path="model.json")
    assert line.endswith(
        "rotosynth stairs --rise 0.15 --going 0.32 --steps 6 --down --model model.json "
        "-o stairs.csv"
    )
    edit = apply_all(state, ["task=edit", "clearance=0.02"])
    assert command_line(edit, motion_path="m.csv").endswith(
        "rotosynth edit m.csv --clearance 0.02 -o edited.csv"
    )
