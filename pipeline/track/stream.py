"""Decode a video and detect the markers of each frame, in worker threads.

Conversion to RGB and detection (PyAV, OpenCV and the compiled kernels release the
GIL) run in two threads while frames are decoded; results are handed on in frame
order, a bounded number in flight. Colour detection reads 4:2:0 frames' RGB only
where it looks (:mod:`.yuv`); a frame of another kind, or one with ArUco tags to
find, is converted whole.
"""

from __future__ import annotations

import os
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..formats.video import iter_decoded
from . import yuv
from .aruco import detect_tags, make_detector
from .config import TrackConfig
from .detect import (
    ColourModel,
    candidate_bits,
    candidate_factor,
    detect_markers,
    detect_markers_yuv,
)

#: frames decoded ahead of the oldest one still being detected
IN_FLIGHT = 8
#: the first frames with the figure in view (:class:`_Pilot`), searched at full
#: resolution: their discs' size sets the reduction of the candidate search for the
#: others (:func:`.detect.candidate_factor`); looked for among the first PILOT_MAX
PILOT_FRAMES = 5
PILOT_MAX = 60


class _Pilot:
    """The first :data:`PILOT_FRAMES` frames (among the first :data:`PILOT_MAX`) that
    show a blob of every colour and half the discs, searched at full resolution: the
    largest blobs of each colour, as many as it has discs, are the discs whose core
    areas decide the reduction. The frames it looked at are kept (decoded) for the
    detection proper, at the reduction decided."""

    def __init__(self, models: list[ColourModel], discs_per_colour: dict[str, int], min_area):
        self.models, self.per_colour, self.min_area = models, discs_per_colour, min_area
        self.usable: list[list] = []
        self.held: list = []  # (t, frame) of the frames looked at

    def add(self, t: float, frame) -> int | None:
        """Look at one more frame; the reduction once it is decided, else None."""
        self.held.append((t, frame))
        rgb = frame.to_ndarray(format="rgb24")
        colours = detect_markers(rgb, self.models, min_area=self.min_area, factor=1)
        areas, shown = [], 0
        for name, blobs in colours.items():
            largest = np.sort(blobs[:, 2])[::-1][: self.per_colour.get(name, 0)]
            areas.extend(largest.tolist())
            shown += len(largest) > 0
        if shown == len(colours) and len(areas) >= sum(self.per_colour.values()) / 2:
            self.usable.append(areas)
        if len(self.usable) < PILOT_FRAMES and len(self.held) < PILOT_MAX:
            return None
        return self.factor()

    def factor(self) -> int:
        """The reduction from the frames looked at so far."""
        return candidate_factor([a for f in self.usable[:PILOT_FRAMES] for a in f])

    def release(self) -> list:
        """The frames looked at, ``(t, frame)`` in order, handed on (and let go)."""
        held, self.held = self.held, []
        return held


class _FrameDetector:
    """One frame's colour blobs and tags, called from the detection threads: from the
    4:2:0 planes through the conversion tables once they are built and the frame is of
    the first one's kind (``first``: its ``frame``, ``tabs``, the reduction
    ``factor``), else from the frame converted whole (tags need that too)."""

    def __init__(self, config: TrackConfig, models, names_by_id: dict, first: dict):
        self.config, self.models, self.names_by_id, self.first = config, models, names_by_id, first
        self.local = threading.local()  # per detection thread: ArUco detector, RGB scratch

    def __call__(self, frame) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        config, models, local, first = self.config, self.models, self.local, self.first
        tags = {}
        tabs = first.get("tabs")  # None until built (in the background), or unfit
        factor = first["factor"]
        if self.names_by_id or tabs is None or not yuv.same_kind(frame, first["frame"]):
            rgb = frame.to_ndarray(format="rgb24")
            if self.names_by_id:
                if not hasattr(local, "aruco"):
                    local.aruco = make_detector(config.aruco_dictionary)
                tags = detect_tags(rgb, local.aruco, self.names_by_id)
            colours = (
                detect_markers(rgb, models, min_area=config.min_area_px, factor=factor)
                if models
                else {}
            )
            return colours, tags
        if getattr(local, "reader", None) is None or local.reader.factor != factor:
            shape = (frame.height, frame.width)
            local.reader = yuv.RgbReader(shape, tabs, factor, len(models))
        colours = (
            detect_markers_yuv(local.reader, frame, models, min_area=config.min_area_px)
            if models
            else {}
        )
        return colours, tags


def detect_video(
    video: str | os.PathLike,
    config: TrackConfig,
    models: list[ColourModel],
    on_frame: Callable[[float, tuple[dict[str, np.ndarray], dict[str, np.ndarray]]], None],
    *,
    discs_per_colour: dict[str, int] | None = None,
) -> None:
    """Detect in every frame of ``video``; ``on_frame(t, (colours, tags))`` in frame order.

    ``colours``: colour name -> ``(k, 5)`` blobs (:func:`.detect.detect_markers`);
    ``tags``: marker name -> ``(3,)`` u, v, area of its ArUco tag (:func:`.aruco.detect_tags`).
    ``discs_per_colour``: model name -> how many discs share its colour (default one).
    """
    names_by_id = {tag: name for name, tag in config.aruco_ids.items()}
    # the first frame's kind, conversion tables and the reduction (tags alone: none)
    first: dict = {} if models else {"factor": 1}
    pilot = _Pilot(models, discs_per_colour or {m.name: 1 for m in models}, config.min_area_px)
    detect = _FrameDetector(config, models, names_by_id, first)

    pending: deque = deque()
    builder = None
    try:
        with ThreadPoolExecutor(max_workers=2) as pool:

            def submit(t, frame) -> None:
                pending.append((t, pool.submit(detect, frame)))
                while len(pending) > IN_FLIGHT or (pending and pending[0][1].done()):
                    t_done, fut = pending.popleft()
                    on_frame(t_done, fut.result())

            for t, frame in iter_decoded(video):
                if "frame" not in first:
                    first["frame"] = frame
                    if not names_by_id:
                        # built while the first frames are converted whole (awaited
                        # at the end, should a short video end first)
                        args = (frame, models, first)
                        builder = threading.Thread(target=_tables, args=args, daemon=True)
                        builder.start()
                if "factor" in first:
                    submit(t, frame)
                    continue
                decided = pilot.add(t, frame)
                if decided is not None:
                    first["factor"] = decided
                    for held in pilot.release():
                        submit(*held)
            if "factor" not in first:  # a video shorter than the pilot
                first["factor"] = pilot.factor()
                for held in pilot.release():
                    submit(*held)
            while pending:
                t_done, fut = pending.popleft()
                on_frame(t_done, fut.result())
    finally:
        # native code still running in the build at interpreter exit aborts the process
        if builder is not None:
            builder.join()


def _tables(frame, models: list[ColourModel], into: dict) -> None:
    """``into["tabs"]``: the RGB and candidate tables of ``frame``'s kind and
    ``models``, if they fit it."""
    if not models or len(models) > 8:
        return
    key = tuple((m.hue, m.hue_tol, m.sat_min, m.val_min) for m in models)
    into["tabs"] = yuv.checked_tables(frame, key, lambda rgb: candidate_bits(rgb, models))
