"""Blobs that are no marker disc: fixed objects and blobs off the clip's own colours.

A blob at the same place (within :data:`STILL_PX`) before and after, over longer than
a stance, is a fixed object (a poster, a plant); a blob whose hue is far from every
marker's own rendering of the group's colour in the clip is a shirt stripe or a skin
tone, not a disc.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

STILL_PX = 1.0  # a blob that stays within this ...
STILL_OFFSETS_S = (0.4, 0.8)  # ... this long before and after is a fixed object
HUE_SPREAD_MIN = 8.0  # hue units (OpenCV) a disc may stray from its group's usual hue


def still_blobs(blobs: np.ndarray, *, fps: float) -> np.ndarray:
    """``(n, K)`` bool: blobs with a blob at the same place (within ``STILL_PX``) at
    every available offset of ``STILL_OFFSETS_S``, one before and one after at least
    (still over 0.8 s or more: longer than a stance)."""
    n = len(blobs)
    hits = np.zeros(blobs.shape[:2], np.int64)
    tried = np.zeros(n, np.int64)
    sides = np.zeros((n, 2), bool)
    for off_s in STILL_OFFSETS_S:
        off = max(1, round(off_s * fps))
        for j, o in enumerate((-off, off)):
            t = np.arange(n)
            ok = (t + o >= 0) & (t + o < n)
            if not ok.any():
                continue
            other = blobs[np.clip(t + o, 0, n - 1)]
            d = np.linalg.norm(blobs[:, :, None, :2] - other[:, None, :, :2], axis=-1)
            near = np.nanmin(np.where(np.isnan(d), np.inf, d), axis=2) <= STILL_PX
            hits += near & ok[:, None]
            tried += ok
            sides[:, j] |= ok
    both = sides.all(axis=1)
    return (hits == tried[:, None]) & both[:, None] & np.isfinite(blobs[..., 0])


def at_places(blobs: np.ndarray, places: np.ndarray) -> np.ndarray:
    """``(n, K)`` bool: blobs within ``STILL_PX`` of any of ``places`` ``(p, 2)`` px."""
    if not len(places):
        return np.zeros(blobs.shape[:2], bool)
    flat = blobs[..., :2].reshape(-1, 2)
    seen = np.isfinite(flat[:, 0])
    near = np.zeros(len(flat), bool)
    d, _ = cKDTree(places).query(flat[seen], distance_upper_bound=STILL_PX * (1 + 1e-9))
    near[seen] = np.isfinite(d)
    return near.reshape(blobs.shape[:2])


def hue_apart(a, b) -> np.ndarray:
    """How far apart hues ``a`` and ``b`` are around the colour circle, OpenCV units
    (0..90; hue runs 0..180)."""
    turn = np.radians(2.0 * (np.asarray(a) - np.asarray(b)))
    return np.degrees(np.abs(np.angle(np.exp(1j * turn)))) / 2.0


def off_colour(blobs: np.ndarray, labelled: np.ndarray) -> np.ndarray:
    """``(n, K)`` bool: blobs whose hue (column 4) is far from the clip's own rendering
    of every marker of the group: per marker, the median over its labelled discs
    ``(n, m, c)`` (a disc on dark trousers renders another hue than one on a white
    shoe), with a tolerance from their spread."""
    if blobs.shape[-1] < 5 or not np.isfinite(labelled[..., 4]).any():
        return np.zeros(blobs.shape[:2], bool)
    near_any = np.zeros(blobs.shape[:2], bool)
    for m in range(labelled.shape[1]):
        hue = labelled[:, m, 4]
        hue = hue[np.isfinite(hue)]
        if not len(hue):
            continue
        ref = np.radians(2.0 * hue)
        centre = np.degrees(np.arctan2(np.median(np.sin(ref)), np.median(np.cos(ref)))) / 2.0
        mad = 1.4826 * np.median(hue_apart(hue, centre))
        near_any |= hue_apart(blobs[..., 4], centre) <= max(HUE_SPREAD_MIN, 4.0 * mad)
    return np.isfinite(blobs[..., 4]) & ~near_any
