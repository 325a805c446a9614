"""Coloured disc markers: soft colour membership, blobs, sub-pixel centres.

Per colour a fast HSV band on a 1/3-resolution image gives candidate blobs; each is
refined at full resolution (:mod:`.refine`): the disc colour's coverage of each pixel
(its chroma along the disc's hue less its chroma across it), the disc's connected core,
and the centroid weighted by coverage above a floor, so that the faint rim (blur,
compression) weighs little and background noise nothing. One disc seen as two
candidates is reported once. :func:`detect_markers_yuv` does the same on a decoded
4:2:0 frame, reading RGB only where it looks (:mod:`.yuv`), with identical results.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from . import yuv
from .refine import refine_blobs

CANDIDATE_FACTOR = 3  # candidates are found on a 1/3-resolution image at most ...
BLUR_RIM_PX = 1.5  # ... so that a disc's vivid core, this much less than its measured
CORE_SAMPLES = 2  # diameter, holds this many samples of the reduced image across
RIM_PX = 2  # pixels around a disc's core that still weigh in its centre
BRIDGE_PX = 2  # gaps inside one smeared disc (its sub-frame copies) bridged
SATELLITE_AREA = 0.2  # a blob under this share of a larger one's area that touches it is
# part of it


@dataclass(frozen=True)
class ColourModel:
    """Membership of a marker colour in OpenCV HSV (H in 0..180, S and V in 0..255)."""

    name: str
    hue: float
    hue_tol: float = 20.0
    sat_min: float = 90.0
    val_min: float = 50.0

    @classmethod
    def from_rgb(cls, name: str, rgb, **kw) -> ColourModel:
        hsv = cv2.cvtColor(np.uint8([[list(rgb)]]), cv2.COLOR_RGB2HSV)[0, 0]
        return cls(name=name, hue=float(hsv[0]), **kw)


def _candidate_mask(hsv: np.ndarray, model: ColourModel) -> np.ndarray:
    """The vivid core of ``model``'s discs, uint8 0/255 (``cv2.inRange``)."""
    lo_h, hi_h = model.hue - model.hue_tol, model.hue + model.hue_tol
    lo = (model.sat_min + 25, model.val_min + 20)
    if lo_h >= 0 and hi_h <= 180:
        return cv2.inRange(hsv, (lo_h, *lo), (hi_h, 255, 255))
    # a band wrapping around hue 0 / 180
    a = cv2.inRange(hsv, (lo_h % 180, *lo), (180, 255, 255))
    b = cv2.inRange(hsv, (0, *lo), (hi_h % 180, 255, 255))
    return cv2.bitwise_or(a, b)


def detect_markers(
    frame_rgb: np.ndarray,
    models: list[ColourModel],
    *,
    min_area: int = 6,
    max_area: int = 20000,
    threshold: float = 0.35,
    floor: float = 0.2,
    rim_px: int = RIM_PX,
    bridge_px: int = BRIDGE_PX,
    factor: int = CANDIDATE_FACTOR,
) -> dict[str, np.ndarray]:
    """Discs of every colour in one frame.

    Candidate blobs come from a fast hue/saturation/value band (``cv2.inRange``) on an
    image reduced ``factor`` times (:func:`candidate_factor`); each is refined at full
    resolution by :func:`refine_blobs`.

    Returns
    -------
    dict colour name -> (k, 5) float: ``u, v`` (px, pixel centres at integers), core
    area (px), the peak membership and the core's hue (OpenCV units) of each blob.
    """
    f = factor
    frame_rgb = np.ascontiguousarray(frame_rgb)
    small = (
        frame_rgb
        if f == 1
        else cv2.resize(frame_rgb, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_NEAREST)
    )
    hsv_small = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
    masks = [_candidate_mask(hsv_small, model) for model in models]
    windows, owner = _windows(masks, frame_rgb.shape[:2], max_area, f)
    return _refined(
        frame_rgb, windows, owner, models, threshold, floor, min_area, rim_px, bridge_px
    )


def detect_markers_yuv(
    reader: yuv.RgbReader,
    frame,
    models: list[ColourModel],
    *,
    min_area: int = 6,
    max_area: int = 20000,
    threshold: float = 0.35,
    floor: float = 0.2,
    rim_px: int = RIM_PX,
    bridge_px: int = BRIDGE_PX,
) -> dict[str, np.ndarray]:
    """:func:`detect_markers` of a decoded 4:2:0 ``av.VideoFrame`` whose
    ``reader`` was made for ``models`` (:func:`candidate_bits`) and its reduction:
    only the candidates' windows are converted to RGB (:mod:`.yuv`); the same result as
    ``detect_markers(frame.to_ndarray(format="rgb24"), ..., factor=reader.factor)``."""
    planes = yuv.planes(frame)
    windows, owner = _windows(reader.masks(planes), reader.shape, max_area, reader.factor)
    rgb = reader.boxes(planes, windows)
    return _refined(rgb, windows, owner, models, threshold, floor, min_area, rim_px, bridge_px)


def candidate_bits(frame_rgb: np.ndarray, models: list[ColourModel]) -> np.ndarray:
    """``(..., 3)`` uint8 RGB -> ``(...)`` uint8: bit ``j`` set where the pixel lies in
    ``models[j]``'s candidate band (at most 8 models)."""
    hsv = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2HSV)
    bits = np.zeros(frame_rgb.shape[:-1], np.uint8)
    for j, model in enumerate(models):
        bits |= _candidate_mask(hsv, model) & np.uint8(1 << j)
    return bits


def candidate_factor(core_areas_px) -> int:
    """The reduction of the candidate search for discs of these core areas (px, the
    first frames' blobs found at full resolution): at most :data:`CANDIDATE_FACTOR`,
    with a disc's vivid core (its median diameter less :data:`BLUR_RIM_PX`) holding
    :data:`CORE_SAMPLES` samples across (small discs, a far or small figure, are
    sought at full resolution)."""
    areas = np.asarray(core_areas_px, dtype=float)
    if not areas.size:
        return 1
    diameter = 2.0 * np.sqrt(np.median(areas) / np.pi)
    return int(np.clip((diameter - BLUR_RIM_PX) // CORE_SAMPLES, 1, CANDIDATE_FACTOR))


def _windows(masks, shape: tuple[int, int], max_area: int, f: int) -> tuple[np.ndarray, np.ndarray]:
    """Candidate blobs of each colour's mask reduced ``f`` times (``(h / f, w / f)``
    uint8 0/255): their full-resolution windows ``(k, 8)`` int64
    (:data:`.refine.WINDOW_COLUMNS`) and colour indices ``(k,)``."""
    # each candidate box (x, y, w, h) on the small image, as plain integers (a frame
    # has a few), to its window at full resolution with a margin for the rim
    h_full, w_full = shape
    largest = max_area // (f * f)
    rows, owner = [], []
    for j, mask in enumerate(masks):
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for contour in contours:
            x, y, bw, bh = cv2.boundingRect(contour)
            if bw * bh > largest:
                continue
            pad = 3 + f * max(bw, bh) // 4
            y0, y1, x0, x1 = f * y, f * (y + bh), f * x, f * (x + bw)
            window = (
                max(0, y0 - pad),
                min(h_full, y1 + pad),
                max(0, x0 - pad),
                min(w_full, x1 + pad),
            )
            rows.append((*window, y0, y1, x0, x1))
            owner.append(j)
    windows = np.array(rows, dtype=np.int64).reshape(len(rows), 8)
    return windows, np.array(owner, dtype=np.int64)


def _refined(
    frame_rgb, windows, owner, models, threshold, floor, min_area, rim_px, bridge_px
) -> dict[str, np.ndarray]:
    """The refined discs of each colour (see :func:`detect_markers`)."""
    found = np.empty((0, 5))
    if len(windows):
        table = _colour_table(tuple(models))[owner]
        found = refine_blobs(
            frame_rgb, windows, table, threshold, floor, min_area, rim_px, bridge_px
        )
    seen = np.isfinite(found[:, 0])
    found, owner = found[seen], owner[seen]
    return {model.name: _distinct(found[owner == j]) for j, model in enumerate(models)}


@lru_cache(maxsize=16)
def _colour_table(models: tuple[ColourModel, ...]) -> np.ndarray:
    """``(len(models), 4)`` float: each model's hue, hue_tol, sat_min, val_min (the
    colour rows of :func:`.refine.refine_blobs`); one array per set of models."""
    table = np.array([[m.hue, m.hue_tol, m.sat_min, m.val_min] for m in models], dtype=float)
    table.flags.writeable = False
    return table


def _distinct(rows: np.ndarray, *, within_px: float = 1.5) -> np.ndarray:
    """``rows`` less those repeating a larger blob's centre (one disc, two candidates)
    and the satellites of a larger blob: a blob under ``SATELLITE_AREA`` of its area
    that touches it (their centres no farther apart than their radii together: the rim
    or chroma bleed of a large disc, found apart from it in a 4K picture; a disc seen
    that little is no measurement either, ``TrackConfig.min_visible_fraction``)."""
    if len(rows) < 2:
        return rows
    rows = rows[np.argsort(-rows[:, 2])]
    dist = np.hypot(rows[:, None, 0] - rows[None, :, 0], rows[:, None, 1] - rows[None, :, 1])
    radius = np.sqrt(rows[:, 2] / np.pi)
    small = rows[:, None, 2] < SATELLITE_AREA * rows[None, :, 2]
    touching = dist <= radius[:, None] + radius[None, :]
    # part[i][j]: blob i repeats blob j, or is its satellite
    part = ((dist <= within_px) | (small & touching)).tolist()
    keep: list[int] = []
    for i in range(len(rows)):
        if not any(part[i][j] for j in keep):
            keep.append(i)
    return rows[keep]
