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

from ..video import iter_decoded
from . import yuv
from .aruco import detect_tags, make_detector
from .config import TrackConfig
from .detect import (
    CANDIDATE_FACTOR,
    ColourModel,
    candidate_bits,
    detect_markers,
    detect_markers_yuv,
)

#: frames decoded ahead of the oldest one still being detected
IN_FLIGHT = 8


def detect_video(
    video: str | os.PathLike,
    config: TrackConfig,
    models: list[ColourModel],
    on_frame: Callable[[float, tuple[dict[str, np.ndarray], dict[str, np.ndarray]]], None],
) -> None:
    """Detect in every frame of ``video``; ``on_frame(t, (colours, tags))`` in frame order.

    ``colours``: colour name -> ``(k, 5)`` blobs (:func:`.detect.detect_markers`);
    ``tags``: marker name -> ``(3,)`` u, v, area of its ArUco tag (:func:`.aruco.detect_tags`).
    """
    names_by_id = {tag: name for name, tag in config.aruco_ids.items()}
    local = threading.local()  # per detection thread: ArUco detector, RGB scratch
    first = {}  # the first frame's kind and conversion tables

    def detect(frame) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        tags = {}
        tabs = first.get("tabs")  # None until built (in the background), or unfit
        if names_by_id or tabs is None or not yuv.same_kind(frame, first["frame"]):
            rgb = frame.to_ndarray(format="rgb24")
            if names_by_id:
                if not hasattr(local, "aruco"):
                    local.aruco = make_detector(config.aruco_dictionary)
                tags = detect_tags(rgb, local.aruco, names_by_id)
            colours = detect_markers(rgb, models, min_area=config.min_area_px) if models else {}
            return colours, tags
        if not hasattr(local, "reader"):
            shape = (frame.height, frame.width)
            local.reader = yuv.RgbReader(shape, tabs, CANDIDATE_FACTOR, len(models))
        colours = (
            detect_markers_yuv(local.reader, frame, models, min_area=config.min_area_px)
            if models
            else {}
        )
        return colours, tags

    pending: deque = deque()
    builder = None
    try:
        with ThreadPoolExecutor(max_workers=2) as pool:
            for t, frame in iter_decoded(video):
                if not first:
                    first["frame"] = frame
                    if not names_by_id:
                        # built while the first frames are converted whole (awaited
                        # at the end, should a short video end first)
                        args = (frame, models, first)
                        builder = threading.Thread(target=_tables, args=args, daemon=True)
                        builder.start()
                pending.append((t, pool.submit(detect, frame)))
                while len(pending) > IN_FLIGHT or (pending and pending[0][1].done()):
                    t_done, fut = pending.popleft()
                    on_frame(t_done, fut.result())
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
