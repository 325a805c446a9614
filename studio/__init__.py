"""rotosynth studio: scrub, edit and re-solve a captured gait live (window or scripted).

The application level above the stages: a frozen :class:`StudioState` changed only by
:func:`apply`, a :class:`Worker` that re-solves edits off the UI thread, the
:class:`Picture` of a frame (footage | render), and the window (:mod:`studio.window`).
"""

from .picture import Picture, compose
from .scripted import run_scripted, screenshot, solve_state
from .source import Source, VideoFrames, open_source
from .state import EDIT_KEYS, VIEW_KEYS, Settings, StudioState, apply, apply_all, command_line
from .worker import Solved, Worker, solve_edit

__all__ = [
    "EDIT_KEYS",
    "VIEW_KEYS",
    "Picture",
    "Settings",
    "Solved",
    "Source",
    "StudioState",
    "VideoFrames",
    "Worker",
    "apply",
    "apply_all",
    "command_line",
    "compose",
    "open_source",
    "run_scripted",
    "screenshot",
    "solve_edit",
    "solve_state",
]
