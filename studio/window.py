"""The studio window: moderngl-window (pyglet) for the window and its events, Dear ImGui
and ImPlot through imgui-bundle for the panels, the project's renderer for the view.

:class:`StudioApp` is driven one frame at a time (:meth:`StudioApp.step`), so a test or
a benchmark runs the same loop as :func:`run_window`.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace

import numpy as np

from pipeline.core.errors import BadInput

from .desk import Desk, Export, serve_clipboard
from .picture import Picture
from .plots import plot_data
from .source import Source, VideoFrames, shrink
from .state import StudioState, apply
from .viewcache import ViewCache

#: Largest width the footage is kept at in the window (its frames are all kept).
FOOTAGE_MAX_WIDTH = 640
#: MSAA samples of the window's view (the headless screenshot keeps the renderer's 4):
#: none, the capsules' own edge anti-aliasing leaves it within 2/255 of 4 samples, and on
#: llvmpipe resolving the samples costs a wait and a pass each frame.
VIEW_MSAA = 0
#: Frames are drawn no faster than this: the rest of the CPU is left to the solve.
MAX_FPS = 60.0
#: While the worker solves, each frame yields at least this long to it (the solve and
#: llvmpipe share the CPU with the UI thread); idle, no faster than 200 Hz.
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


class StudioApp(Desk):
    """One window's studio: state, worker, view textures and panels.

    ``rects`` holds, after each frame, the screen rectangle ``(x0, y0, x1, y1)`` (px,
    y down) of every named widget, so scripts can aim events at them.
    """

    def __init__(
        self,
        wnd,
        source: Source,
        state: StudioState,
        *,
        partial: bool | None = None,
        process: bool = True,
    ) -> None:
        from imgui_bundle import imgui, implot

        from .gui import PanelRenderer, back_buffer_kept

        self.wnd, self.source, self.state = wnd, source, state
        imgui.create_context()
        implot.create_context()
        imgui.get_io().set_ini_filename("")
        # on llvmpipe every anti-aliasing fringe is paid in fill: plain lines and fills
        style = imgui.get_style()
        style.anti_aliased_lines = style.anti_aliased_fill = False
        self.gui = PanelRenderer(wnd, partial=back_buffer_kept(wnd) if partial is None else partial)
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
        #: the pictures' aspect; they are drawn at the size they are shown at
        #: (``view_size``, following the panel's ``view_shown``)
        self.view_aspect = self.frames.size if self.frames else (640, 360)
        self.view_size = self.view_aspect
        self.picture = Picture(source, size=self.view_size, ctx=ctx, samples=VIEW_MSAA)
        self._fitted_for = None  # the panel's size the pictures were last fitted to
        self.view_tex = self.video_tex = self._scratch = self._scratch_video = None
        self.view_cache = self.footage_cache = None
        self._make_textures()
        self._written: set[int] = set()  # textures rewritten since the panels were drawn
        self.worker = source.solver(process=process)
        self.requested = self.worker.submit(state.settings)
        self.solved = None
        self.error: str | None = None
        self.plots = plot_data(source.motion)
        self.rects: dict[str, tuple[float, float, float, float]] = {}
        self.notice = ""
        self.exports: list[Export] = []  # running exports, polled each frame
        self.solving_frames = 0  # frames drawn with the "solving…" indicator
        self._drawn = None  # (frame, result generation, ghost) last shown in the view
        self._video_frame = None
        self._play_clock = 0.0
        self._last = time.perf_counter()
        self.frame_times_s: list[float] = []  # the last 1000 frames' step() times
        self.frames_rendered: list[bool] = []  # and whether each drew the render anew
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
        self._poll_exports()
        self._advance(dt)
        drawn = self._draw_view()
        io = imgui.get_io()
        io.delta_time = max(dt, 1e-4)
        imgui.new_frame()
        self._panels.draw_all(self)
        imgui.render()
        if drawn:
            self._copy_view()
        self.wnd.use()
        self.gui.render(imgui.get_draw_data(), changed_textures=self._written)
        self._written = set()
        if self.solved is not None and self.solved.generation not in self.shown_at:
            self.shown_at[self.solved.generation] = time.perf_counter()
            for g in [g for g in self.shown_at if g < self.solved.generation - 64]:
                del self.shown_at[g]  # (a session's thousands of solves)
        self.wnd.swap_buffers()
        serve_clipboard(self.wnd)
        self.frame_times_s.append(time.perf_counter() - now)
        self.frames_rendered.append(drawn)
        del self.frame_times_s[:-1000], self.frames_rendered[:-1000]

    def run_frame(self) -> None:
        """:meth:`step`, then give the CPU away: the rest of the frame at
        :data:`MAX_FPS`, longer to a running solve, a moment when nothing plays."""
        t0 = time.perf_counter()
        self.step()
        rest = 1.0 / MAX_FPS - (time.perf_counter() - t0)
        if self.worker.busy:  # woken as soon as the solve is done
            self.worker.wait_news(max(rest, SOLVING_YIELD_S))
            return
        if not self.state.playing:
            rest = max(rest, IDLE_S)
        if rest > 0:
            time.sleep(rest)

    def _take_result(self) -> None:
        solved = self.worker.poll()
        if solved is None:
            return
        self.solved = solved
        if solved.error is not None:
            self.error = solved.error
            return
        self.error = None
        self.picture.show_result(solved.result)
        self.view_cache.clear()  # frames of the motion shown before
        self.plots = plot_data(self.source.motion, solved.result)
        n = self.picture.n_frames  # the timeline follows a task's motion of its own length
        self.state = replace(self.state, n_frames=n, frame=min(self.state.frame, n - 1))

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

    def _draw_view(self) -> bool:
        """Start drawing the render of the frame shown (and upload the footage's);
        returns whether the render is to be copied into its texture (:meth:`_copy_view`),
        later: llvmpipe rasterises it meanwhile."""
        state = self.state
        self._fit_view()
        if self.frames is not None and self._video_frame != state.frame:
            self.video_tex = self._footage(state.frame)
            self._video_frame = state.frame
        generation = None if self.solved is None else self.solved.generation
        key = (state.frame, generation, state.ghost)
        if key == self._drawn:
            return False
        self._drawn = key
        kept = self.view_cache.get(key)
        if kept is not None:  # drawn before (an earlier loop): shown as it was
            self.view_tex = kept
            return False
        self.picture.draw(state.frame, ghost=state.ghost)
        self.view_tex = self.view_cache.slot(key) or self._scratch
        return True

    def _footage(self, k: int):
        """The texture showing footage frame ``k`` with the tracked overlay (kept: the
        footage does not change with the edit)."""
        kept = self.footage_cache.get(k)
        if kept is not None:
            return kept
        from .source import source_frame

        image = source_frame(self.source, self.frames, k)
        if image.shape[1::-1] != self.view_size:
            image = shrink(image, self.view_size)
        tex = self.footage_cache.slot(k) or self._scratch_video
        tex.write(image.tobytes())
        self._written.add(tex.glo)
        return tex

    def _copy_view(self) -> None:
        self.picture.renderer.copy_to(self.view_tex)
        self._written.add(self.view_tex.glo)

    def _make_textures(self) -> None:
        """The pictures' textures at ``view_size``, shown pixel for pixel: nearest
        texels, opaque (no blending, what they cover is not drawn); the render's kept
        frames (:class:`ViewCache`) and a spare one past its budget."""
        import moderngl

        def register(tex) -> None:
            tex.filter = moderngl.NEAREST, moderngl.NEAREST
            self.gui.register_texture(tex)
            self.gui.opaque.add(tex.glo)

        def unregister(tex) -> None:
            self.gui.remove_texture(tex)
            self.gui.opaque.discard(tex.glo)

        ctx = self.wnd.ctx
        for cache in (self.view_cache, self.footage_cache):
            if cache is not None:
                cache.release()
        for tex in (self._scratch, self._scratch_video):
            if tex is not None:
                unregister(tex)
                tex.release()
        self.view_cache, self.footage_cache = (
            ViewCache(ctx, self.view_size, components=n, on_new=register, on_release=unregister)
            for n in (4, 3)
        )
        self._scratch = self.view_tex = ctx.texture(self.view_size, 4)
        self._scratch_video = self.video_tex = None
        if self.frames is not None:
            self._scratch_video = self.video_tex = ctx.texture(self.view_size, 3)
        for tex in (self._scratch, self._scratch_video):
            if tex is not None:
                register(tex)
        self._video_frame = self._drawn = None

    def _fit_view(self) -> None:
        """Draw the pictures at the size the panel shows them (``view_shown``, set by
        the panel each frame): on llvmpipe a pixel drawn and scaled away is paid for.
        The footage is then kept at that size (decoded again, once)."""
        want = getattr(self, "view_shown", None)
        if want is None or want == self._fitted_for:
            return
        self._fitted_for = want
        size = (max(16, want[0]), max(16, want[1]))
        if self.frames is not None:
            self.frames = VideoFrames(self.source.video, max_width=size[0])
            size = self.frames.size  # even sides: within a pixel or two of the wish
        self.view_size = size
        self.picture.release()
        self.picture = Picture(
            self.source, size=self.view_size, ctx=self.wnd.ctx, samples=VIEW_MSAA
        )
        if self.solved is not None and self.solved.result is not None:
            self.picture.show_result(self.solved.result)
        self._make_textures()

    # --- output ------------------------------------------------------------------------
    def screenshot(self) -> np.ndarray:
        """The window's last drawn frame, ``(height, width, 3)`` uint8 RGB, row 0 at top."""
        fbo = self.wnd.fbo
        w, h = fbo.size
        data = fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def close(self) -> None:
        from imgui_bundle import imgui, implot

        self.worker.close()
        self.view_cache.release()
        self.footage_cache.release()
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
