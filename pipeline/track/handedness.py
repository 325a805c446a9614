"""The foot triangle's handedness in the image: from the walking direction (the feet's
velocities relative to the hip), per frame from a foot's labels, and a first pass's
heel-for-toe legs turned back."""

from __future__ import annotations

import numpy as np

SKEW_SHARE = 0.2  # the feet's velocities skewed by this share of their cubed size or more
STANCE_SHARE = 0.55  # of the feet's velocities relative to the hip: the stance's backwards
STANCE_MIN_PX = 0.3  # px per frame: the least backwards median that tells a direction


def walking_handedness(labelled: dict[str, np.ndarray]) -> int:
    """The foot triangle's handedness (:class:`.structure.StructureModel`) the walking
    direction gives, 0 when it is unclear.

    Relative to the hip, a standing foot moves backwards (overground the body passes
    it, on a treadmill the belt carries it) for most of a stride, and a swinging one
    forward, fast, for the rest; so the median of the feet's horizontal velocities
    relative to the hip points against the walking direction. The median holds
    against the first pass's wrong labels, whose jumps weigh no more than any sample.
    Without the hip, the feet's velocities are skewed towards the walking direction
    (the swing's fast samples), a weaker cue."""
    du = [
        np.diff(labelled[f"{p}_{s}"][:, 0])
        for p in ("ankle", "heel", "toe")
        for s in ("l", "r")
        if f"{p}_{s}" in labelled
    ]
    if not du:
        return 0
    du = np.stack(du)
    if "hip" in labelled:
        rel = du - np.diff(labelled["hip"][:, 0])[None]
        rel = rel[np.isfinite(rel)]
        if len(rel) >= 10:
            med = float(np.median(rel))
            backwards = np.mean(np.sign(rel) == np.sign(med))
            if abs(med) < STANCE_MIN_PX or backwards < STANCE_SHARE:
                return 0
            return 1 if med > 0 else -1  # feet carried towards +u: walking to -u, +1
    du = du[np.isfinite(du)]
    if len(du) < 10:
        return 0
    third = float(np.mean(du**3))
    scale = float(np.mean(np.abs(du) ** 3))
    if scale <= 0 or abs(third) < SKEW_SHARE * scale:
        return 0
    return -1 if third > 0 else 1  # towards +u: -1


def foot_votes(labelled: dict[str, np.ndarray], side: str) -> np.ndarray:
    """The handedness of each frame's labelled foot triangle on ``side``: ``(k,)`` of
    ±1 (frames with all three markers; empty without them)."""
    names = (f"heel_{side}", f"toe_{side}", f"ankle_{side}")
    if not set(names) <= set(labelled):
        return np.zeros(0)
    h, t, k = (labelled[n] for n in names)
    ht, hk = t - h, k - h
    votes = np.sign(ht[:, 0] * hk[:, 1] - ht[:, 1] * hk[:, 0])
    return votes[np.isfinite(votes)]


def swapped_feet(labelled: dict[str, np.ndarray], hand: int) -> dict[str, np.ndarray]:
    """``labelled`` with heel and toe exchanged on a leg whose labels mostly have the
    other handedness than ``hand`` (a first pass that took the toe for the heel
    throughout would teach the second its lengths)."""
    out = dict(labelled)
    if not hand:
        return out
    for s in ("l", "r"):
        votes = foot_votes(labelled, s)
        if len(votes) and np.mean(votes) * hand < -0.5:
            out[f"heel_{s}"], out[f"toe_{s}"] = labelled[f"toe_{s}"], labelled[f"heel_{s}"]
    return out
