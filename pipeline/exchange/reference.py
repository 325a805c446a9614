"""A real reference gait from an OpenSim gait-lab TRC file (the six-link biped + trunk).

Steps: project the 3-D markers onto the sagittal plane (vertical and walking
direction), fill gaps, locate hip, knee and ankle as functional joint centres of
the marker clusters, drop heel and toe to the sole, and derive segment angles.

Joint centres (documented estimate): in the sagittal plane each joint is the point
that moves rigidly with both clusters it links (least squares over the trial,
after a 2-D rigid fit of each cluster per frame): hip = pelvis (ASIS, sacral) with
thigh cluster, knee = thigh with shank cluster, ankle = shank cluster with the foot
(heel, midfoot, toe). The biped's single hip is the mean of the two hips.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import BadInput
from ..core.motion import Motion, estimate_skeleton, forward_kinematics, leg_ik, segment_angles
from ..core.phases import ContactRule, gait_events, gait_phases
from ..core.resample import fill_gaps as fill_series
from ..core.skeleton import SEGMENTS, SIDES, Skeleton
from ..formats.trc import TrcData

PELVIS = ("R.ASIS", "L.ASIS", "V.Sacral")
CLUSTERS = {
    "thigh": ("Thigh.Upper", "Thigh.Front", "Thigh.Rear"),
    "shank": ("Shank.Upper", "Shank.Front", "Shank.Rear"),
    "foot": ("Heel", "Midfoot.Sup", "Midfoot.Lat", "Toe.Tip"),
}
SIDE_PREFIX = {"l": "L.", "r": "R."}


def fill_gaps(
    values: np.ndarray,
    time_s: np.ndarray,
    *,
    names: tuple[str, ...] | None = None,
    required=None,
    where: str = "",
) -> tuple[np.ndarray, np.ndarray]:
    """Fill NaN runs of each column with a cubic spline through the valid samples.

    Runs at the start or end of a column hold the nearest valid value
    (:func:`pipeline.core.resample.fill_gaps`, column by column).

    Parameters
    ----------
    values : (n_frames, ...) float
    time_s : (n_frames,) float

    names : the marker of each ``values[:, k]`` (``values`` of shape (n, k, 3)): a marker
        seen in fewer than two frames is left NaN unless it is in ``required``, then
        refused by name (``where``, the file, leads the message)
    required : the markers used (default: all)

    Returns
    -------
    filled : same shape as ``values``
    was_gap : (n_frames, ...) bool
    """
    flat = np.asarray(values, dtype=float).reshape(len(time_s), -1).copy()
    gap = ~np.isfinite(flat)
    per_marker = flat.shape[1] // len(names) if names else 1
    for j in range(flat.shape[1]):
        if (~gap[:, j]).sum() < 2:
            name = names[j // per_marker] if names else None
            if name is not None and required is not None and name not in required:
                continue  # an unused marker: whatever its state
            what = f"marker {name}" if name is not None else f"column {j}"
            raise BadInput(
                f"{where + ': ' if where else ''}{what} is seen in fewer than two frames "
                f"of {len(time_s)}; cannot fill its gaps"
            )
        if gap[:, j].any():
            flat[:, j] = fill_series(flat[:, j : j + 1], time_s).values[:, 0]
    return flat.reshape(np.shape(values)), gap.reshape(np.shape(values))


def sagittal_axes(trc_xyz_m: np.ndarray, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Unit forward and up vectors of the sagittal plane, each ``(3,)``.

    Up is the lab's vertical (OpenSim: +Y). Forward is the horizontal direction
    from the sacral marker to the ASIS midpoint (the way the pelvis faces), which
    holds on a treadmill as overground.
    """
    up = np.array([0.0, 1.0, 0.0])
    pick = {n: trc_xyz_m[:, names.index(n)] for n in PELVIS}
    facing = np.nanmean(0.5 * (pick["R.ASIS"] + pick["L.ASIS"]) - pick["V.Sacral"], axis=0)
    facing -= up * facing @ up
    return facing / np.linalg.norm(facing), up


def _rigid(ref: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (3, 3) and translation (3,) taking ``ref`` (k, 3) onto ``cur`` (k, 3) (Kabsch)."""
    rc, cc = ref.mean(0), cur.mean(0)
    u, _, vt = np.linalg.svd((ref - rc).T @ (cur - cc))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return rot, cc - rot @ rc


def _cluster_frames(cluster: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame rigid transforms of a cluster ``(n_frames, k, 3)`` from its median shape."""
    ref = np.median(cluster - cluster.mean(axis=1, keepdims=True), axis=0)
    rots, trans = zip(*(_rigid(ref, c) for c in cluster), strict=True)
    return np.asarray(rots), np.asarray(trans)


def functional_joint_centre(
    cluster_a: np.ndarray, cluster_b: np.ndarray, *, carried_by: str = "mean"
) -> np.ndarray:
    """The point fixed in both clusters, in the world frame per frame, ``(n_frames, 3)``.

    Solves ``R_a p_a + t_a = R_b p_b + t_b`` for the local points ``p_a, p_b`` in
    least squares over all frames (minimum norm along a hinge's axis, i.e. nearest
    the clusters' centres) and returns the world point as carried by cluster
    ``"a"``, ``"b"`` or the ``"mean"`` of both.
    """
    ra, ta = _cluster_frames(cluster_a)
    rb, tb = _cluster_frames(cluster_b)
    ca, cb = cluster_a.mean(axis=(0, 1)), cluster_b.mean(axis=(0, 1))
    # unknowns relative to a common guess (midpoint of the clusters) keep min-norm sensible
    guess = 0.5 * (ca + cb)
    ga = np.einsum("nji,nj->ni", ra, guess - ta).mean(0)
    gb = np.einsum("nji,nj->ni", rb, guess - tb).mean(0)
    lhs = np.concatenate([ra, -rb], axis=2).reshape(-1, 6)
    rhs = (tb - ta + rb @ gb - ra @ ga).reshape(-1)
    sol, *_ = np.linalg.lstsq(lhs, rhs, rcond=1e-3)
    in_a, in_b = ra @ (ga + sol[:3]) + ta, rb @ (gb + sol[3:]) + tb
    return {"a": in_a, "b": in_b, "mean": 0.5 * (in_a + in_b)}[carried_by]


def _foot_sole_points(foot: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Heel and toe sole points of a foot cluster ``(n_frames, 4, 3)`` (heel first, toe last).

    The heel marker is dropped to the floor by its height in the flattest, lowest
    frames (mid-stance), rigidly with the fitted cluster; the toe marker likewise by
    its own mid-stance height. The rigid foot of the biped runs from the heel sole
    point towards the toe sole point with the median heel-to-toe length, so the
    toe neither dips into the floor at push-off nor does the foot change length.
    """
    rots, trans = _cluster_frames(foot)
    heel, toe = foot[:, 0], foot[:, -1]
    low = np.maximum(heel @ up, toe @ up)
    flat = np.flatnonzero(low <= np.quantile(low, 0.15))
    world = heel[flat] - np.outer(heel[flat] @ up, up)
    local = np.median(np.einsum("nji,nj->ni", rots[flat], world - trans[flat]), axis=0)
    heel_sole = rots @ local + trans
    toe_sole = toe - up * np.median(toe[flat] @ up)
    direction = toe_sole - heel_sole
    length = np.linalg.norm(direction, axis=-1, keepdims=True)
    return heel_sole, heel_sole + direction / length * np.median(length)


def reference_points(trc: TrcData) -> tuple[np.ndarray, dict[str, np.ndarray], dict]:
    """Sagittal biped points from an OpenSim gait marker set.

    Returns
    -------
    time_s : (n_frames,) float, s
    points : dict name -> (n_frames, 2) float, m
        Sagittal ``hip, shoulder`` and per side ``hip, knee, ankle, heel, toe``
        (heel, toe on the sole); ``hip`` is the mid-hip.
    points3 : dict name -> (n_frames, 3) float, m
        The same points in the lab's 3-D frame.
    info : dict
        ``filled`` cells per marker, the projection axes.
    """
    needed = [*PELVIS, "R.Acromium", "L.Acromium"] + [
        SIDE_PREFIX[s] + m for s in SIDES for c in CLUSTERS.values() for m in c
    ]
    missing = [m for m in needed if m not in trc.names]
    if missing:
        raise BadInput(f"TRC lacks the OpenSim gait markers {', '.join(missing[:4])}")
    xyz, gap = fill_gaps(trc.in_metres(), trc.time_s, names=trc.names, required=set(needed))
    forward, up = sagittal_axes(xyz, trc.names)
    get = {n: xyz[:, i] for i, n in enumerate(trc.names)}
    pelvis = np.stack([get[m] for m in PELVIS], axis=1)
    points3: dict[str, np.ndarray] = {"shoulder": 0.5 * (get["R.Acromium"] + get["L.Acromium"])}
    for side in SIDES:
        cl = {
            k: np.stack([get[SIDE_PREFIX[side] + m] for m in v], axis=1)
            for k, v in CLUSTERS.items()
        }
        # The hip rides on the thigh cluster (so hip->knee keeps its length); knee
        # and ankle are the mean of what their two clusters carry.
        points3[f"hip_{side}"] = functional_joint_centre(pelvis, cl["thigh"], carried_by="b")
        points3[f"knee_{side}"] = functional_joint_centre(cl["thigh"], cl["shank"])
        points3[f"ankle_{side}"] = functional_joint_centre(cl["shank"], cl["foot"])
        points3[f"heel_{side}"], points3[f"toe_{side}"] = _foot_sole_points(cl["foot"], up)
    points3["hip"] = 0.5 * (points3["hip_l"] + points3["hip_r"])
    points = {k: np.stack([v @ forward, v @ up], axis=-1) for k, v in points3.items()}
    info = {
        "filled": {n: int(gap[:, i, 0].sum()) for i, n in enumerate(trc.names)},
        "forward": forward.tolist(),
        "up": up.tolist(),
    }
    return regular_times(trc.time_s, trc.rate_hz), points, points3, info


def regular_times(time_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """The file's times, or the exact grid ``k / rate`` when they are that grid rounded
    (TRC files often print times to 3 decimals)."""
    grid = time_s[0] + np.arange(len(time_s)) / rate_hz
    return grid if np.max(np.abs(grid - time_s)) < 1e-3 else time_s.copy()


def segment_lengths_3d(points3: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-frame 3-D length of each segment, ``name -> (n_frames,)`` m (legs from their own hip)."""
    out = {"trunk": np.linalg.norm(points3["shoulder"] - points3["hip"], axis=-1)}
    for side in SIDES:
        for seg, (a, b) in {
            "thigh": ("hip", "knee"),
            "shank": ("knee", "ankle"),
            "foot": ("heel", "toe"),
        }.items():
            out[f"{seg}_{side}"] = np.linalg.norm(
                points3[f"{b}_{side}"] - points3[f"{a}_{side}"], axis=-1
            )
    return out


def reference_motion(
    trc: TrcData, *, source_path: str = "", rule: ContactRule | None = None
) -> Motion:
    """The reference gait as a ``Motion`` (treadmill: the hip stays in place).

    Trunk and foot lengths are the medians of their sagittal projections; each leg
    is as long as the 95th percentile of the mid-hip -> ankle distance (thigh :
    shank as measured), and thigh and shank angles come from two-link inverse kinematics
    that puts each ankle where the (common) ankle-in-foot offset places it from the
    measured heel, so the feet move exactly as measured and planted feet stay
    planted. Trunk and foot angles are the directions of their projections.
    The figure is then lifted so that the stance soles rest on y = 0; ``rule``
    decides its contacts.
    """
    time_s, points, _, info = reference_points(trc)
    measured = estimate_skeleton(points)
    lengths = dict(measured.segment_lengths_m)
    hip = points["hip"]
    angles = segment_angles(points)
    ax, ay = measured.ankle_in_foot_m
    for side in SIDES:
        # the ankle where the common ankle-in-foot offset puts it from the measured heel
        foot = angles[:, SEGMENTS.index(f"foot_{side}")]
        c, s = np.cos(foot), np.sin(foot)
        points[f"ankle_{side}"] = points[f"heel_{side}"] + np.stack(
            [c * ax - s * ay, s * ax + c * ay], axis=-1
        )
        # the leg reaches the mid-hip -> ankle distance of 95 % of the frames (the ankle
        # follows its measured track; in the rest the knee is straight); thigh : shank
        # as measured
        reach = np.linalg.norm(points[f"ankle_{side}"] - hip, axis=-1)
        leg = float(np.quantile(reach, 0.95))
        thigh, shank = lengths[f"thigh_{side}"], lengths[f"shank_{side}"]
        lengths[f"thigh_{side}"] = leg * thigh / (thigh + shank)
        lengths[f"shank_{side}"] = leg * shank / (thigh + shank)
    skeleton = Skeleton(lengths, measured.ankle_in_foot_m)
    hip = hip.copy()
    for side in SIDES:
        thigh, shank = leg_ik(
            hip, points[f"ankle_{side}"], lengths[f"thigh_{side}"], lengths[f"shank_{side}"]
        )
        angles[:, SEGMENTS.index(f"thigh_{side}")] = thigh
        angles[:, SEGMENTS.index(f"shank_{side}")] = shank
    return grounded_motion(
        time_s,
        hip,
        angles,
        skeleton,
        source={"kind": "trc", "path": source_path, "mirrored": False, "treadmill": True},
        extra={"reference": info},
        rule=rule or ContactRule(),
    )


def grounded_motion(
    time_s: np.ndarray,
    hip_xy_m: np.ndarray,
    angles_rad: np.ndarray,
    skeleton: Skeleton,
    *,
    source: dict,
    extra: dict,
    rule: ContactRule,
) -> Motion:
    """The figure lifted so that its stance soles rest on y = 0, with contacts, phases
    and events detected from its feet.

    Parameters
    ----------
    time_s : (n_frames,) float, s
    hip_xy_m : (n_frames, 2) float, m
    angles_rad : (n_frames, 7) float, rad
    """
    hip = np.array(hip_xy_m, dtype=float)
    points = forward_kinematics(angles_rad, hip, skeleton)
    soles = np.concatenate([points[f"{p}_{s}"][:, 1] for p in ("heel", "toe") for s in SIDES])
    hip[:, 1] -= np.quantile(soles, 0.1)
    points = forward_kinematics(angles_rad, hip, skeleton)
    contact, phase = gait_phases(points, time_s, rule=rule)
    return Motion(
        time_s=time_s,
        hip_xy_m=hip,
        angles_rad=angles_rad,
        skeleton=skeleton,
        contact=contact,
        phase=phase,
        events=gait_events(time_s, contact),
        source=source,
        extra=extra,
    )


def reference_report(trc: TrcData) -> dict:
    """What the derivation measures on a trial: length spread, knee flexion, events."""
    from ..core.motion import clinical_angles_deg

    _, _, points3, info = reference_points(trc)
    motion = reference_motion(trc)
    clinical = clinical_angles_deg(motion)
    spread = {
        k: float(np.max(np.abs(v / np.median(v) - 1)))
        for k, v in segment_lengths_3d(points3).items()
    }
    knee = {}
    for i, side in enumerate(SIDES):
        k = clinical[f"knee_flexion_{side}"]
        stance = motion.contact[:, i] == 1
        knee[side] = {
            "swing_peak_deg": float(k[~stance].max()),
            "stance_min_deg": float(k[stance].min()),
            "stance_median_deg": float(np.median(k[stance])),
        }
    return {
        "frames": motion.n_frames,
        "segment_length_spread": spread,
        "knee_flexion": knee,
        "events_s": dict(motion.events),
        "segment_lengths_m": dict(motion.skeleton.segment_lengths_m),
        "filled_cells": sum(info["filled"].values()),
    }


if __name__ == "__main__":
    import json
    import sys

    from ..formats.trc import read_trc

    print(json.dumps(reference_report(read_trc(sys.argv[1])), indent=2))
