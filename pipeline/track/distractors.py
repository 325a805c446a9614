"""Blobs that are no marker disc: fixed objects and blobs off the clip's own colours.

A blob at the same place (within :data:`STILL_PX`) before and after, over longer than
a stance, whenever anything is there, is a fixed object (a poster, a plant); a blob whose hue is far from every
marker's own rendering of the group's colour in the clip is a shirt stripe or a skin
tone, not a disc.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

STILL_PX = 1.0  # a blob that stays within this ...
STILL_OFFSETS_S = (0.4, 0.8)  # ... this long before and after is a fixed object
STILL_STEP_S = 1.0 / 30.0  # the offsets looked at, one frame in this
STILL_SHARE = 0.9  # of the offsets where anything is near, at least this share within
REACH_PX = 4.0  # how far a blob counts as the same thing moved (or its radius if more)
FIXED_SHARE = 0.5  # a fixed object's place: most blobs there are still
HUE_SPREAD_MIN = 8.0  # hue units (OpenCV) a disc may stray from its group's usual hue


def still_blobs(blobs: np.ndarray, *, fps: float) -> np.ndarray:
    """``(n, K)`` bool: blobs that stay put over ``STILL_OFFSETS_S[-1]`` before and
    after (longer than a stance).

    At every offset up to that span (one frame in :data:`STILL_STEP_S`) the nearest
    blob within a disc's reach (:data:`REACH_PX`, or the blob's own radius) is looked
    for: a fixed object is there, within ``STILL_PX``, at :data:`STILL_SHARE` of the
    offsets where anything is (it may be hidden, or passed, for a moment), and on both
    sides over ``STILL_OFFSETS_S[0]`` at least. A disc on a body that barely moves (a
    treadmill walker's hip, filmed small) strays past ``STILL_PX`` at the others.
    """
    step = max(1, round(STILL_STEP_S * fps))
    far = max(1, round(STILL_OFFSETS_S[-1] * fps))
    near_span = max(1, round(STILL_OFFSETS_S[0] * fps))
    radius = np.sqrt(np.nan_to_num(blobs[..., 2], nan=0.0) / np.pi) if blobs.shape[-1] > 2 else 0
    reach = np.ascontiguousarray(np.broadcast_to(np.maximum(REACH_PX, radius), blobs.shape[:2]))
    uv = np.ascontiguousarray(blobs[..., :2], dtype=np.float64)
    present, put, reached = _still_counts(uv, reach, np.arange(step, far + 1, step), STILL_PX)
    both = (reached >= near_span).all(axis=-1)
    share = put >= STILL_SHARE * np.maximum(present, 1)
    return both & share & (present > 0) & np.isfinite(blobs[..., 0])


@njit(cache=True, nogil=True)
def _still_counts(uv, reach, offsets, still_px):
    """Per blob of ``uv`` ``(n, K, 2)`` px and per frame offset in ``offsets`` (each
    looked at before and after): the nearest blob of the other frame, where within
    ``reach`` ``(n, K)`` px counted in ``present`` ``(n, K)``, where also within
    ``still_px`` in ``put`` ``(n, K)``; ``reached`` ``(n, K, 2)``: the farthest offset
    before (0) and after (1) with the blob within ``still_px``, 0 if none."""
    n, k = uv.shape[0], uv.shape[1]
    present = np.zeros((n, k), np.int64)
    put = np.zeros((n, k), np.int64)
    reached = np.zeros((n, k, 2), np.int64)
    for t in range(n):
        for i in range(k):
            u, v = uv[t, i, 0], uv[t, i, 1]
            if np.isnan(u) or np.isnan(v):
                continue
            for o in offsets:
                for side in range(2):
                    other = t - o if side == 0 else t + o
                    if other < 0 or other >= n:
                        continue
                    nearest = np.inf
                    for j in range(k):
                        du = u - uv[other, j, 0]
                        dv = v - uv[other, j, 1]
                        d = np.sqrt(du * du + dv * dv)
                        if d < nearest:  # (NaN, a blob not there, is never nearer)
                            nearest = d
                    if nearest <= reach[t, i]:
                        present[t, i] += 1
                        if nearest <= still_px:
                            put[t, i] += 1
                            reached[t, i, side] = o
    return present, put, reached


def fixed_places(blobs: np.ndarray, still: np.ndarray) -> np.ndarray:
    """The places ``(p, 2)`` px of the ``still`` blobs where most blobs (at least
    :data:`FIXED_SHARE` of those within ``STILL_PX`` in all frames) are still: a fixed
    object is still whenever it is seen; a disc on a body that barely moves is still
    only now and then, at the turns of its small excursions."""
    flat = blobs[..., :2].reshape(-1, 2)
    seen = np.isfinite(flat[:, 0])
    candidates = blobs[still, :2]
    if not len(candidates):
        return candidates
    tree = cKDTree(flat[seen])
    still_seen = still.reshape(-1)[seen]
    keep = np.zeros(len(candidates), bool)
    for i, near in enumerate(tree.query_ball_point(candidates, STILL_PX * (1 + 1e-9))):
        keep[i] = still_seen[near].mean() >= FIXED_SHARE
    return candidates[keep]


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
