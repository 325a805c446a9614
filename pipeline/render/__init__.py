"""Offscreen rendering (moderngl on EGL) and H.264 video in and out (PyAV)."""

from ..formats.video import PngWriter, VideoWriter, iter_frames, probe_video
from .clip import ClipScene, RenderOptions, clip_frames, render_motion
from .compare import render_side_by_side
from .context import RenderingUnavailable, gl_context
from .hud import HudLines, draw_hud
from .renderer import Backdrop, Renderer, capsule_row
from .scene import FigureStyle, figure_rows, marker_rows, shadow_rows
from .view import View, framing_views

__all__ = [
    "Backdrop",
    "ClipScene",
    "FigureStyle",
    "HudLines",
    "PngWriter",
    "RenderOptions",
    "Renderer",
    "RenderingUnavailable",
    "VideoWriter",
    "View",
    "capsule_row",
    "clip_frames",
    "draw_hud",
    "figure_rows",
    "framing_views",
    "gl_context",
    "iter_frames",
    "marker_rows",
    "probe_video",
    "render_motion",
    "render_side_by_side",
    "shadow_rows",
]
