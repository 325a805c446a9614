"""What the studio shows of one frame: the source footage (tracked overlay on) beside the
render of the edited motion, the captured one as a ghost, and the HUD."""

from __future__ import annotations

import numpy as np

from pipeline.core.motion import Motion
from pipeline.edge.edit import source_times
from pipeline.render import ClipScene, HudLines, Renderer, RenderOptions, draw_hud

from .source import Source, VideoFrames, source_frame


def render_size(source: Source, frames: VideoFrames | None, default=(1280, 720)):
    """The render panel's ``(width, height)``: the kept video frames' size (pixel for
    pixel with the footage), or ``default`` without footage."""
    return frames.size if frames is not None else default


class Picture:
    """The render panel of a source: draws frame ``k`` of the edited motion at the time
    that shows captured frame ``k`` (a re-timed edit plays faster), the capture as a
    ghost at its own frame ``k``.

    Parameters
    ----------
    size : (width, height) px
    ctx : moderngl.Context, optional
        A window's context (default: the headless EGL one).
    """

    def __init__(self, source: Source, *, size, ctx=None, samples: int = 4) -> None:
        self.source = source
        self.width, self.height = size
        options = RenderOptions(width=self.width, height=self.height, samples=samples, hud=True)
        self.options = options.facing(source.motion)
        self.renderer = Renderer(self.width, self.height, samples=samples, ctx=ctx)
        self.scene: ClipScene | None = None
        self.show(source.motion)

    def show(self, edited: Motion, *, task: str = "edit") -> None:
        """Draw ``edited`` from now on: the captured motion, or an edit's result (frame
        for frame with the capture); a synthesis task's motion on its own frames (a
        ``synth`` with the capture as its ghost at the same times, ``stairs`` alone)."""
        captured = self.source.motion
        if task != "edit":
            ghost = captured if task == "synth" else None
            self.scene = ClipScene(edited, options=self.options, ghost=ghost, time_s=edited.time_s)
            return
        self.scene = ClipScene(
            edited,
            options=self.options,
            ghost=captured,
            time_s=source_times(edited, captured),
            ghost_time_s=captured.time_s,
        )

    def show_result(self, result) -> None:
        """Draw a solved result (an ``EditResult`` or a :class:`studio.tasks.TaskResult`)."""
        self.show(result.motion, task=getattr(result, "task", "edit"))

    @property
    def n_frames(self) -> int:
        """Frames of the motion shown (the capture's for an edit, a task's own)."""
        return len(self.scene)

    def draw(self, k: int, *, ghost: bool = True) -> None:
        """Frame ``k`` into the renderer (read it with :meth:`image` or copy it out)."""
        self.scene.draw(self.renderer, int(np.clip(k, 0, len(self.scene) - 1)), ghost=ghost)

    def hud(self, k: int) -> HudLines:
        return self.scene.hud[int(np.clip(k, 0, len(self.scene) - 1))]

    def image(self, k: int, *, ghost: bool = True, hud: bool = True) -> np.ndarray:
        """Frame ``k`` drawn and read: ``(height, width, 3)`` uint8 RGB."""
        self.draw(k, ghost=ghost)
        image = self.renderer.read()
        return draw_hud(image, self.hud(k)) if hud else image

    def release(self) -> None:
        self.renderer.release()


def compose(
    source: Source,
    frames: VideoFrames | None,
    picture: Picture,
    k: int,
    *,
    ghost: bool = True,
    hud: bool = True,
) -> np.ndarray:
    """Frame ``k`` as the studio shows it: the footage with the tracked overlay | the
    render, side by side at one height (the render alone without footage).

    Returns ``(height, width, 3)`` uint8 RGB.
    """
    right = picture.image(k, ghost=ghost, hud=hud)
    left = source_frame(source, frames, k) if frames is not None else None
    if left is None:
        return right
    if left.shape[0] != right.shape[0]:
        import cv2

        w = round(left.shape[1] * right.shape[0] / left.shape[0])
        left = cv2.resize(left, (w, right.shape[0]), interpolation=cv2.INTER_AREA)
    return np.concatenate([left, right], axis=1)
