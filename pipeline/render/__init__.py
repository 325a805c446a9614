"""Offscreen rendering (moderngl on EGL) and H.264 video in and out (PyAV)."""

from .clip import RenderOptions, render_motion
from .context import RenderingUnavailable, gl_context
from .renderer import Backdrop, Renderer, capsule_row
from .scene import FigureStyle, figure_rows, marker_rows, shadow_rows
from .video import VideoWriter, iter_frames, probe_video
from .view import View, framing_views

__all__ = [
    "Backdrop",
    "FigureStyle",
    "RenderOptions",
    "Renderer",
    "RenderingUnavailable",
    "VideoWriter",
    "View",
    "capsule_row",
    "figure_rows",
    "framing_views",
    "gl_context",
    "iter_frames",
    "marker_rows",
    "probe_video",
    "render_motion",
    "shadow_rows",
]
