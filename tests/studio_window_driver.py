"""Drives the studio window under a display (``tests/test_studio_window.py`` runs it under
Xvfb): open, move the clearance slider by mouse events, wait for the solve, screenshot,
close. Writes ``OUT/result.json`` and ``OUT/window.png``.

Usage: python tests/studio_window_driver.py SOURCE OUT [stairs]

With ``stairs`` (a run folder with its model): "stairs" chosen in the task combo, the
rise slider dragged, the climb solved, shown, saved and exported (:func:`stairs`).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path


def main(source_path: str, out: str) -> int:
    import cv2
    import numpy as np

    from studio import StudioState, apply, open_source
    from studio.window import StudioApp, create_window

    out_dir = Path(out)
    source = open_source(source_path)
    state = apply(StudioState(source=source_path, n_frames=source.n_frames), "clearance=0.02")
    state = apply(state, "frame=120")
    wnd = create_window((1280, 720))
    app = StudioApp(wnd, source, state)
    try:
        first = _until(app, lambda: app.solved is not None)
        x0, y0, x1, y1 = app.rects["clearance"]
        _drag(app, "clearance", 0.25, 0.6)
        t_release = time.perf_counter()
        app.step()
        requested = app.requested
        _until(app, lambda: app.solved.generation >= requested and not app.worker.busy)
        for _ in range(2):
            app.step()
        image = app.screenshot()
        cv2.imwrite(str(out_dir / "window.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        # play a few frames (the view, HUD, timeline and plot cursors redrawn in part),
        # stop, then the same frame drawn whole: the two must be the same pixels
        app.set("playing=true")
        for _ in range(12):
            app.step()
        app.set("playing=false")
        app.step()
        in_part = app.screenshot()
        app.gui.full_next = True
        app.step()
        whole = app.screenshot()
        _click(app, "save_bvh")  # saves the edit, then exports it in its own process
        exporting = app.notice
        deadline = time.monotonic() + 120
        while app.exports and time.monotonic() < deadline:
            app.step()
        exported = app.notice
        clipboard = _copy_and_paste_elsewhere(app)
        result = {
            "exporting": exporting,
            "exported": exported,
            "save_path": app.save_path,
            "clipboard": clipboard,
            "first_generation": first,
            "slider": [x0, y0, x1, y1],
            "clearance": app.state.settings.clearance,
            "solved_clearance": app.solved.settings.clearance,
            "edited_clearance_m": app.solved.result.motion.source["edited"]["clearance_m"],
            "generation": app.solved.generation,
            "requested": requested,
            "error": app.error,
            "solving_frames": app.solving_frames,
            "solve_to_screen_s": app.shown_at[app.solved.generation] - t_release,
            "rects": app.rects,
            "size": list(image.shape),
            "partial": app.gui.partial,
            "partial_vs_full_max_diff": int(np.abs(in_part.astype(int) - whole).max()),
            "partial_px_last_frame": app.gui.drawn_px,
        }
    finally:
        app.close()
    (out_dir / "result.json").write_text(json.dumps(result, indent=1), encoding="utf-8")
    return 0


#: Another program pasting: its own pyglet window reads the X CLIPBOARD selection.
PASTE = (
    "import pyglet; w = pyglet.window.Window(visible=False); "
    "print(repr(w.get_clipboard_text())); w.close()"
)


def _drag(app, name: str, a: float, b: float) -> None:
    """Press on slider ``name`` at fraction ``a`` of it, drag to ``b``, release:
    pyglet's events (y up), through moderngl-window's handlers into ImGui's input."""
    import pyglet

    x0, y0, x1, y1 = app.rects[name]
    y = app.wnd.height - 0.5 * (y0 + y1)
    win = app.wnd._window
    xa, xb = x0 + a * (x1 - x0), x0 + b * (x1 - x0)
    win.dispatch_event("on_mouse_motion", xa, y, 0, 0)
    app.step()
    win.dispatch_event("on_mouse_press", xa, y, pyglet.window.mouse.LEFT, 0)
    app.step()
    for k in range(1, 6):
        x = xa + (xb - xa) * k / 5
        win.dispatch_event("on_mouse_drag", x, y, (xb - xa) / 5, 0, pyglet.window.mouse.LEFT, 0)
        app.step()
    win.dispatch_event("on_mouse_release", xb, y, pyglet.window.mouse.LEFT, 0)


def stairs(source_path: str, out: str) -> int:
    """With a model: "stairs" chosen in the task combo, the rise slider dragged, the
    climb solved and shown, saved by the "save" button and exported by "bvh"."""
    import cv2

    from studio import StudioState, open_source
    from studio.window import StudioApp, create_window

    out_dir = Path(out)
    source = open_source(source_path)
    wnd = create_window((1280, 720))
    app = StudioApp(wnd, source, StudioState(source=source_path, n_frames=source.n_frames))
    try:
        _until(app, lambda: app.solved is not None)
        app.step()
        offered = "task" in app.rects
        _click(app, "task")  # the task combo opened, "stairs" chosen in it
        app.step()
        _click(app, "task_stairs")
        app.step()
        _drag(app, "rise_m", 0.25, 0.75)
        app.step()
        requested = app.requested
        _until(app, lambda: app.solved.generation >= requested and not app.worker.busy)
        for _ in range(3):
            app.step()
        cv2.imwrite(str(out_dir / "window.png"), cv2.cvtColor(app.screenshot(), cv2.COLOR_RGB2BGR))
        app.save_path = str(out_dir / "climb.csv")
        _click(app, "save_csv")
        saved = app.notice
        _click(app, "save_bvh")  # saved again, then exported in its own process
        deadline = time.monotonic() + 120
        while app.exports and time.monotonic() < deadline:
            app.step()
        result = {
            "exported": app.notice,
            "offered": offered,
            "rise_m": app.state.settings.rise_m,
            "task": getattr(app.solved.result, "task", None),
            "error": app.error,
            "n_frames": app.state.n_frames,
            "motion_frames": app.solved.result.motion.n_frames,
            "plot_frames": len(app.plots.after_time_s),
            "has_before": app.plots.before_deg is not None,
            "notice": saved,
            "rects": app.rects,
        }
    finally:
        app.close()
    (out_dir / "result.json").write_text(json.dumps(result, indent=1), encoding="utf-8")
    return 0


def _click(app, name: str) -> None:
    """A left click at the centre of widget ``name`` (pyglet's events, y up), seen by
    ImGui by the time this returns."""
    import pyglet

    x0, y0, x1, y1 = app.rects[name]
    x, y = 0.5 * (x0 + x1), app.wnd.height - 0.5 * (y0 + y1)
    win = app.wnd._window
    win.dispatch_event("on_mouse_motion", x, y, 0, 0)
    app.step()
    win.dispatch_event("on_mouse_press", x, y, pyglet.window.mouse.LEFT, 0)
    app.step()
    win.dispatch_event("on_mouse_release", x, y, pyglet.window.mouse.LEFT, 0)
    app.step()  # pyglet queues each event to the frame's end: the press is seen here,
    app.step()  # the release (the click) here


def _copy_and_paste_elsewhere(app) -> dict:
    """Click "copy", then read the clipboard back through pyglet: the window's own, and
    another process's window (served by this window's event loop meanwhile)."""
    import subprocess

    from studio.state import command_line

    _click(app, "copy")
    app.step()
    motion_path = str(app.source.motion_path) if app.source.motion_path else None
    paste = subprocess.Popen(
        [sys.executable, "-c", PASTE], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 60
    while paste.poll() is None and time.monotonic() < deadline:
        app.step()  # dispatches X events: answers the other program's request
    if paste.poll() is None:
        paste.kill()
    out, err = paste.communicate()
    return {
        "command_line": command_line(app.state, motion_path=motion_path),
        "window": app.wnd._window.get_clipboard_text(),
        "elsewhere": out.strip(),
        "elsewhere_err": err[-500:],
        "notice": app.notice,
    }


def _until(app, done, timeout_s: float = 60.0):
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > deadline:
            raise TimeoutError("the window did not get there in time")
        app.step()
    return app.solved.generation


if __name__ == "__main__":
    if sys.argv[3:] == ["stairs"]:
        sys.exit(stairs(*sys.argv[1:3]))
    sys.exit(main(*sys.argv[1:]))
