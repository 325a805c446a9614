"""Far-leg parallax: the far leg's markers brought into the near markers' plane.

In a side view the far leg's markers stand a leg separation ``S`` farther from the
camera than the near markers' plane (distance ``D``); a pinhole camera draws them
``D / (D + S)`` nearer the principal point, so the far leg looks shorter, its foot
rests higher and the far thigh (from the near-side hip marker to the far knee) tilts.
Scaling the far leg's pixel offsets from the principal point by ``(D + S) / D`` undoes it.
"""

from __future__ import annotations

import numpy as np

from ..core.skeleton import MARKERS

_LEG = ("knee", "ankle", "heel", "toe")


def far_side(status_measured: np.ndarray) -> str:
    """The leg hidden more often (behind the trunk and the near leg): ``"l"`` or ``"r"``.

    ``status_measured``: (n_frames, n_markers) bool, ``MARKERS`` order.
    """
    share = {
        s: np.mean([status_measured[:, MARKERS.index(f"{p}_{s}")].mean() for p in _LEG])
        for s in "lr"
    }
    return "l" if share["l"] < share["r"] else "r"


def bring_into_near_plane(
    uv: np.ndarray,
    *,
    far: str,
    camera_distance_m: float,
    leg_separation_m: float,
    principal_px: tuple[float, float],
) -> np.ndarray:
    """``uv`` (n_frames, n_markers, 2) px with the ``far`` leg's markers scaled about
    the principal point by ``(D + S) / D``."""
    factor = (camera_distance_m + leg_separation_m) / camera_distance_m
    out = uv.copy()
    centre = np.asarray(principal_px, dtype=float)
    for p in _LEG:
        i = MARKERS.index(f"{p}_{far}")
        out[:, i] = centre + (uv[:, i] - centre) * factor
    return out


def leg_length_ratio(lengths: dict, far: str) -> float:
    """The far leg's thigh + shank + foot over the near leg's (1 without parallax)."""
    near = "r" if far == "l" else "l"
    total = {s: sum(lengths[f"{k}_{s}"] for k in ("thigh", "shank", "foot")) for s in (far, near)}
    return float(total[far] / total[near])
