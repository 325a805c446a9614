"""A fast disc's streak measured at mid-exposure from its whole extent along its motion.

At a low frame rate the swinging foot's discs move two or more diameters over the
shutter: each shows as a streak, or as a row of faint sub-frame copies, whose middle
is where the disc was at mid-exposure. Detection finds the streak's most vivid part
(often one end copy) and the labels take that, a third of the streak off. Once the
clip is labelled, each such marker's motion is known; its frame is decoded again and
the disc colour's coverage (:mod:`.refine`) followed from the labelled blob along
that motion, down to a share of the blob's own coverage that the gaps between copies
keep (:data:`STREAK_LEVEL`), within a disc's width of the motion line. The streak's
pixels' centre is the marker's position when the streak reaches past the labelled
blob, holds no other marker of the colour, and is as long as the clip's shutter makes
a disc moving that fast (one disc and the shutter's share of the frame's motion, the
share the median of the clip's streaks): a shorter one lost its faint end under the
level, a longer one holds another disc's streak too.
"""

from __future__ import annotations

import os

import numpy as np
from scipy import ndimage

from ..formats.video import iter_decoded

FAST_DISCS = 2.0  # a marker moving this many disc diameters a frame is a streak
STREAK_LEVEL = 0.15  # of the labelled blob's coverage: the streak's pixels
LONGER_DISCS = 0.5  # the streak must reach this many diameters past the blob's core
SHORT_DISCS = 0.5  # a streak this many diameters shorter than the shutter makes it ...
LONG_DISCS = 1.0  # ... or this many longer is not one disc's whole streak
WIDTH_PX = 1.0  # the band about the motion line: the disc's radius and this


def _motion(rows: np.ndarray) -> np.ndarray:
    """Per frame and marker the labelled motion a frame, ``(n, m, 2)`` px (NaN where a
    neighbouring frame is not seen): the central difference of the labels."""
    p = rows[..., :2]
    step = np.full_like(p, np.nan)
    step[1:-1] = 0.5 * (p[2:] - p[:-2])
    return step


def streak_targets(rows: np.ndarray, groups: list[list[int]]) -> dict[int, list[int]]:
    """The frames to measure again and their markers: labelled, in a leg's group, and
    moving at least ``FAST_DISCS`` diameters a frame.

    ``rows``: ``(n, m, c)`` labelled detections (u, v, area, peak, hue);
    ``groups``: the marker columns of each colour group of leg markers."""
    area = rows[..., 2]
    if not np.isfinite(area).any():
        return {}
    disc_px = 2.0 * np.sqrt(np.nanmedian(area) / np.pi)
    speed = np.linalg.norm(_motion(rows), axis=-1)
    cols = [c for g in groups for c in g]
    fast = np.zeros(area.shape, bool)
    fast[:, cols] = np.nan_to_num(speed[:, cols]) >= FAST_DISCS * disc_px
    out: dict[int, list[int]] = {}
    for t, j in zip(*np.nonzero(fast), strict=True):
        out.setdefault(int(t), []).append(int(j))
    return out


def _coverage(rgb: np.ndarray, hue_deg: float) -> np.ndarray:
    """``(h, w, 3)`` uint8 -> ``(h, w)`` the colour's coverage (:func:`.refine._coverage`)."""
    r, g, b = (rgb[..., k].astype(float) for k in range(3))
    c1, c2 = r - 0.5 * (g + b), 0.8660254037844386 * (g - b)
    d1, d2 = np.cos(np.radians(2.0 * hue_deg)), np.sin(np.radians(2.0 * hue_deg))
    return c1 * d1 + c2 * d2 - np.abs(c2 * d1 - c1 * d2)


def measured_streak(
    rgb: np.ndarray, row: np.ndarray, step: np.ndarray, *, hue_deg: float, disc_px: float
) -> np.ndarray | None:
    """The streak's centre ``(2,)`` px through the labelled blob ``row`` (u, v, area,
    ...) moving ``step`` px a frame, or None where it is not a single disc's streak
    longer than the blob: ``(3,)`` its centre u, v and its length along the motion, px."""
    speed = float(np.hypot(*step))
    along = step / speed
    reach = speed + disc_px
    h, w = rgb.shape[:2]
    u0, v0 = float(row[0]), float(row[1])
    x0, x1 = int(max(0, u0 - reach)), int(min(w, u0 + reach + 1))
    y0, y1 = int(max(0, v0 - reach)), int(min(h, v0 + reach + 1))
    if x1 - x0 < 3 or y1 - y0 < 3:
        return None
    cover = _coverage(rgb[y0:y1, x0:x1], hue_deg)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    du, dv = xx - u0, yy - v0
    s = du * along[0] + dv * along[1]  # along the motion from the blob
    q = np.abs(du * along[1] - dv * along[0])  # across it
    band = (q <= 0.5 * disc_px + WIDTH_PX) & (np.abs(s) <= reach)
    near = band & (np.hypot(du, dv) <= 0.5 * disc_px + WIDTH_PX)
    if not near.any():
        return None
    ref = float(cover[near].max())
    if ref <= 0.0:
        return None
    lit = band & (cover > STREAK_LEVEL * ref)
    parts, _ = ndimage.label(lit, structure=np.ones((3, 3), bool))
    seed = parts[near & lit]
    if not seed.size:
        return None
    mine = parts == np.bincount(seed[seed > 0]).argmax() if (seed > 0).any() else None
    if mine is None:
        return None
    extent = float(s[mine].max() - s[mine].min()) + 1.0
    # it reaches past the blob's core (else the blob is its measurement already)
    if extent < 2.0 * np.sqrt(float(row[2]) / np.pi) + LONGER_DISCS * disc_px:
        return None
    return np.array([xx[mine].mean(), yy[mine].mean(), extent])


def remeasure_streaks(
    video: str | os.PathLike, rows: np.ndarray, groups: list[list[int]]
) -> tuple[np.ndarray, int]:
    """``rows`` ``(n, m, c)`` with each fast leg marker's position measured at its
    streak's middle (:func:`measured_streak`); the frames decoded again are only those
    with such a marker (none: nothing decoded). Returns the rows and how many
    positions were measured again."""
    targets = streak_targets(rows, groups)
    if not targets:
        return rows, 0
    out = rows.copy()
    disc_px = 2.0 * np.sqrt(np.nanmedian(rows[..., 2]) / np.pi)
    step = _motion(rows)
    hue = {j: _circular_hue(rows[:, j, 4]) for t in targets for j in targets[t]}
    group_of = {j: g for g in groups for j in g}
    found = []  # (frame, marker, streak)
    last = max(targets)
    for t, (_, frame) in enumerate(iter_decoded(video)):
        if t in targets:
            rgb = frame.to_ndarray(format="rgb24")
            for j in targets[t]:
                got = measured_streak(rgb, rows[t, j], step[t, j], hue_deg=hue[j], disc_px=disc_px)
                if got is not None and not _holds_another(got, rows[t], j, group_of[j], step[t, j]):
                    found.append((t, j, got))
        if t >= last:
            break
    if not found:
        return rows, 0
    speed = np.array([np.hypot(*step[t, j]) for t, j, _ in found])
    extent = np.array([got[2] for _, _, got in found])
    # the clip's shutter, as the share of a frame's motion its streaks span
    shutter = float(np.median((extent - disc_px) / speed))
    off = (extent - (disc_px + shutter * speed)) / disc_px
    whole = (off >= -SHORT_DISCS) & (off <= LONG_DISCS)
    for (t, j, got), ok in zip(found, whole, strict=True):
        if ok:
            out[t, j, :2] = got[:2]
    return out, int(whole.sum())


def _holds_another(streak: np.ndarray, frame_rows: np.ndarray, j: int, group, step) -> bool:
    """Whether another labelled marker of ``j``'s colour lies on the streak (its
    extent along the motion about its centre, within a disc of the line)."""
    along = step / np.hypot(*step)
    for k in group:
        if k == j or not np.isfinite(frame_rows[k, 0]):
            continue
        d = frame_rows[k, :2] - streak[:2]
        s, q = abs(d @ along), abs(d[0] * along[1] - d[1] * along[0])
        radius = np.sqrt(frame_rows[k, 2] / np.pi)
        if s <= 0.5 * streak[2] and q <= radius + WIDTH_PX:
            return True
    return False


def _circular_hue(hue: np.ndarray) -> float:
    """The mean of OpenCV hues (0..180, a circle) ``(n,)``, NaN ignored."""
    ang = np.radians(2.0 * hue[np.isfinite(hue)])
    return float(np.degrees(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) % 360.0) / 2.0
