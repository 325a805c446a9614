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
blob (and half a disc past a still disc), holds no other marker of the colour, and is
as long as the clip's shutter makes a disc moving that fast: one disc and the
shutter's share of the frame's motion, that share the median of the clip's lone
streaks that a shutter can make (at most a whole frame; at least
:data:`MIN_STREAKS` of them, else nothing is changed). A shorter streak lost its faint
end under the level; a longer one holds another disc's streak too. Where the
shutter moves a disc less than its diameter, its copies overlap and detection bridges
them into one core, whose centre is the streak's already: nothing is changed. A
streak that holds one other marker of the colour and is at most two streaks long is
two discs' streaks overlapping: each disc's centre lies half a streak in from its
own end.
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
MIN_STREAKS = 3  # streaks the clip's shutter is measured from, at the least (a median
# of three outvotes one streak measured wrong)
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
    """The streak through the labelled blob ``row`` (u, v, area, ...) moving ``step``
    px a frame, or None where it reaches no farther than the blob: ``(4,)`` its
    pixels' centre u, v (px) and its ends along the motion from the blob (px, the
    rear one first)."""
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
    seed = seed[seed > 0]
    if not seed.size:
        return None
    mine = parts == np.bincount(seed).argmax()
    ends = float(s[mine].min()) - 0.5, float(s[mine].max()) + 0.5
    # it reaches past the blob's core (else the blob is its measurement already) and
    # past a still disc
    core_px = max(2.0 * np.sqrt(float(row[2]) / np.pi), disc_px)
    if ends[1] - ends[0] < core_px + LONGER_DISCS * disc_px:
        return None
    return np.array([xx[mine].mean(), yy[mine].mean(), *ends])


def remeasure_streaks(
    video: str | os.PathLike, rows: np.ndarray, groups: list[list[int]]
) -> tuple[np.ndarray, int]:
    """``rows`` ``(n, m, c)`` with each fast leg marker's position measured at its
    streak's middle (:func:`measured_streak`, :func:`_streak_centres`); the frames
    decoded again are only those with such a marker (none: nothing decoded). Returns
    the rows and how many positions were measured again."""
    targets = streak_targets(rows, groups)
    if not targets:
        return rows, 0
    disc_px = 2.0 * np.sqrt(np.nanmedian(rows[..., 2]) / np.pi)
    step = _motion(rows)
    hue = {j: _circular_hue(rows[:, j, 4]) for t in targets for j in targets[t]}
    group_of = {j: g for g in groups for j in g}
    found = []  # (frame, marker, blob u v, streak, the other markers on it: offsets)
    last = max(targets)
    for t, (_, frame) in enumerate(iter_decoded(video)):
        if t in targets:
            rgb = frame.to_ndarray(format="rgb24")
            for j in targets[t]:
                got = measured_streak(rgb, rows[t, j], step[t, j], hue_deg=hue[j], disc_px=disc_px)
                if got is not None:
                    others = _others_on(got, rows[t], j, group_of[j], step[t, j])
                    found.append((t, j, rows[t, j, :2], got, others))
        if t >= last:
            break
    centres = _streak_centres(found, step, disc_px)
    out = rows.copy()
    for (t, j), centre in centres.items():
        out[t, j, :2] = centre
    return out, len(centres)


def _streak_centres(found: list, step: np.ndarray, disc_px: float) -> dict:
    """``(frame, marker) -> (2,)`` the mid-exposure of each streak found that is one
    disc's whole streak (alone on it and as long as the clip's shutter makes it), or
    two discs' overlapping ones (with one other marker on it: no longer than two
    streaks end to end, each disc's centre half a streak in from its end)."""
    if not found:
        return {}
    speed = np.array([np.hypot(*step[t, j]) for t, j, *_ in found])
    extent = np.array([got[3] - got[2] for *_, got, _ in found])
    alone = np.array([not others for *_, others in found])
    # the clip's shutter, as the share of a frame's motion its streaks span (no more
    # than the whole frame: a longer streak holds several discs)
    share = (extent - disc_px) / speed
    physical = alone & (share > 0.0) & (share <= 1.0)
    if physical.sum() < MIN_STREAKS:
        return {}
    length = disc_px + float(np.median(share[physical])) * speed  # one disc's streak
    off = (extent - length) / disc_px
    # copies less than a disc apart over the shutter overlap, and detection bridges
    # them into one core: its centre is the streak's already
    apart = length - disc_px >= disc_px
    single = alone & (off >= -SHORT_DISCS) & (off <= LONG_DISCS) & (share <= 1.0)
    # two discs' streaks: one's length and at least half a disc more, at most two's
    pair = (off >= SHORT_DISCS) & (off <= length / disc_px + LONG_DISCS)
    centres = {}
    for i, (t, j, at, got, others) in enumerate(found):
        if not apart[i]:
            continue
        if single[i]:
            centres[(t, j)] = got[:2]
        elif len(others) == 1 and pair[i]:
            # the disc ahead of the other along the motion: half a streak in from the
            # front end; the one behind: from the rear end
            s = got[3] - 0.5 * length[i] if others[0] < 0 else got[2] + 0.5 * length[i]
            centres[(t, j)] = at + s * step[t, j] / speed[i]
    return centres


def _others_on(streak: np.ndarray, frame_rows: np.ndarray, j: int, group, step) -> list:
    """The offsets along the motion from ``j``'s blob (px) of the other labelled
    markers of its colour that lie on its streak (between its ends, within a disc
    of its line)."""
    along = step / np.hypot(*step)
    out = []
    for k in group:
        if k == j or not np.isfinite(frame_rows[k, 0]):
            continue
        d = frame_rows[k, :2] - frame_rows[j, :2]
        s, q = float(d @ along), abs(d[0] * along[1] - d[1] * along[0])
        if streak[2] <= s <= streak[3] and q <= np.sqrt(frame_rows[k, 2] / np.pi) + WIDTH_PX:
            out.append(s)
    return out


def _circular_hue(hue: np.ndarray) -> float:
    """The mean of OpenCV hues (0..180, a circle) ``(n,)``, NaN ignored."""
    ang = np.radians(2.0 * hue[np.isfinite(hue)])
    return float(np.degrees(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) % 360.0) / 2.0
