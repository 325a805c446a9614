"""Kinematics of the stairs' key postures: a foot about a sole point, legs by inverse
kinematics, a posture from the hip and the feet. Pure numpy over the planar skeleton."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.core.motion import leg_ik
from pipeline.core.skeleton import SEGMENTS, Skeleton

TRUNK_UPRIGHT_RAD = np.pi / 2 - 0.08  # a slight forward lean on stairs


class StairsInfeasible(ValueError):
    """The stairs cannot be climbed (or descended) by this figure (one line, for the CLI)."""


def ankle_from_point(point, foot_rad, skeleton: Skeleton, side: str, along_m=None) -> np.ndarray:
    """The ankle of a foot whose sole point ``along_m`` from the heel (default: the toe)
    is at ``point``.

    Parameters
    ----------
    point : (..., 2) float, m
    foot_rad : (...,) float, rad
        Foot angle (0 flat, < 0 heel above toe).
    along_m : float, optional
        Distance of the sole point from the heel, m.

    Returns
    -------
    (..., 2) float, m
    """
    ax, ay = skeleton.ankle_in_foot_m
    lx = (skeleton.length(f"foot_{side}") if along_m is None else along_m) - ax
    c, s = np.cos(foot_rad), np.sin(foot_rad)
    return point - np.stack([c * lx + s * ay, s * lx - c * ay], axis=-1)


def pivot_on_point(
    hip,
    point,
    skeleton: Skeleton,
    side: str,
    reach_m: float,
    *,
    along_m=None,
    max_raise_deg: float = 75.0,
) -> np.ndarray:
    """The least heel raise that brings the ankle of a foot pivoting on its sole point
    ``along_m`` from the heel (default: the toe), held at ``point``, within ``reach_m`` of
    ``hip``: the foot angle, rad, ``(n,)`` (≤ 0: heel above toe); ``StairsInfeasible`` if
    none does. ``hip``, ``point``: ``(n, 2)`` or ``(2,)`` m."""
    grid = -np.radians(np.arange(0.0, max_raise_deg, 0.25))
    hip, point = np.atleast_2d(hip), np.atleast_2d(point)
    point = np.broadcast_to(point, hip.shape)
    out = np.empty(len(hip))

    def ankle(i, phi):
        return ankle_from_point(point[i], phi, skeleton, side, along_m)

    for i in range(len(hip)):
        ankles = ankle_from_point(
            np.broadcast_to(point[i], (len(grid), 2)), grid, skeleton, side, along_m
        )
        ok = np.flatnonzero(np.linalg.norm(ankles - hip[i], axis=-1) <= reach_m)
        if not ok.size:
            raise StairsInfeasible("the trailing foot cannot reach its tread: steps too high")
        k = ok[0]
        if k == 0 or k == len(grid) - 1:
            out[i] = grid[k]
            continue
        # refine between the last unreachable and the first reachable angle
        lo, hi = grid[k - 1], grid[k]
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            far = np.linalg.norm(ankle(i, mid) - hip[i]) > reach_m
            lo, hi = (mid, hi) if far else (lo, mid)
        out[i] = hi
    return out


@dataclass
class Posture:
    """A key posture: hip ``(2,)`` and the seven segment angles ``(7,)``."""

    hip: np.ndarray
    angles: np.ndarray
    stance: str  # the side whose foot roots the chain ("l" / "r")


def leg_angles(hip, ankle, skeleton: Skeleton, side: str) -> tuple[float, float]:
    """Thigh and shank angles, rad, that put ``side``'s ankle at ``ankle`` from ``hip``."""
    th, sh = leg_ik(
        hip[None], ankle[None], skeleton.length(f"thigh_{side}"), skeleton.length(f"shank_{side}")
    )
    return float(th[0]), float(sh[0])


def posture(hip, feet: dict, skeleton: Skeleton, stance: str) -> Posture:
    """``feet``: side -> (ankle (2,), foot angle); hip placed; trunk slightly leaning."""
    angles = np.zeros(len(SEGMENTS))
    angles[SEGMENTS.index("trunk")] = TRUNK_UPRIGHT_RAD
    for side, (ankle, foot) in feet.items():
        th, sh = leg_angles(np.asarray(hip), np.asarray(ankle), skeleton, side)
        angles[SEGMENTS.index(f"thigh_{side}")] = th
        angles[SEGMENTS.index(f"shank_{side}")] = sh
        angles[SEGMENTS.index(f"foot_{side}")] = foot
    return Posture(np.asarray(hip, float), angles, stance)


def leg_vector(ang: np.ndarray, skeleton: Skeleton, side: str) -> np.ndarray:
    """Hip → ankle of ``side``, ``(n, 2)`` m, from angles ``(n, 7)`` rad."""
    th = ang[:, SEGMENTS.index(f"thigh_{side}")]
    sh = ang[:, SEGMENTS.index(f"shank_{side}")]
    lt, ls = skeleton.length(f"thigh_{side}"), skeleton.length(f"shank_{side}")
    return np.stack([lt * np.cos(th) + ls * np.cos(sh), lt * np.sin(th) + ls * np.sin(sh)], axis=-1)


def ankle_of(p: Posture, skeleton: Skeleton, side: str) -> np.ndarray:
    """``side``'s ankle in posture ``p``, ``(2,)`` m."""
    return p.hip + leg_vector(p.angles[None], skeleton, side)[0]
