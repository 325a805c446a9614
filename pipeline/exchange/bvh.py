"""BVH of the planar biped: root at the hip (translation), one rotation per joint about z.

The sagittal plane is BVH's x-y plane (x forward, y up), so every rotation is about
the z axis, the plane's normal. The rest pose stands straight: trunk up, legs down,
feet flat and pointing forward. Each joint's ``Zrotation`` is its segment's angle
relative to its parent segment, in degrees; the root carries no rotation, only the
hip's translation. Lengths are in metres. ``shoulder``, ``toe_*`` and ``heel_*`` are
joints without motion of their own, so that readers see those points as joints.
"""

from __future__ import annotations

import os

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import SIDES
from ..formats.atomic import atomic_paths

#: Rest-pose world direction of each segment (rad), heel→toe for the foot.
REST_RAD = {"trunk": np.pi / 2, "thigh": -np.pi / 2, "shank": -np.pi / 2, "foot": 0.0}


def bvh_joint_rotations_deg(motion: Motion) -> dict[str, np.ndarray]:
    """Each BVH joint's z rotation relative to its parent, ``name -> (n_frames,)`` deg."""
    rot = {"trunk": np.degrees(motion.angle("trunk") - REST_RAD["trunk"])}
    for s in SIDES:
        thigh, shank, foot = (motion.angle(f"{k}_{s}") for k in ("thigh", "shank", "foot"))
        rot[f"hip_{s}"] = np.degrees(thigh - REST_RAD["thigh"])
        rot[f"knee_{s}"] = np.degrees(shank - thigh)
        rot[f"ankle_{s}"] = np.degrees(foot - REST_RAD["foot"] - (shank - REST_RAD["shank"]))
    return rot


def bvh_segment_angles(rotations_deg: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Segment angles (rad) back from :func:`bvh_joint_rotations_deg`'s joint rotations."""
    r = {k: np.radians(v) for k, v in rotations_deg.items()}
    out = {"trunk": REST_RAD["trunk"] + r["trunk"]}
    for s in SIDES:
        thigh = REST_RAD["thigh"] + r[f"hip_{s}"]
        shank = thigh + r[f"knee_{s}"]
        out[f"thigh_{s}"], out[f"shank_{s}"] = thigh, shank
        out[f"foot_{s}"] = REST_RAD["foot"] + (shank - REST_RAD["shank"]) + r[f"ankle_{s}"]
    return out


def _hierarchy(motion: Motion) -> tuple[list[str], list[str]]:
    """The HIERARCHY lines and the joints in channel order."""
    sk = motion.skeleton
    ax, ay = sk.ankle_in_foot_m
    lines = [
        "HIERARCHY",
        "ROOT hip",
        "{",
        "\tOFFSET 0.000000 0.000000 0.000000",
        "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    ]
    order = ["hip"]

    def joint(name: str, offset, depth: int, children) -> None:
        pad = "\t" * depth
        lines.extend(
            [
                f"{pad}JOINT {name}",
                f"{pad}{{",
                f"{pad}\tOFFSET {offset[0]:.6f} {offset[1]:.6f} 0.000000",
                f"{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation",
            ]
        )
        order.append(name)
        children(depth + 1)
        lines.append(f"{pad}}}")

    def end(offset, depth: int) -> None:
        pad = "\t" * depth
        lines.extend(
            [
                f"{pad}End Site",
                f"{pad}{{",
                f"{pad}\tOFFSET {offset[0]:.6f} {offset[1]:.6f} 0.000000",
                f"{pad}}}",
            ]
        )

    def shoulder(d):
        joint("shoulder", (0.0, sk.length("trunk")), d, lambda d2: end((0.0, 0.1), d2))

    joint("trunk", (0.0, 0.0), 1, shoulder)
    for s in SIDES:
        toe_offset = (sk.length(f"foot_{s}") - ax, -ay)

        def foot_points(d, s=s, toe_offset=toe_offset):
            joint(f"toe_{s}", toe_offset, d, lambda d2: end((0.05, 0.0), d2))
            joint(f"heel_{s}", (-ax, -ay), d, lambda d2: end((-0.05, 0.0), d2))

        def ankle(d, s=s, foot_points=foot_points):
            joint(f"ankle_{s}", (0.0, -sk.length(f"shank_{s}")), d, foot_points)

        def knee(d, s=s, ankle=ankle):
            joint(f"knee_{s}", (0.0, -sk.length(f"thigh_{s}")), d, ankle)

        joint(f"hip_{s}", (0.0, 0.0), 1, knee)
    lines.append("}")
    return lines, order


def write_bvh(path: str | os.PathLike, motion: Motion) -> None:
    """Write ``motion`` as BVH at ``path`` (frame time from the motion's own rate)."""
    lines, order = _hierarchy(motion)
    rot = bvh_joint_rotations_deg(motion)
    n = motion.n_frames
    cols = [motion.hip_xy_m[:, 0], motion.hip_xy_m[:, 1], np.zeros(n), np.zeros(n)]
    cols += [np.zeros(n), np.zeros(n)]
    for name in order[1:]:
        cols += [rot.get(name, np.zeros(n)), np.zeros(n), np.zeros(n)]
    table = np.stack(cols, axis=-1)
    frame_time = float(np.median(np.diff(motion.time_s))) if n > 1 else 1.0 / motion.fps
    lines += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time:.9f}"]
    lines += [" ".join(f"{v:.9f}" for v in row) for row in table]
    with atomic_paths(path) as (tmp,):
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
