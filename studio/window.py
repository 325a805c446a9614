"""The studio window (moderngl-window + Dear ImGui through imgui-bundle)."""

from __future__ import annotations

import os
import sys


def display_missing() -> str | None:
    """Why no window can open here (None when a display is there)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "neither DISPLAY nor WAYLAND_DISPLAY is set"
    return None
