"""The studio window itself, under Xvfb (``.ci/run`` installs it when absent): opened,
its clearance slider moved by mouse events through moderngl-window and ImGui, the
solve waited for, a screenshot taken, closed (``tests/studio_window_driver.py``)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.test_studio import run_dir  # noqa: F401  (the fixture)
from tests.test_studio_tasks import model_run  # noqa: F401  (the fixture)

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def xvfb():
    """A private X display: ``DISPLAY`` value of an Xvfb started for this module."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.fail("Xvfb is not installed (Debian: apt-get install xvfb; .ci/run does it)")
    read, write = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(write), "-screen", "0", "1280x720x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    assert number, "Xvfb gave no display number"
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=10)


def _drive(display: str, source, out, *mode: str) -> dict:
    """``tests/studio_window_driver.py SOURCE OUT [mode]`` on ``display``: its result."""
    env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(REPO)}
    env.pop("WAYLAND_DISPLAY", None)
    driver = str(REPO / "tests" / "studio_window_driver.py")
    proc = subprocess.run(
        [sys.executable, driver, str(source), str(out), *mode],
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads((out / "result.json").read_text())


def test_window_slider_resolves_and_shows(xvfb, run_dir, tmp_path):  # noqa: F811
    res = _drive(xvfb, run_dir, tmp_path)
    # dragged from 25 % to 60 % of the 0..0.06 m slider: ImGui's value at the release
    assert abs(res["clearance"] - 0.036) <= 0.002, res["clearance"]
    assert res["clearance"] != 0.02  # the state started at 0.02: the drag changed it
    # what was solved and shown is the newest request, the edit with that clearance
    assert res["generation"] == res["requested"] > res["first_generation"]
    assert res["solved_clearance"] == res["edited_clearance_m"] == res["clearance"]
    assert res["error"] is None and res["solving_frames"] >= 1
    # Xvfb's software GL keeps the back buffer: the panels are redrawn in part, and what
    # the partial redraws built is what a whole redraw draws
    assert res["partial"] is True
    assert res["partial_vs_full_max_diff"] == 0
    # "copy" put the reproducing command line on the system clipboard: pyglet reads it
    # back in the window, and another program's pyglet window pastes it
    clip = res["clipboard"]
    assert clip["command_line"].startswith("rotosynth studio "), clip
    assert clip["window"] == clip["command_line"], clip
    assert clip["elsewhere"] == repr(clip["command_line"]), clip
    assert clip["notice"] == "copied the command line to the clipboard"
    # the "bvh" button: saved, exported in its own process, polled until it said so
    bvh = Path(res["save_path"]).with_suffix(".bvh")
    assert res["exporting"] == f"exporting {bvh} (rotosynth export)", res["exporting"]
    assert res["exported"] == f"exported {bvh}" and bvh.read_text().startswith("HIERARCHY")
    image = cv2.cvtColor(cv2.imread(str(tmp_path / "window.png")), cv2.COLOR_BGR2RGB)
    assert image.shape == (720, 1280, 3) and res["size"] == [720, 1280, 3]
    x0, y0, x1, y1 = (round(v) for v in res["rects"]["render"])
    render = image[y0:y1, x0:x1].astype(int)
    blue = (render[..., 2] > render[..., 0] + 60) & (render[..., 2] > 120)
    assert blue.sum() > 500  # the shaded trunk
    sky = np.abs(render - np.array((0.88, 0.90, 0.93)) * 255).max(axis=-1) <= 3
    assert sky.mean() > 0.3  # the render's plain wall fills much of its panel
    x0, y0, x1, y1 = (round(v) for v in res["rects"]["video"])
    video = image[y0:y1, x0:x1].astype(int)
    yellow = np.abs(video - (255, 230, 0)).max(axis=-1) <= 40
    assert yellow.sum() >= 4  # the tracked overlay's yellow hip / shoulder dots


def test_window_stairs_task_follows_the_climb_and_saves_it(xvfb, model_run, tmp_path):  # noqa: F811
    """With a run's model: the task offered and "stairs" chosen in its combo, the rise
    slider dragged, both through the UI's events, the climb solved in the worker, the timeline and plots on the climb's own
    frames, and "save" writes what ``rotosynth stairs`` writes for that rise."""
    from pipeline.app.cli import main
    from pipeline.formats.motion_io import read_motion

    res = _drive(xvfb, model_run, tmp_path, "stairs")
    assert res["offered"] and res["task"] == "stairs" and res["error"] is None
    # dragged from 25 % to 75 % of the 0.05..0.25 m slider: ImGui's value at the release
    assert abs(res["rise_m"] - 0.2) <= 0.01 and res["rise_m"] != 0.17, res["rise_m"]
    assert res["n_frames"] == res["motion_frames"] == res["plot_frames"]
    assert res["has_before"] is False  # a climb has no captured angles to compare
    saved = tmp_path / "climb.csv"
    assert res["notice"] == f"saved {saved} (+ .json, _report.json, .png)"
    ref = tmp_path / "ref.csv"
    rise = f"{res['rise_m']:g}"
    argv = ["stairs", "--rise", rise, "--going", "0.28", "--steps", "4"]
    assert main([*argv, "--model", str(model_run / "model.json"), "-o", str(ref)]) == 0
    assert read_motion(ref).n_frames == res["motion_frames"]
    assert saved.read_bytes() == ref.read_bytes()
    # the "bvh" button exported the climb: all its frames
    bvh = saved.with_suffix(".bvh")
    assert res["exported"] == f"exported {bvh}", res["exported"]
    text = bvh.read_text()
    assert text.startswith("HIERARCHY") and f"Frames: {res['motion_frames']}" in text
