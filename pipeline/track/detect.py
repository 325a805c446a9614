"""Coloured disc markers: soft colour membership, blobs, sub-pixel centres.

Per colour a soft membership map in HSV (hue closeness x saturation and value ramps)
is thresholded into connected components; each blob's centre is the membership-weighted
centroid over a window around it, with the threshold subtracted so that the faint
rim (blur, compression) weighs little and background noise nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

CANDIDATE_FACTOR = 3  # candidates are found on a 1/3-resolution image


@dataclass(frozen=True)
class ColourModel:
    """Membership of a marker colour in OpenCV HSV (H in 0..180, S and V in 0..255)."""

    name: str
    hue: float
    hue_tol: float = 12.0
    sat_min: float = 130.0
    val_min: float = 60.0

    @classmethod
    def from_rgb(cls, name: str, rgb, **kw) -> ColourModel:
        hsv = cv2.cvtColor(np.uint8([[list(rgb)]]), cv2.COLOR_RGB2HSV)[0, 0]
        return cls(name=name, hue=float(hsv[0]), **kw)


def membership(hsv: np.ndarray, model: ColourModel) -> np.ndarray:
    """Soft membership ``(h, w)`` float32 in [0, 1] of pixels to ``model``."""
    h = hsv[..., 0].astype(np.float32)
    dh = np.abs(h - model.hue)
    dh = np.minimum(dh, 180.0 - dh)
    hue = np.clip(1.25 - dh / model.hue_tol, 0.0, 1.0)
    # markers are vivid: full weight from sat_min + 70 up, none below sat_min
    sat = np.clip((hsv[..., 1].astype(np.float32) - model.sat_min) / 70.0, 0.0, 1.0)
    val = np.clip((hsv[..., 2].astype(np.float32) - model.val_min) / 60.0, 0.0, 1.0)
    return hue * sat * val


def _candidate_mask(hsv: np.ndarray, model: ColourModel) -> np.ndarray:
    """The vivid core of ``model``'s discs, uint8 0/255 (``cv2.inRange``)."""
    lo_h, hi_h = model.hue - model.hue_tol, model.hue + model.hue_tol
    lo = (model.sat_min + 35, model.val_min + 30)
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
) -> dict[str, np.ndarray]:
    """Discs of every colour in one frame.

    Candidate pixels come from a fast hue/saturation/value band (``cv2.inRange``);
    the soft membership is computed only in a window around each candidate blob.

    Returns
    -------
    dict colour name -> (k, 4) float: ``u, v`` (px, pixel centres at integers), area
    (px) and the peak membership of each blob.
    """
    f = CANDIDATE_FACTOR
    small = cv2.resize(frame_rgb, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_LINEAR)
    hsv_small = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
    h_full, w_full = frame_rgb.shape[:2]
    out = {}
    for model in models:
        cand = _candidate_mask(hsv_small, model)
        n, _, stats, _ = cv2.connectedComponentsWithStats(cand, connectivity=8)
        found = []
        for k in range(1, n):
            x, y, bw, bh, area = stats[k]
            if not 1 <= area <= max_area // (f * f):
                continue
            # the blob's window at full resolution, with a margin for the rim
            pad = 3 + f * max(bw, bh) // 4
            x0, y0 = max(0, f * x - pad), max(0, f * y - pad)
            x1, y1 = min(w_full, f * (x + bw) + pad), min(h_full, f * (y + bh) + pad)
            hsv = cv2.cvtColor(frame_rgb[y0:y1, x0:x1], cv2.COLOR_RGB2HSV)
            m = membership(hsv, model)
            inside = m > threshold
            if m.max() < 0.6 or inside.sum() < min_area:
                continue
            # keep the connected part of the window that holds this blob's core
            n_sub, sub = cv2.connectedComponents(inside.astype(np.uint8), connectivity=8)
            if n_sub > 2:
                core = sub[
                    min(max(f * y + f * bh // 2 - y0, 0), sub.shape[0] - 1),
                    min(max(f * x + f * bw // 2 - x0, 0), sub.shape[1] - 1),
                ]
                if core == 0:
                    core = np.bincount(sub.ravel())[1:].argmax() + 1
                keep = cv2.dilate((sub == core).astype(np.uint8), np.ones((3, 3), np.uint8))
                m = m * keep
            win = np.clip(m - floor, 0.0, None)
            mom = cv2.moments(win)  # the weighted centroid, in C
            if not mom["m00"] > 0:
                continue
            found.append(
                (
                    x0 + mom["m10"] / mom["m00"],
                    y0 + mom["m01"] / mom["m00"],
                    float(inside.sum()),
                    float(m.max()),
                )
            )
        out[model.name] = np.asarray(found, dtype=float).reshape(-1, 4)
    return out
