"""Whether a lab trial is a straight walk: its walking direction over time.

A single sagittal plane only means something for a walk that keeps its direction. The
heading is the direction of the hip's horizontal path over about a stride's length (so
the body's sway within a stride cancels, and standing still adds nothing); on a
treadmill it is the way the two feet point (heel to toe, summed, so their toe-out
cancels).
"""

from __future__ import annotations

from collections import deque

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..core.errors import BadInput
from ..core.skeleton import SIDES

#: The length of path a heading is measured over, m: about a stride.
CHORD_M = 1.0


def walking_heading_rad(
    points3: dict[str, np.ndarray], up_v: np.ndarray, *, fps: float
) -> np.ndarray:
    """The horizontal walking direction of each frame, ``(n_frames,)`` rad, unwrapped.

    The hip's path, averaged over a second (so the sway within a stride cancels), cut
    where it has moved half of :data:`CHORD_M` from the last cut; each frame takes the
    direction of the chord over two cuts centred nearest it. On a trial whose hip never
    gets a chord away from its start (a treadmill), the direction the feet point.

    Parameters
    ----------
    points3 : dict name -> (n_frames, 3) float, m
        Needs ``hip`` and ``heel_l, toe_l, heel_r, toe_r``.
    up_v : (3,) float
        The lab's vertical.
    """
    up_v = np.asarray(up_v, float)

    def horizontal(v):
        return v - np.outer(v @ up_v, up_v)

    window = max(3, round(fps))
    path = uniform_filter1d(horizontal(points3["hip"]), window, 0, mode="nearest")
    # frames where the path has gone half a chord from the one before
    anchors = [0]
    for k in range(1, len(path)):
        if np.linalg.norm(path[k] - path[anchors[-1]]) >= CHORD_M / 2:
            anchors.append(k)
    if len(anchors) >= 3:
        chords = path[anchors[2:]] - path[anchors[:-2]]
        # each frame takes the chord centred nearest to it
        centre = np.asarray(anchors[1:-1])
        pick = np.clip(np.searchsorted(centre, np.arange(len(path))), 0, len(centre) - 1)
        before = np.clip(pick - 1, 0, len(centre) - 1)
        nearer = np.abs(centre[before] - np.arange(len(path))) < np.abs(
            centre[pick] - np.arange(len(path))
        )
        direction = chords[np.where(nearer, before, pick)]
    else:
        feet = sum(horizontal(points3[f"toe_{s}"] - points3[f"heel_{s}"]) for s in SIDES)
        direction = uniform_filter1d(feet, window, 0, mode="nearest")
    a = np.cross(up_v, np.eye(3)[int(np.argmin(np.abs(up_v)))])
    a /= np.linalg.norm(a)
    b = np.cross(up_v, a)
    return np.unwrap(np.arctan2(direction @ b, direction @ a))


def longest_band(values: np.ndarray, width: float) -> tuple[int, int]:
    """The longest run ``[a, b)`` of ``values`` whose range stays within ``width``."""
    lo, hi = deque(), deque()  # indices of the window's running min / max
    best, a = (0, 1), 0
    for j, v in enumerate(values):
        while lo and values[lo[-1]] >= v:
            lo.pop()
        while hi and values[hi[-1]] <= v:
            hi.pop()
        lo.append(j)
        hi.append(j)
        while values[hi[0]] - values[lo[0]] > width:
            a += 1
            while lo[0] < a:
                lo.popleft()
            while hi[0] < a:
                hi.popleft()
        if j + 1 - a > best[1] - best[0]:
            best = (a, j + 1)
    return best


def straight_frames(
    points3: dict[str, np.ndarray],
    up_v: np.ndarray,
    *,
    fps: float,
    max_turn_deg: float,
    cut: bool,
    where: str,
) -> tuple[slice, dict]:
    """The frames of a straight walk: all of them, or with ``cut`` the longest part whose
    heading stays within ``max_turn_deg``; a trial that turns more is refused.

    Returns the frames kept and the report's ``heading`` entry (the turn over the trial
    and over the part kept, degrees; the frames kept).
    """
    heading = np.degrees(walking_heading_rad(points3, up_v, fps=fps))
    turn = float(np.ptp(heading))
    a, b = (0, len(heading)) if turn <= max_turn_deg else longest_band(heading, max_turn_deg)
    if turn > max_turn_deg and not cut:
        off = np.flatnonzero(np.abs(heading - heading[0]) > max_turn_deg)
        raise BadInput(
            f"{where}: not a straight walk: its direction turns {turn:.0f} degrees in all, "
            f"leaving {max_turn_deg:.0f} degrees of its start at frame {int(off[0])} of "
            f"{len(heading)} (--straight-part keeps its longest straight part, frames "
            f"{a}-{b - 1})"
        )
    if b - a < max(3, round(fps)):
        raise BadInput(
            f"{where}: no straight part of a second or more (its longest: frames {a}-{b - 1})"
        )
    report = {
        "trial_turn_deg": turn,
        "kept_turn_deg": float(np.ptp(heading[a:b])),
        "kept_frames": [a, b - 1],
        "max_turn_deg": max_turn_deg,
    }
    return slice(a, b), report
