"""The studio window: moderngl-window (pyglet) for the window and its events, Dear ImGui
and ImPlot through imgui-bundle for the panels, the project's renderer for the view.

:class:`StudioApp` is driven one frame at a time (:meth:`StudioApp.step`), so a test or
a benchmark runs the same loop as :func:`run_window`.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

from pipeline.errors import BadInput

from .picture import Picture
from .plots import plot_data
from .source import Source, VideoFrames
from .state import StudioState, apply
from .worker import Worker

#: Largest width the footage is kept at in the window (its frames are all kept).
FOOTAGE_MAX_WIDTH = 640
#: MSAA samples of the window's view (the headless screenshot keeps the renderer's 4).
VIEW_MSAA = 2
#: While the worker solves, each frame yields this long to it (the solve and llvmpipe
#: share the CPU with the UI thread); idle, the window redraws no faster than 200 Hz.
SOLVING_YIELD_S = 0.03
IDLE_S = 0.005


def display_missing() -> str | None:
    """Why no window can open here (None when a display is there)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "neither DISPLAY nor WAYLAND_DISPLAY is set"
    return None


def create_window(size=(1280, 720), *, title: str = "rotosynth studio"):
    """A moderngl-window (pyglet, OpenGL 3.3, no vsync) of ``size``; BadInput when none
    opens (no display reachable)."""
    try:
        from moderngl_window.context.pyglet import Window

        return Window(title=title, size=size, gl_version=(3, 3), vsync=False, resizable=True)
    except Exception as exc:  # pyglet / X raise assorted errors
        first = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise BadInput(
            f"no display to open the window on ({first}); for headless use give "
            "--screenshot PNG (and/or --save CSV)"
        ) from None


class StudioApp:
    """One window's studio: state, worker, view textures and panels.

    ``rects`` holds, after each frame, the screen rectangle ``(x0, y0, x1, y1)`` (px,
    y down) of every named widget, so scripts can aim events at them.
    """

    def __init__(self, wnd, source: Source, state: StudioState) -> None:
        from imgui_bundle import imgui, implot
        from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer

        self.wnd, self.source, self.state = wnd, source, state
        imgui.create_context()
        implot.create_context()
        imgui.get_io().set_ini_filename("")
        # on llvmpipe every anti-aliasing fringe is paid in fill: plain lines and fills
        style = imgui.get_style()
        style.anti_aliased_lines = style.anti_aliased_fill = False
        self.gui = ModernglWindowRenderer(wnd)
        for name in (
            "resize",
            "key_event",
            "mouse_position_event",
            "mouse_drag_event",
            "mouse_scroll_event",
            "mouse_press_event",
            "mouse_release_event",
            "unicode_char_entered",
        ):
            setattr(wnd, f"{name}_func", getattr(self.gui, name))
        ctx = wnd.ctx
        self.frames = (
            VideoFrames(source.video, max_width=FOOTAGE_MAX_WIDTH) if source.video else None
        )
        size = self.frames.size if self.frames else (640, 360)
        self.picture = Picture(source, size=size, ctx=ctx, samples=VIEW_MSAA)
        self.view_tex = ctx.texture(size, 4)
        self.gui.register_texture(self.view_tex)
        self.video_tex = None
        if self.frames is not None:
            self.video_tex = ctx.texture(self.frames.size, 3)
            self.gui.register_texture(self.video_tex)
        self.worker = Worker(source.motion, where=str(source.motion_path or source.path))
        self.requested = self.worker.submit(state.settings)
        self.solved = None
        self.error: str | None = None
        self.plots = plot_data(source.motion)
        self.rects: dict[str, tuple[float, float, float, float]] = {}
        self.notice = ""
        self.solving_frames = 0  # frames drawn with the "solving…" indicator
        self._drawn = None  # (frame, result generation, ghost) last drawn into the view
        self._video_frame = None
        self._play_clock = 0.0
        self._last = time.perf_counter()
        self.frame_times_s: list[float] = []
        self.shown_at: dict[int, float] = {}  # generation -> when its motion was first drawn
        from . import panels

        self._panels = panels

    # --- state changes: every one goes through apply() ---------------------------------
    def set(self, assignment: str) -> bool:
        """Apply ``"key=value"`` (what a widget does); an edit change is re-solved in the
        worker. A refusal is shown in the window; returns whether it was accepted."""
        try:
            new = apply(self.state, assignment)
        except BadInput as exc:
            self.error = str(exc)
            return False
        old, self.state = self.state, new
        if new.settings != old.settings:
            self.error = None
            self.requested = self.worker.submit(new.settings)
        return True

    # --- one frame ---------------------------------------------------------------------
    def step(self) -> None:
        """Take the worker's news, advance playback, draw the view and the panels."""
        from imgui_bundle import imgui

        now = time.perf_counter()
        dt, self._last = now - self._last, now
        self._take_result()
        self._advance(dt)
        self._draw_view()
        self.wnd.use()
        self.wnd.clear(0.12, 0.12, 0.13)
        io = imgui.get_io()
        io.delta_time = max(dt, 1e-4)
        imgui.new_frame()
        self._panels.draw_all(self)
        imgui.render()
        self.gui.render(imgui.get_draw_data())
        if self.solved is not None and self.solved.generation not in self.shown_at:
            self.shown_at[self.solved.generation] = time.perf_counter()
        self.wnd.swap_buffers()
        self.frame_times_s.append(time.perf_counter() - now)
        del self.frame_times_s[:-1000]

    def run_frame(self) -> None:
        """:meth:`step`, then give the CPU away: to the solve while one runs, or a
        moment when nothing plays."""
        self.step()
        if self.worker.busy:
            time.sleep(SOLVING_YIELD_S)
        elif not self.state.playing:
            time.sleep(IDLE_S)

    def _take_result(self) -> None:
        solved = self.worker.poll()
        if solved is None:
            return
        self.solved = solved
        if solved.error is not None:
            self.error = solved.error
            return
        self.error = None
        self.picture.show(solved.result.motion)
        self.plots = plot_data(self.source.motion, solved.result)

    def _advance(self, dt: float) -> None:
        state = self.state
        if not state.playing:
            self._play_clock = 0.0
            return
        self._play_clock += dt * state.speed * self.source.motion.fps
        frames, self._play_clock = int(self._play_clock), self._play_clock % 1.0
        if frames:
            k = state.frame + frames
            if k >= state.n_frames:
                if state.loop:
                    k %= state.n_frames
                else:
                    k = state.n_frames - 1
                    self.set("playing=false")
            self.set(f"frame={k}")

    def _draw_view(self) -> None:
        state = self.state
        generation = None if self.solved is None else self.solved.generation
        key = (state.frame, generation, state.ghost)
        if key != self._drawn:
            self.picture.draw(state.frame, ghost=state.ghost)
            self.picture.renderer.copy_to(self.view_tex)
            self._drawn = key
        if self.frames is not None and self._video_frame != state.frame:
            from .source import source_frame

            self.video_tex.write(source_frame(self.source, self.frames, state.frame).tobytes())
            self._video_frame = state.frame

    # --- output ------------------------------------------------------------------------
    def screenshot(self) -> np.ndarray:
        """The window's last drawn frame, ``(height, width, 3)`` uint8 RGB, row 0 at top."""
        fbo = self.wnd.fbo
        w, h = fbo.size
        data = fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def save(self, path: str | Path) -> str:
        """Write the shown edit as ``rotosynth edit -o`` does; returns what was done."""
        from .scripted import save_edit

        if self.solved is None or self.solved.result is None:
            raise BadInput("nothing solved to save yet")
        save_edit(self.source, self.solved.result, path)
        return f"saved {path} (+ .json, _report.json, .png)"

    def export(self, saved: str | Path, kind: str) -> str:
        """Start ``rotosynth render`` (mp4) or ``rotosynth export`` of a saved edit in
        its own process; returns what was started."""
        import subprocess

        saved = Path(saved)
        command = [sys.executable, "-m", "pipeline.cli"]
        if kind == "mp4":
            out = saved.with_suffix(".mp4")
            command += ["render", str(saved), "-o", str(out), "--hud"]
            if self.source.motion_path is not None:
                command += ["--ghost", str(self.source.motion_path)]
        else:
            out = saved.with_suffix(f".{kind}")
            command += ["export", str(saved), "--to", kind, "-o", str(out)]
        self._export = subprocess.Popen(command, stdout=subprocess.DEVNULL)
        return f"exporting {out} (rotosynth {command[3]})"

    def close(self) -> None:
        from imgui_bundle import imgui, implot

        self.worker.close()
        self.picture.release()
        self.gui.shutdown()
        implot.destroy_context()
        imgui.destroy_context()
        self.wnd.close()
        self.wnd.destroy()


def run_window(source: Source, state: StudioState) -> int:
    """Open the window on ``source`` at ``state`` and run it until it is closed."""
    wnd = create_window()
    app = StudioApp(wnd, source, state)
    try:
        while not wnd.is_closing:
            app.run_frame()
    finally:
        app.close()
    return 0
