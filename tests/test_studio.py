"""rotosynth studio: the state model, the worker, the scripted (headless) mode, no display."""

from __future__ import annotations

import itertools
import json
import shutil
import threading

import cv2
import numpy as np
import pytest

from pipeline.app.cli import main
from pipeline.core.errors import BadInput
from pipeline.formats.motion_io import read_motion
from tests.conftest import SAMPLES


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run folder as ``rotosynth run`` leaves it, from the sample's truth (markers.csv
    layout) and motion, its input the committed footage."""
    run = tmp_path_factory.mktemp("studio") / "run"
    (run / "track").mkdir(parents=True)
    shutil.copy(SAMPLES / "walk_scuff_truth.csv", run / "track" / "markers.csv")
    shutil.copy(SAMPLES / "walk_scuff_motion.csv", run / "track" / "motion.csv")
    shutil.copy(SAMPLES / "walk_scuff_motion.json", run / "track" / "motion.json")
    report = {"input": str(SAMPLES / "walk_scuff.mp4")}
    (run / "run_report.json").write_text(json.dumps(report), encoding="utf-8")
    return run


def _state(n=271):
    from studio import StudioState

    return StudioState(source="x", n_frames=n)


def _cli_stderr(capsys, argv) -> tuple[int, str]:
    capsys.readouterr()
    code = main(argv)
    return code, capsys.readouterr().err.strip()


def test_apply_validates_as_the_edit_command(capsys, tmp_path):
    from studio import Settings, apply, apply_all

    s = apply_all(_state(), ["clearance=0.03", "rate_scale=1.1", "plant_feet=on", "frame=120"])
    assert s.settings == Settings(clearance=0.03, rate_scale=1.1, plant_feet=True)
    assert s.frame == 120
    assert apply(s, "du_max=none").settings.du_max is None
    motion = str(SAMPLES / "walk_scuff_motion.csv")
    out = str(tmp_path / "e.csv")
    # a value out of range: the command's own line
    with pytest.raises(BadInput) as info:
        apply(s, "clearance=0.7")
    code, err = _cli_stderr(capsys, ["edit", motion, "--clearance", "0.7", "-o", out])
    assert code == 2 and err == f"rotosynth edit: {info.value}"
    # a value of the wrong type: argparse's message for that option
    with pytest.raises(BadInput) as info:
        apply(s, "rate_scale=-1")
    with pytest.raises(SystemExit):
        main(["edit", motion, "--rate-scale", "-1", "-o", out])
    assert str(info.value) in capsys.readouterr().err
    for bad in ("frame=271", "frame=-1", "speed=0", "ghost=maybe", "colour=3", "clearance"):
        with pytest.raises(BadInput):
            apply(s, bad)
    assert not (tmp_path / "e.csv").exists()


def test_command_line_reproduces_the_state():
    from studio import apply_all, command_line

    s = apply_all(_state(), ["clearance=0.03", "step_length_scale=1.2", "frame=7"])
    line = command_line(s, motion_path="m.csv")
    assert line == (
        "rotosynth studio x --set clearance=0.03 --set step_length_scale=1.2 --frame 7"
        " ; rotosynth edit m.csv --clearance 0.03 --step-length-scale 1.2 -o edited.csv"
    )
    assert apply_all(_state(), s.settings.assignments()).settings == s.settings


class _GatedWorker:
    """A Worker whose first solve waits for a gate, logging what it solves."""

    @staticmethod
    def make(motion, where):
        from studio import Worker

        class Gated(Worker):
            def __init__(self, *a, **k):
                self.gate, self.started, self.log = threading.Event(), threading.Event(), []
                super().__init__(*a, **k)

            def _solve(self, settings):
                self.log.append(settings)
                self.started.set()
                if len(self.log) == 1:
                    assert self.gate.wait(30)
                return super()._solve(settings)

        return Gated(motion, where=where)


def test_worker_latest_request_wins_and_refusals_are_the_commands(capsys, tmp_path):
    from studio import Settings

    path = str(SAMPLES / "walk_scuff_motion.csv")
    worker = _GatedWorker.make(read_motion(path), path)
    try:
        a, b, c = (Settings(clearance=x) for x in (0.01, 0.02, 0.025))
        worker.submit(a)
        assert worker.started.wait(30)
        worker.submit(b)  # replaced before it starts: never solved
        third = worker.submit(c)
        assert worker.busy and worker.poll() is None
        worker.gate.set()
        solved = worker.wait(third)
        assert solved.generation == 3 and solved.settings == c and solved.error is None
        assert worker.log == [a, c] and worker.dropped == 1
        assert solved.result.motion.source["edited"]["clearance_m"] == 0.025
        assert worker.poll() is None  # read once
        # back to an earlier setting: kept, so no new solve
        again = worker.wait(worker.submit(c))
        assert again.result is solved.result and worker.log == [a, c]
    finally:
        worker.close()
    # an infeasible edit (a figure that never steps): the line rotosynth edit refuses it with
    from pipeline.formats.motion_io import write_motion
    from studio import Worker
    from tests.conftest import standing_motion

    still = tmp_path / "still.csv"
    write_motion(still, standing_motion(30))
    worker = Worker(read_motion(still), where=str(still))
    try:
        refused = worker.wait(worker.submit(Settings(clearance=0.02)))
    finally:
        worker.close()
    assert refused.result is None and "no detectable steps" in refused.error
    code, err = _cli_stderr(
        capsys, ["edit", str(still), "--clearance", "0.02", "-o", str(tmp_path / "e.csv")]
    )
    assert code == 2
    assert err == "rotosynth edit: " + refused.error


def test_scripted_studio_equals_edit_and_shows_footage_and_biped(run_dir, tmp_path, capsys):
    from pipeline.edge.edit import source_times
    from pipeline.formats.video import iter_frames
    from pipeline.render.clip import ClipScene, RenderOptions
    from pipeline.render.scene import FigureStyle

    png, saved, edited = tmp_path / "out.png", tmp_path / "out" / "edited.csv", tmp_path / "e.csv"
    argv = ["studio", str(run_dir), "--set", "clearance=0.03", "--set", "rate_scale=1.1"]
    assert main([*argv, "--frame", "120", "--screenshot", str(png), "--save", str(saved)]) == 0
    assert (
        main(
            [
                "edit",
                str(run_dir / "track" / "motion.csv"),
                "--clearance",
                "0.03",
                "--rate-scale",
                "1.1",
                "-o",
                str(edited),
            ]
        )
        == 0
    )
    a, b = read_motion(saved), read_motion(edited)
    assert a.n_frames == b.n_frames == 246  # 271 frames played 1.1 x faster
    assert np.abs(a.angles_rad - b.angles_rad).max() <= 1e-9
    assert np.abs(a.hip_xy_m - b.hip_xy_m).max() <= 1e-9
    for name in ("edited.json", "edited_report.json", "edited.png"):
        assert (saved.parent / name).is_file()

    image = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)
    assert image.shape == (540, 1920, 3)
    left, right = image[:, :960].astype(int), image[:, 960:].astype(int)
    # the left panel is source frame 120, with the tracked overlay on its markers
    _, frame = next(itertools.islice(iter_frames(SAMPLES / "walk_scuff.mp4"), 120, None))
    frame = frame.astype(int)
    from pipeline.formats.markers_io import read_markers

    table = read_markers(run_dir / "track" / "markers.csv")
    uv = table.uv_px[120]
    far = np.ones((540, 960), bool)
    cols, rows = np.meshgrid(np.arange(960), np.arange(540))
    lo, hi = np.nanmin(uv, axis=0) - 40, np.nanmax(uv, axis=0) + 40
    far &= ~((cols > lo[0]) & (cols < hi[0] + 40) & (rows > lo[1]) & (rows < hi[1]))
    assert far.mean() > 0.5 and np.array_equal(left[far], frame[far])
    hip = np.round(uv[table.names.index("hip")]).astype(int)
    assert np.abs(left[hip[1], hip[0]] - (255, 230, 0)).max() <= 40  # the overlay's yellow
    knee_r = np.round(uv[table.names.index("knee_r")]).astype(int)
    assert np.abs(left[knee_r[1], knee_r[0]] - (255, 60, 60)).max() <= 40
    # the right panel: the edited biped (read back from the saved CSV) at the time that
    # shows source frame 120, in the render's own camera; plain wall above it
    captured = read_motion(run_dir / "track" / "motion.csv")
    scene = ClipScene(
        a, options=RenderOptions(width=960, height=540), time_s=source_times(a, captured)
    )
    pts, view = {k: v[120:121] for k, v in scene.points.items()}, scene.views[120]
    mid = view.to_px(0.5 * (pts["hip"][0] + pts["shoulder"][0])).round().astype(int)
    trunk = right[mid[1], mid[0]]
    assert trunk[2] > trunk[0] + 60, trunk  # shaded trunk blue
    trunk_rgb = np.array(FigureStyle().trunk_rgb) * 255
    assert np.abs(trunk - trunk_rgb).max() < 80
    assert np.abs(right[300, 940] - np.array((0.88, 0.90, 0.93)) * 255).max() <= 2
    # the HUD's darkened panel in the render's top-left corner
    assert right[14:20, 14:20].mean() < 0.8 * right[300, 940].mean()


def test_no_display_says_so_in_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, err = _cli_stderr(capsys, ["studio", str(SAMPLES / "walk_scuff_motion.csv")])
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith("rotosynth studio: no display") and "--screenshot" in err


def test_a_run_folder_bounded_by_its_model_is_re_solved_with_it(run_dir, tmp_path):
    """A run whose edit its identified model bounded (``run_report.json``'s
    ``models.edit``): the studio re-solves with that model (``--model``), as the run
    did, and its edit options say so; without that record, with the capture's bounds."""
    import shutil

    from studio.source import open_source

    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    assert open_source(run).settings.model is None
    (run / "model.json").write_text("{}", encoding="utf-8")
    report = json.loads((run / "run_report.json").read_text(encoding="utf-8"))
    report["models"] = {"edit": {"model": "model.json", "bounds_from": "model"}}
    (run / "run_report.json").write_text(json.dumps(report), encoding="utf-8")
    source = open_source(run)
    assert source.settings.model == str(run / "model.json")
    assert "--model" in source.settings.edit_arguments()


def test_du_plot_draws_the_shown_dofs_own_bound():
    """The ``Δu`` plot's ±line is the bound the edit applied to the DOF shown (per DOF,
    ``DisplacementBounds.of``), not the largest of them (``du_max_radps2``)."""
    from studio import Settings
    from studio.plots import LEG_DOFS, du_shown, plot_data
    from studio.worker import solve_edit

    path = str(SAMPLES / "walk_scuff_motion.csv")
    captured = read_motion(path)
    result = solve_edit(captured, Settings(clearance=0.03), where=path)
    p = plot_data(captured, result)
    bounds = {d: du_shown(p, d)[1] for d in LEG_DOFS}
    assert bounds == {d: result.bounds.of(d)[0] for d in LEG_DOFS}
    assert min(bounds.values()) < 0.8 * result.bounds.du_max_radps2  # they differ
    series, _ = du_shown(p, "thigh_r")
    assert [name for name, _ in series] == ["thigh_r"]
    np.testing.assert_array_equal(series[0][1], p.du_radps2[:, LEG_DOFS.index("thigh_r")])
    # the trunk (not displaced): every leg DOF, no single bound; unedited: no bound
    assert du_shown(p, "trunk")[1] is None and len(du_shown(p, "trunk")[0]) == 6
    assert du_shown(plot_data(captured), "thigh_r")[1] is None


def test_an_export_says_when_it_is_done_or_the_commands_refusal(tmp_path, capsys):
    """The window's exports run as commands of their own; polled, each says
    ``exported PATH`` (the file written) or the command's own one-line refusal."""
    from pathlib import Path

    from studio.desk import Export, export_command

    saved = tmp_path / "edited.csv"
    shutil.copy(SAMPLES / "walk_scuff_motion.csv", saved)
    shutil.copy(SAMPLES / "walk_scuff_motion.json", tmp_path / "edited.json")
    job = Export(*export_command(saved, "bvh"))
    assert job.started == f"exporting {tmp_path / 'edited.bvh'} (rotosynth export)"
    assert job.wait(120) == f"exported {tmp_path / 'edited.bvh'}" and not job.failed
    assert (tmp_path / "edited.bvh").read_text().startswith("HIERARCHY")
    missing = tmp_path / "gone.csv"
    job = Export(*export_command(missing, "mot"))
    said = job.wait(120)
    code, err = _cli_stderr(capsys, ["export", str(missing), "--to", "mot", "-o", "x.mot"])
    assert job.failed and code == 2 and said == err and "no such file" in said
    assert not Path(tmp_path / "gone.mot").exists()


def test_a_solving_process_dead_before_ready_is_said_and_solving_goes_on():
    """The spawned solver killed before it said "ready": the worker's thread lives on,
    says so (``fault``, the window's error line) and solves in the thread from then on,
    results equal to the process's (``rotosynth edit``'s)."""
    from studio import Settings, Worker
    from studio.worker import solve_edit

    path = str(SAMPLES / "walk_scuff_motion.csv")
    motion = read_motion(path)
    worker = Worker(motion, where=path, process=True)
    try:
        worker._process._proc.kill()  # its imports take seconds: long before "ready"
        worker._process._proc.join(10)
        first = worker.wait(worker.submit(Settings(clearance=0.02)))
        second = worker.wait(worker.submit(Settings(clearance=0.03)))
        assert worker._thread.is_alive() and worker._process is None
    finally:
        worker.close()
    assert worker.fault.startswith("internal error: the solving process ended (EOFError)")
    assert first.error is None and second.error is None
    want = solve_edit(motion, Settings(clearance=0.03), where=path)
    assert np.array_equal(second.result.motion.angles_rad, want.motion.angles_rad)
