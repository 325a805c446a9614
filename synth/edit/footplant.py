"""Foot plants: the hip path that keeps every stance foot where it was put down.

A foot in contact bears on its lower sole point (heel or toe). Frame to frame, a
bearing point that is planted implies the hip's step: the one that keeps the point
still. The hip takes the weighted mean of the implied steps, each foot weighted by
how planted it is in the captured motion (slow against the ground or belt, well
inside its contact run), with a trace of the captured hip's own step so a frame
without a planted foot keeps the captured velocity; planted points are then eased
onto the ground. Stance feet stay put whatever the segment lengths or angles.
"""

from __future__ import annotations

import numpy as np

from pipeline import SEGMENTS, SIDES, Motion, forward_kinematics
from pipeline.core.phases import belt_speed_mps, contact_points, runs

SEGMENTS_INDEX = {s: k for k, s in enumerate(SEGMENTS)}

PLANTED_SPEED_MPS = 0.25
PLANT_NEAR_M = 0.005  # a foot bears on a sole point this close to the ground
GROUND_GAIN = 0.2
CAPTURED_WEIGHT = 1e-3


def planted_hip(motion: Motion, *, reference: Motion | None = None) -> np.ndarray:
    """Hip path that plants the stance feet of ``motion``, ``(n_frames, 2)`` m.

    Parameters
    ----------
    motion : Motion
        Angles, skeleton, contacts and ground height of the wanted motion.
    reference : Motion, optional
        The captured motion whose foot speeds say how planted each foot is and whose
        hip step is followed in flight (default ``motion``). Same frames.
    """
    reference = reference or motion
    n = motion.n_frames
    ground = motion.ground_height_m
    rel = forward_kinematics(motion.angles_rad, np.zeros((n, 2)), motion.skeleton)
    offset = {s: _bearing(rel, s) for s in SIDES}
    weight = _plant_weights(reference)
    captured = reference.hip_xy_m
    hip = np.empty((n, 2))
    hip[0] = captured[0]
    w0 = weight[0]
    if w0.sum() > 0:
        low = np.average([offset[s][0, 1] for s in SIDES], weights=w0)
        hip[0, 1] = ground - low
    for f in range(1, n):
        steps = [captured[f] - captured[f - 1]]
        ws = [CAPTURED_WEIGHT]
        for i, side in enumerate(SIDES):
            if weight[f, i] > 0:
                # the step that keeps the point bearing now still (the same point in
                # both frames, also where the foot rolls from heel to toe)
                heel, toe = rel[f"heel_{side}"], rel[f"toe_{side}"]
                point = heel if heel[f, 1] <= toe[f, 1] else toe
                steps.append(-(point[f] - point[f - 1]))
                ws.append(weight[f, i])
        hip[f] = hip[f - 1] + np.average(np.asarray(steps), axis=0, weights=ws)
        w = weight[f]
        if w.sum() > 0.5:
            heights = [hip[f, 1] + offset[s][f, 1] for s in SIDES]
            hip[f, 1] += GROUND_GAIN * (ground - np.average(heights, weights=w))
    return hip


def _bearing(rel: dict[str, np.ndarray], side: str) -> np.ndarray:
    """The lower of heel and toe relative to the hip, per frame, ``(n_frames, 2)`` m."""
    heel, toe = rel[f"heel_{side}"], rel[f"toe_{side}"]
    return np.where((heel[:, 1] <= toe[:, 1])[:, None], heel, toe)


def _plant_weights(motion: Motion) -> np.ndarray:
    """``(n_frames, 2)`` in [0, 1]: how firmly each foot is planted in ``motion``."""
    pts = motion.points()
    t = motion.time_s
    belt = belt_speed_mps(pts, t, ground_m=motion.ground_height_m)
    contact = np.asarray(motion.contact)
    out = np.zeros((motion.n_frames, 2))
    for i, side in enumerate(SIDES):
        rel = {k: pts[k] - pts["hip"] for k in (f"heel_{side}", f"toe_{side}")}
        bearing = _bearing(rel, side) + pts["hip"]
        slip = np.abs(np.gradient(bearing[:, 0], t) - belt)
        inside = np.minimum(_run_depth(contact[:, i]) / 3.0, 1.0)
        out[:, i] = contact[:, i] * inside * np.exp(-((slip / PLANTED_SPEED_MPS) ** 2))
    return out


def _run_depth(contact: np.ndarray) -> np.ndarray:
    """Per frame, the distance (frames, >= 1) to the nearer end of its contact run."""
    n = len(contact)
    out = np.zeros(n)
    for label, a, b in runs(np.asarray(contact).astype(int)):
        if label != "1":
            continue
        k = np.arange(a, b)
        # a run cut by the clip's start or end is not ending there
        since = k - a + 1 if a > 0 else np.full(len(k), n)
        until = b - k if b < n else np.full(len(k), n)
        out[a:b] = np.minimum(since, until)
    return out


def _rolled_over(
    ankle: np.ndarray, pivot: np.ndarray, hip: np.ndarray, reach_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Ankles ``(k, 2)`` turned about ``pivot`` to within ``reach_m`` of ``hip``, and the
    turn ``(k,)`` rad (0 where already in reach): the smaller of the two turns that put
    the ankle on the reach circle."""
    turn = np.zeros(len(ankle))
    arm = ankle - pivot
    to_hip = hip - pivot
    r = np.linalg.norm(arm, axis=-1)
    d = np.linalg.norm(to_hip, axis=-1)
    target = 0.999 * reach_m
    far = (np.linalg.norm(ankle - hip, axis=-1) > target) & (r > 0) & (d > 0)
    if not far.any():
        return ankle, turn
    cos_g = np.clip((r[far] ** 2 + d[far] ** 2 - target**2) / (2 * r[far] * d[far]), -1.0, 1.0)
    gamma = np.arccos(cos_g)
    alpha = np.arctan2(arm[far, 1], arm[far, 0])
    beta = np.arctan2(to_hip[far, 1], to_hip[far, 0])
    options = np.stack([beta + gamma - alpha, beta - gamma - alpha])
    options = (options + np.pi) % (2 * np.pi) - np.pi
    pick = np.take_along_axis(options, np.argmin(np.abs(options), axis=0)[None], axis=0)[0]
    turn[far] = pick
    c, s = np.cos(pick), np.sin(pick)
    out = ankle.copy()
    out[far] = pivot[far] + np.stack(
        [c * arm[far, 0] - s * arm[far, 1], s * arm[far, 0] + c * arm[far, 1]], axis=-1
    )
    return out, turn


def replant(motion: Motion, *, reference: Motion | None = None) -> Motion:
    """``motion`` with its hip path replaced by :func:`planted_hip`."""
    return motion.with_(hip_xy_m=planted_hip(motion, reference=reference))


def _fade(n: int, frames: int) -> np.ndarray:
    """Smoothstep from 1 to 0 over ``frames`` samples, ``(n,)``."""
    s = np.clip(np.arange(1, n + 1) / max(frames, 1), 0.0, 1.0)
    return 1.0 - s * s * (3.0 - 2.0 * s)


def plant_feet(motion: Motion, *, fade_frames: int = 6, max_passes: int = 3) -> Motion:
    """Stance feet held exactly where they bear, by inverse kinematics of the stance legs.

    While a foot in contact bears on the ground (its lower sole point within
    ``PLANT_NEAR_M`` of it; a new run starts when heel and toe swap) the bearing point
    keeps the position it had at the run's first frame (moving
    with the belt on a treadmill) on the ground; the foot is translated there, its
    angle kept, and the thigh and shank re-solved from the hip. After a run the
    correction fades out over ``fade_frames`` (and fades in before one), so swing legs
    stay smooth. The hip and the trunk are not changed. A fade can bring a foot that did
    not bear down onto the ground: the plant is then made again on its result, up to
    ``max_passes`` times, until the bearing frames are those it planted.
    """
    for _ in range(max_passes):
        motion, settled = _plant_once(motion, fade_frames=fade_frames)
        if settled:
            break
    return motion


def _plant_once(motion: Motion, *, fade_frames: int) -> tuple[Motion, bool]:
    """One plant of :func:`plant_feet`: the planted motion, and whether the frames that
    bear in it are the ones it planted."""
    from pipeline.core.motion import leg_ik

    pts = motion.points()
    t = motion.time_s
    ground = motion.ground_height_m
    belt = belt_speed_mps(pts, t, ground_m=ground)
    angles = motion.angles_rad.copy()
    contact = np.asarray(motion.contact)
    n = motion.n_frames
    sk = motion.skeleton
    bearing = contact_points(pts, contact, ground_m=ground, near_m=PLANT_NEAR_M)
    for side in SIDES:
        heel, toe = pts[f"heel_{side}"], pts[f"toe_{side}"]
        heel_low = heel[:, 1] <= toe[:, 1]
        lower = np.where(heel_low[:, None], heel, toe)
        planted = np.isfinite(bearing[side][:, 0])
        key = np.where(planted, np.where(heel_low, 1, 2), 0)
        offset = np.zeros((n, 2))
        for label, a, b in runs(key):
            if label == "0":
                continue
            target_x = lower[a, 0] + belt * (t[a:b] - t[a])
            offset[a:b, 0] = target_x - lower[a:b, 0]
            offset[a:b, 1] = ground - lower[a:b, 1]
        # fade the correction out after each run and in before the next
        on = planted
        for label, a, b in runs(on.astype(int)):
            if label == "1":
                continue
            m = b - a
            after = offset[a - 1] * _fade(m, fade_frames)[:, None] if a > 0 else 0.0
            before = offset[b] * _fade(m, fade_frames)[::-1, None] if b < n else 0.0
            offset[a:b] = after + before
        moved = np.flatnonzero(np.abs(offset).max(axis=1) > 1e-9)
        if not moved.size:
            continue
        ankle = pts[f"ankle_{side}"][moved] + offset[moved]
        reach = sk.length(f"thigh_{side}") + sk.length(f"shank_{side}")
        # a held toe out of the leg's reach: the foot rolls over it (heel up) until the
        # ankle is within reach, as a rear foot does at push-off
        on_toe = ~heel_low[moved]
        pivot = lower[moved] + offset[moved]
        ankle[on_toe], turn = _rolled_over(
            ankle[on_toe], pivot[on_toe], motion.hip_xy_m[moved][on_toe], reach
        )
        angles[moved[on_toe], SEGMENTS_INDEX[f"foot_{side}"]] += turn
        th, sh = leg_ik(
            motion.hip_xy_m[moved], ankle, sk.length(f"thigh_{side}"), sk.length(f"shank_{side}")
        )
        j_th, j_sh = SEGMENTS_INDEX[f"thigh_{side}"], SEGMENTS_INDEX[f"shank_{side}"]
        # keep each angle on the branch it had (leg_ik unwraps within the selection only)
        angles[moved, j_th] = th + 2 * np.pi * np.round((angles[moved, j_th] - th) / (2 * np.pi))
        angles[moved, j_sh] = sh + 2 * np.pi * np.round((angles[moved, j_sh] - sh) / (2 * np.pi))
    out = motion.with_(angles_rad=angles)
    after = contact_points(out.points(), contact, ground_m=ground, near_m=PLANT_NEAR_M)
    settled = all(
        np.array_equal(np.isfinite(after[s][:, 0]), np.isfinite(bearing[s][:, 0])) for s in SIDES
    )
    return out, settled
