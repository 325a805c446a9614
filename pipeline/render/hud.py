"""The heads-up display: a few lines of text over a translucent panel, drawn on the frame."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class HudLines:
    """The text of one frame's HUD, top to bottom."""

    lines: tuple[str, ...]


def draw_hud(image: np.ndarray, hud: HudLines, *, opacity: float = 0.55) -> np.ndarray:
    """``image`` with ``hud`` in its top-left corner; a new ``(h, w, 3)`` uint8 RGB array.

    The text scales with the frame height (readable from 144 to 2160 rows).
    """
    out = np.array(image, dtype=np.uint8, copy=True)
    h = out.shape[0]
    scale = max(0.3, 0.6 * h / 720)
    thick = max(1, round(1.5 * h / 720))
    font = cv2.FONT_HERSHEY_SIMPLEX
    sizes = [cv2.getTextSize(t, font, scale, thick)[0] for t in hud.lines]
    if not sizes:
        return out
    pad = max(4, round(10 * h / 720))
    line_h = max(s[1] for s in sizes) + pad
    box_w = min(out.shape[1], max(s[0] for s in sizes) + 2 * pad)
    box_h = min(h, line_h * len(sizes) + pad)
    # darkened panel behind the text
    panel = out[pad : pad + box_h, pad : pad + box_w]
    panel[:] = (panel * (1 - opacity) + 20 * opacity).astype(np.uint8)
    for k, text in enumerate(hud.lines):
        org = (2 * pad, pad + (k + 1) * line_h)
        cv2.putText(out, text, org, font, scale, (240, 240, 235), thick, cv2.LINE_AA)
    return out
