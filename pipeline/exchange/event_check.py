"""A published kinematic gait-event detector, as a check on the events the feet give.

Zeni, Richards and Higginson's coordinate-based detector (Gait & Posture 27, 2008:
710-714): a heel strikes when the heel is furthest in front of the pelvis and a toe
leaves when the toe is furthest behind it, the positions taken along the walking
direction. It needs no contact threshold or speed, so its errors differ in kind from
those of :class:`pipeline.core.phases.ContactRule` (on the lab files its strikes come 3–4
frames at 100 Hz before the file's, ``benchmarks/RESULTS.md``). The pelvis here is the
biped's hip (Zeni's sacral marker lies a near-constant distance behind it, which moves
no extremum much).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

from ..core.skeleton import SIDES

#: The least swing of a foot's position relative to the pelvis that counts as a step,
#: as a share of the largest: wobbles of a foot in stance are not events.
MIN_PROMINENCE_SHARE = 0.25


def zeni_events(points: dict[str, np.ndarray], time_s: np.ndarray) -> dict[str, list[float]]:
    """Heel strikes and toe offs per side by Zeni et al.'s rule, s.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        Needs ``hip`` and ``heel_l, toe_l, heel_r, toe_r`` (sagittal plane, walking +x).
    time_s : (n_frames,) float, s

    Returns
    -------
    ``heel_strike_l`` ... ``toe_off_r`` -> times, s (extrema at the clip's ends are not
    events).
    """
    t = np.asarray(time_s, float)
    hip_x = np.asarray(points["hip"], float)[:, 0]
    out: dict[str, list[float]] = {}
    for side in SIDES:
        for kind, part, sign in (("heel_strike", "heel", 1.0), ("toe_off", "toe", -1.0)):
            # the foot point's position ahead of the pelvis: its maxima (heel) / minima (toe)
            ahead = sign * (np.asarray(points[f"{part}_{side}"], float)[:, 0] - hip_x)
            swing = float(np.ptp(ahead)) if ahead.size else 0.0
            peaks, _ = find_peaks(ahead, prominence=MIN_PROMINENCE_SHARE * swing)
            out[f"{kind}_{side}"] = [float(t[k]) for k in peaks]
    return out


def agreement(
    events: dict[str, list[float]], reference: dict[str, list[float]], *, within_s: float
) -> dict:
    """How far ``events`` lie from ``reference``: per reference event the nearest event of
    its kind and side within ``within_s``.

    Returns ``{"matched", "unmatched", "max_abs_ms", "median_abs_ms"}`` (the two
    figures None when nothing matched).
    """
    diffs, unmatched = [], 0
    for kind, times in reference.items():
        ours = np.asarray(events.get(kind, []), float)
        for x in times:
            d = ours - x
            if d.size and np.min(np.abs(d)) <= within_s:
                diffs.append(float(d[np.argmin(np.abs(d))]))
            else:
                unmatched += 1
    absd = np.abs(1000.0 * np.asarray(diffs))
    return {
        "matched": len(diffs),
        "unmatched": unmatched,
        "max_abs_ms": float(absd.max()) if diffs else None,
        "median_abs_ms": float(np.median(absd)) if diffs else None,
    }
