"""What the studio window hands to the rest of the desktop: the system clipboard (through
pyglet) and exports run as commands of their own (:class:`Export`)."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path


def pyglet_window(wnd):
    """moderngl-window's pyglet window under ``wnd`` (None for another backend)."""
    return getattr(wnd, "_window", None)


def copy_to_system(wnd, text: str) -> str:
    """Put ``text`` on the system clipboard (X11: the CLIPBOARD selection, which the
    window then serves, :func:`serve_clipboard`); returns what was done."""
    window = pyglet_window(wnd)
    if window is None or not hasattr(window, "set_clipboard_text"):
        return "copied inside the window only (no system clipboard here)"
    window.set_clipboard_text(text)
    if window.get_clipboard_text() != text:
        return "copied inside the window only (the system clipboard was refused)"
    return "copied the command line to the clipboard"


def serve_clipboard(wnd) -> None:
    """Answer other programs' clipboard requests to the window (X11).

    pyglet's ``dispatch_events`` (what moderngl-window's ``swap_buffers`` calls) takes
    only the window's masked events and its client messages; the selection events
    (never masked) are left to ``pyglet.app.run``'s loop, which the studio does not run.
    Without this, a paste elsewhere waits on the window for ever.
    """
    window = pyglet_window(wnd)
    if window is None or not hasattr(window, "_x_display"):
        return
    from ctypes import byref

    from pyglet.libs.x11 import xlib

    event = xlib.XEvent()
    for kind in (xlib.SelectionRequest, xlib.SelectionClear):
        while xlib.XCheckTypedWindowEvent(window._x_display, window._window, kind, byref(event)):
            window.dispatch_platform_event(event)


def export_command(saved: Path, kind: str, *, ghost: Path | None = None) -> tuple[list, Path]:
    """``(argv, output path)`` of ``rotosynth render`` (``kind`` mp4, with the captured
    motion ``ghost`` when given) or ``rotosynth export`` (bvh, mot) of a saved edit."""
    command = [sys.executable, "-m", "pipeline.app.cli"]
    out = saved.with_suffix(f".{kind}")
    if kind == "mp4":
        command += ["render", str(saved), "-o", str(out), "--hud"]
        if ghost is not None:
            command += ["--ghost", str(ghost)]
    else:
        command += ["export", str(saved), "--to", kind, "-o", str(out)]
    return command, out


class Export:
    """One export running as a command of its own; :meth:`poll` it each frame.

    Its stderr goes to a temporary file (a pipe left unread could fill and stall it).
    """

    def __init__(self, command: list, out: Path) -> None:
        self.command, self.out = command, out
        self._err = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=self._err)
        self.failed = False

    @property
    def started(self) -> str:
        return f"exporting {self.out} (rotosynth {self.command[3]})"

    def poll(self) -> str | None:
        """None while it runs; then ``"exported PATH"``, or (``failed``) the command's
        own one-line refusal (its last ``rotosynth …:`` line on stderr)."""
        code = self._proc.poll()
        if code is None:
            return None
        self._err.seek(0)
        lines = [x for x in self._err.read().decode(errors="replace").splitlines() if x.strip()]
        self._err.close()
        if code == 0:
            return f"exported {self.out}"
        self.failed = True
        said = [x for x in lines if x.startswith("rotosynth ")] or lines
        return said[-1].strip() if said else f"rotosynth {self.command[3]} ended with {code}"

    def wait(self, timeout_s: float) -> str | None:
        """Block until it ends (or ``timeout_s``); then :meth:`poll`."""
        try:
            self._proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None
        return self.poll()


class Desk:
    """The studio window's outputs (a mixin of :class:`studio.window.StudioApp`): the
    clipboard, the save of the shown result and its exports."""

    def copy(self, text: str) -> str:
        """Put ``text`` on the system clipboard and ImGui's; returns what was done."""
        from imgui_bundle import imgui

        imgui.set_clipboard_text(text)
        return copy_to_system(self.wnd, text)

    def save(self, path: str | Path) -> str:
        """Write the shown result as its command's ``-o`` does (``rotosynth edit``,
        ``synth`` or ``stairs``); returns what was done."""
        from pipeline.core.errors import BadInput

        from .scripted import save_result

        if self.solved is None or self.solved.result is None:
            raise BadInput("nothing solved to save yet")
        save_result(self.source, self.solved.result, path)
        return f"saved {path} (+ .json, _report.json, .png)"

    def export(self, saved: str | Path, kind: str) -> str:
        """Start ``rotosynth render`` (mp4) or ``rotosynth export`` of a saved result in
        its own process (polled each frame: :meth:`_poll_exports`); returns what was
        started. An edit's render has the capture as its ghost; a task's has none."""
        task = getattr(self.solved.result, "task", "edit") if self.solved else "edit"
        ghost = self.source.motion_path if task == "edit" else None
        command, out = export_command(Path(saved), kind, ghost=ghost)
        job = Export(command, out)
        self.exports.append(job)
        return job.started

    def _poll_exports(self) -> None:
        """Say each finished export: ``exported PATH`` or the command's refusal."""
        for job in list(self.exports):
            said = job.poll()
            if said is not None:
                self.exports.remove(job)
                self.notice = said
                if job.failed:
                    self.error = said
