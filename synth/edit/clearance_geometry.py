"""The swing sole's height and its linearised lift, the geometry the clearance edit uses."""

from __future__ import annotations

from functools import cache

import numpy as np

from pipeline import SEGMENTS

LEG = ("thigh", "shank", "foot")


@cache
def leg_columns(side: str) -> tuple[int, int, int]:
    """The columns of ``side``'s thigh, shank and foot in the segment angles."""
    return tuple(SEGMENTS.index(f"{k}_{side}") for k in LEG)


def sole_lift_jacobian(angles_rad: np.ndarray, skeleton, side: str) -> dict[str, np.ndarray]:
    """``∂y/∂(thigh, shank, foot)`` of the toe and the heel, ``(n_frames, 3)`` m/rad each."""
    th, sh, ft = (angles_rad[:, j] for j in leg_columns(side))
    lth, lsh = skeleton.length(f"thigh_{side}"), skeleton.length(f"shank_{side}")
    lft = skeleton.length(f"foot_{side}")
    ax, ay = skeleton.ankle_in_foot_m
    heel_foot = -(np.cos(ft) * ax - np.sin(ft) * ay)
    heel = np.stack([lth * np.cos(th), lsh * np.cos(sh), heel_foot], axis=-1)
    toe = heel.copy()
    toe[:, 2] += lft * np.cos(ft)
    return {"toe": toe, "heel": heel}


def sole_points_y_m(angles_rad, hip_xy_m, skeleton, side: str, frames) -> tuple:
    """Heights of ``side``'s toe and heel on ``frames``, ``(len(frames),)`` m each (those
    of :func:`pipeline.forward_kinematics`, that side's alone)."""
    q = np.asarray(angles_rad, dtype=float)[frames]
    th, sh, ft = (q[:, j] for j in leg_columns(side))
    ax, ay = skeleton.ankle_in_foot_m
    ankle = (
        np.asarray(hip_xy_m, dtype=float)[frames, 1]
        + skeleton.length(f"thigh_{side}") * np.sin(th)
        + skeleton.length(f"shank_{side}") * np.sin(sh)
    )
    heel = ankle - (np.sin(ft) * ax + np.cos(ft) * ay)
    toe = heel + skeleton.length(f"foot_{side}") * np.sin(ft)
    return toe, heel


def sole_heights_m(angles_rad, hip_xy_m, skeleton, side: str, frames) -> np.ndarray:
    """Height of the lower of heel and toe of ``side`` on ``frames``, ``(len(frames),)`` m
    (the heights of :func:`pipeline.forward_kinematics`, that side's alone)."""
    return np.minimum(*sole_points_y_m(angles_rad, hip_xy_m, skeleton, side, frames))


def lowest_frame(angles, hip, skeleton, side, frames) -> int:
    """The frame of ``frames`` where ``side``'s sole is lowest."""
    return int(frames[np.argmin(sole_heights_m(angles, hip, skeleton, side, frames))])
