"""The studio without a window: settings applied as the sliders apply them, one solve in
the worker, then a screenshot and / or the edited motion written, and exit."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from pipeline.core.errors import BadInput

from .picture import Picture, compose, render_size
from .source import Source, VideoFrames
from .state import StudioState, apply


def solve_state(source: Source, state: StudioState, *, timeout_s: float = 300.0):
    """The worker's result for ``state``'s settings (an ``EditResult``, or a task's
    :class:`studio.tasks.TaskResult`).

    Raises
    ------
    BadInput
        The refusal, the line the task's command (``rotosynth edit``, ``synth``,
        ``stairs``) gives.
    """
    worker = source.solver()
    try:
        solved = worker.wait(worker.submit(state.settings), timeout_s=timeout_s)
    finally:
        worker.close()
    if solved.error is not None:
        if solved.error.startswith("internal error: "):
            raise RuntimeError(solved.error.removeprefix("internal error: "))
        raise BadInput(solved.error)
    return solved.result


def screenshot(source: Source, state: StudioState, result, *, size=(1280, 720)):
    """Frame ``state.frame`` as the window shows it (:func:`picture.compose`), uint8 RGB."""
    # frames are kept up to the one shown only: at the footage's own size
    frames = VideoFrames(source.video, budget_bytes=1 << 40) if source.video is not None else None
    picture = Picture(source, size=render_size(source, frames, size))
    try:
        picture.show_result(result)
        return compose(source, frames, picture, state.frame, ghost=state.ghost, hud=state.hud)
    finally:
        picture.release()


def write_png(path: str | Path, image) -> None:
    """``image`` (RGB uint8) as a PNG at ``path``, atomically."""
    import cv2

    from pipeline.formats.atomic import atomic_paths

    if Path(path).suffix.lower() != ".png":
        raise BadInput(f"{path}: the screenshot is written as a .png")
    with atomic_paths(path) as (tmp,):
        ok, data = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        if not ok:
            raise RuntimeError("PNG encoding failed")
        tmp.write_bytes(data.tobytes())


def save_result(source: Source, result, path: str | Path) -> dict:
    """The edited (or synthesised) motion and its report and plot, as ``rotosynth edit``
    (``synth``, ``stairs``) ``-o`` writes them."""
    from pipeline.edge.edit import write_edit

    from .tasks import save_task

    if not str(path).lower().endswith(".csv"):
        raise BadInput(f"{path}: the edited motion is written as a .csv (with its .json)")
    if getattr(result, "task", "edit") != "edit":
        return save_task(result, path)
    return write_edit(source.motion, result, Path(path))


def run_scripted(
    source: Source,
    state: StudioState,
    *,
    screenshot_path: str | None,
    save_path: str | None,
    size=(1280, 720),
    frame: int | None = None,
) -> int:
    """Solve ``state``, write what was asked for, say where; exit status 0.

    ``frame``: the frame shown (``--frame``), of the solved motion (a synthesis task's
    has a length of its own).
    """
    from pipeline.edge.edit import warn_shortfalls

    for path, suffix in ((screenshot_path, ".png"), (save_path, ".csv")):
        if path is not None and Path(path).suffix.lower() != suffix:
            raise BadInput(f"{path}: expected a {suffix} file")
    result = solve_state(source, state)
    task = getattr(result, "task", "edit")
    if frame is not None:
        n = result.motion.n_frames if task != "edit" else state.n_frames
        state = apply(replace(state, n_frames=n), f"frame={frame}")
    if save_path is not None:
        report = save_result(source, result, save_path)
        if task != "edit":
            print(f"{save_path}: {result.motion.n_frames} frames ({task})")
        else:
            warn_shortfalls("studio", report["not_reached"])
            print(
                f"{save_path}: {result.motion.n_frames} frames, "
                f"{len(result.swings)} swing(s) edited"
            )
    if screenshot_path is not None:
        image = screenshot(source, state, result, size=size)
        write_png(screenshot_path, image)
        print(
            f"{screenshot_path}: frame {state.frame}, {image.shape[1]}x{image.shape[0]}",
            file=sys.stdout,
        )
    return 0
