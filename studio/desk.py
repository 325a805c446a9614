"""What the studio window hands to the rest of the desktop: the system clipboard (through
pyglet) and exports run as commands of their own (:class:`Export`)."""

from __future__ import annotations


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
