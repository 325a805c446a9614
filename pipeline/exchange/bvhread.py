"""BVH import: the sagittal hip, knee, ankle, toe chains of a walking clip (read by bvhio).

Joints are found by name: the root is the hip; per side (``Left``/``L``/``_l``…) the
upper leg (``UpLeg``, ``Thigh``, ``Hip``), the knee (``Leg``, ``Knee``, ``Shin``), the
ankle (``Foot``, ``Ankle``) and the toe (``Toe``); the shoulder line is ``Neck``
(or ``Head``, ``Shoulder``, ``Spine``). A BVH without a heel joint: the rest pose is taken to stand on
flat feet, so the rest ankle→toe line gives the foot's angle, and the heel lies a
quarter of the foot length behind the ankle (the biped's default proportion).
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import BadInput
from ..core.motion import Motion
from ..core.skeleton import SIDES
from .lab_motion import LabOptions, planar_motion, sagittal_plane
from .straight import straight_frames

PARTS = {
    "upleg": ("upleg", "thigh", "hip", "femur"),
    "knee": ("leg", "knee", "shin", "calf", "tibia"),
    "ankle": ("foot", "ankle"),
    "toe": ("toe",),
    "heel": ("heel",),
}
TRUNK_TOP = ("neck", "shoulder", "head", "spine")
#: The ankle's distance in front of the heel, as a fraction of the heel→toe length.
HEEL_BACK = 0.25
#: Prefix of a toe taken from its ankle's End Site (a skeleton without a toe joint).
END_SITE = "end site of "


def _side_of(name: str) -> str | None:
    """``"l"``, ``"r"`` or None from a joint name (LeftUpLeg, L_Knee, lHip, knee_l, …)."""
    low = name.lower()
    for side, word in (("l", "left"), ("r", "right")):
        if (
            low.startswith(word)
            or low.endswith(word)
            or re.match(rf"^{side}[_.\s]", low)
            or re.search(rf"[_.\s]{side}$", low)
            or re.match(rf"^[{side}{side.upper()}](?=[A-Z])", name)
        ):
            return side
    return None


def _bare(name: str) -> str:
    """The joint name without its side: ``LeftUpLeg`` -> ``upleg``, ``knee_l`` -> ``knee``."""
    return re.sub(r"^(left|right)|(left|right)$|[_.\s](l|r)$|^(l|r)[_.\s]", "", name.lower())


def _find_joints(names: list[str], *, end_sites=frozenset()) -> dict[str, str]:
    """Our point name -> BVH joint name; ``BadInput`` when a leg chain is missing.

    ``end_sites``: joints ending in an End Site; an ankle among them stands for its
    toe (``toe_s`` then maps to :data:`END_SITE`) where no toe joint is found.
    """
    found: dict[str, str] = {}
    for side in SIDES:
        mine = [n for n in names if _side_of(n) == side]
        low = {n: _bare(n) for n in mine}
        for part, keys in PARTS.items():
            hits = [n for n in mine if any(k in low[n] for k in keys)]
            if part == "knee":  # "leg" also matches "upleg"
                hits = [n for n in hits if not any(k in low[n] for k in PARTS["upleg"])]
            if part == "ankle":
                hits = [n for n in hits if "toe" not in low[n] and "heel" not in low[n]]
            if hits:
                found[f"{part}_{side}"] = hits[0]
    for side in SIDES:
        ankle = found.get(f"ankle_{side}")
        if f"toe_{side}" not in found and ankle in end_sites:
            found[f"toe_{side}"] = END_SITE + ankle
    top = [n for key in TRUNK_TOP for n in names if key in n.lower() and _side_of(n) is None]
    if top:
        found["shoulder"] = top[0]
    needed = [f"{p}_{s}" for s in SIDES for p in ("knee", "ankle", "toe")] + ["shoulder"]
    missing = [k for k in needed if k not in found]
    if missing:
        raise BadInput(f"no recognisable leg chain: no joint for {', '.join(missing)}")
    return found


def bvh_motion(path: str | os.PathLike, *, options: LabOptions | None = None) -> Motion:
    """The sagittal biped of a BVH walking clip (Y up, as BVH has it), checked for a
    straight walk (or cut to its straight part, :mod:`.straight`)."""
    options = options or LabOptions()
    root, frame_s, chain, posed, counts = _read_bvh(path)
    n = len(root.Keyframes)
    rest, points3 = _joint_tracks(root, chain, posed, n_frames=n, where=str(path))
    leg = float(np.median(np.linalg.norm(points3["hip"] - points3["ankle_l"], axis=-1)))
    unit_name, unit = bvh_unit(leg)
    points3 = {k: v * unit for k, v in points3.items()}
    for side in SIDES:
        points3.setdefault(f"heel_{side}", points3[f"ankle_{side}"])  # for the plane fit
    _, up = sagittal_plane(points3, up="y")
    keep, heading = straight_frames(
        points3,
        up,
        fps=1.0 / frame_s,
        max_turn_deg=options.max_turn_deg,
        cut=options.straight_part,
        where=str(path),
    )
    points3 = {k: v[keep] for k, v in points3.items()}
    forward, up = sagittal_plane(points3, up="y")
    pts = {k: np.stack([v @ forward, v @ up], axis=-1) for k, v in points3.items()}
    for side in SIDES:
        if f"heel_{side}" not in chain:
            d_rest = (rest[f"toe_{side}"] - rest[f"ankle_{side}"]) * unit
            pts[f"heel_{side}"] = _heel_from_rest(
                pts[f"ankle_{side}"], pts[f"toe_{side}"], d_rest @ forward, d_rest @ up
            )
    return planar_motion(
        pts,
        np.arange(n)[keep] * frame_s,
        source={"kind": "bvh", "path": str(path), "mirrored": False},
        extra={
            "import": {
                "joints": chain,
                "forward": forward.tolist(),
                "up": up.tolist(),
                "units": unit_name,
                "heading": heading,
                **({"frames_declared": counts[0], "frames_present": counts[1]} if counts else {}),
            }
        },
    )


def _read_bvh(path):
    """Parse the BVH file: its root joint, the frame time (s), our point name -> BVH
    joint (:func:`_find_joints`), a ``world(point)`` of the current pose, and the
    declared / present frame counts (None where they agree)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PendingDeprecationWarning)  # PyGLM's import name
        import bvhio

    with _consistent_frame_count(path) as (readable, counts):
        try:
            root = bvhio.readAsHierarchy(str(readable))
            container = bvhio.readAsBvh(str(readable), loadKeyFrames=False)
        except FileNotFoundError:
            raise BadInput(f"{path}: no such file") from None
        except Exception as exc:  # the parser raises many kinds on a bad file
            raise BadInput(f"{path}: not a readable BVH file ({exc})") from None
    joints = {j.Name: j for j, _, _ in root.layout()}
    offsets = _end_sites(container.Root)
    try:
        chain = _find_joints(list(joints), end_sites=frozenset(offsets))
    except BadInput as exc:
        raise BadInput(f"{path}: {exc}") from None
    if len(root.Keyframes) < 2:
        raise BadInput(f"{path}: the BVH clip has fewer than two frames")
    root.loadRestPose()
    # a toe from its ankle's End Site: the site in the ankle's own frame, found at rest
    # (where a BVH's offsets are world vectors)
    virtual = {}
    for ours, theirs in list(chain.items()):
        if theirs.startswith(END_SITE):
            ankle = joints[theirs[len(END_SITE) :]]
            virtual[ours] = (ankle, ankle.pointToLocal(ankle.PositionWorld + offsets[ankle.Name]))

    def world(ours: str):
        if ours in virtual:
            ankle, local = virtual[ours]
            return tuple(ankle.pointToWorld(local))
        return tuple(joints[chain[ours]].PositionWorld)

    return root, float(container.FrameTime), chain, world, counts


def _joint_tracks(root, chain: dict, world, *, n_frames: int, where: str):
    """The rest pose's points (name -> (3,)) and every frame's (name -> (n_frames, 3)),
    BVH units, the root as ``hip``; ``BadInput`` on a NaN or infinite position."""
    rest = {k: np.array(world(k)) for k in chain}
    points3 = {k: np.zeros((n_frames, 3)) for k in ("hip", *chain)}
    for i in range(n_frames):
        root.loadPose(i)
        points3["hip"][i] = tuple(root.PositionWorld)
        for ours in chain:
            points3[ours][i] = world(ours)
    for name, p in points3.items():  # a NaN or infinite channel value poisons its joints
        bad = np.flatnonzero(~np.isfinite(p).all(axis=-1))
        if bad.size:
            raise BadInput(
                f"{where}: frame {bad[0]} gives the {name} a NaN or infinite position "
                "(a channel value in the MOTION rows is not a finite number)"
            )
    return rest, points3


def _heel_from_rest(
    ankle: np.ndarray, toe: np.ndarray, rest_dx_m: float, rest_dy_m: float
) -> np.ndarray:
    """The heel ``(n, 2)`` m of a foot without a heel joint, from its ankle and toe
    ``(n, 2)`` m: the rest pose (ankle -> toe ``(rest_dx_m, rest_dy_m)`` in the plane)
    stands on a flat foot, which gives the foot's tilt to the ankle -> toe line; the
    heel lies :data:`HEEL_BACK` of the heel -> toe length behind the ankle."""
    tilt = np.arctan2(-rest_dy_m, rest_dx_m)
    length = rest_dx_m / (1 - HEEL_BACK)  # heel -> toe
    d = toe - ankle
    foot = np.arctan2(d[:, 1], d[:, 0]) + tilt
    return toe - length * np.stack([np.cos(foot), np.sin(foot)], axis=-1)


def _end_sites(root) -> dict:
    """Joint name -> its End Site offset (BVH units), for joints without children."""
    out, stack = {}, [root]
    while stack:
        joint = stack.pop()
        if joint.Children:
            stack.extend(joint.Children)
        elif getattr(joint, "EndSite", None) is not None:
            out[joint.Name] = joint.EndSite
    return out


def bvh_unit(leg: float) -> tuple[str, float]:
    """The BVH's length unit from its hip-to-ankle distance ``leg`` (in file units):
    ``(name, metres per unit)``. BVH files come in metres, centimetres, millimetres or
    inches; an adult's leg is about 0.8 m. Inches are taken where centimetres would make
    the leg shorter than 0.4 m (a toddler's) and inches an adult's."""
    if leg < 5:
        return "m", 1.0
    if leg >= 500:
        return "mm", 0.001
    if leg * 0.01 < 0.4 and 0.55 <= leg * 0.0254 <= 1.2:
        return "in", 0.0254
    return "cm", 0.01


@contextlib.contextmanager
def _consistent_frame_count(path):
    """The BVH to read: ``path`` itself, or where its ``Frames:`` line promises more rows
    than it holds (bvhio then never returns), a temporary copy that declares the rows
    present. Yields ``(path to read, (declared, present) or None)``."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        yield path, None  # the reader says what is wrong
        return
    head, sep, motion = text.partition("MOTION")
    match = re.search(r"Frames:\s*(\d+)", motion)
    time_line = re.search(r"Frame Time:[^\n]*\n", motion)
    if not (sep and match and time_line):
        yield path, None
        return
    rows = [r for r in motion[time_line.end() :].splitlines() if r.strip()]
    declared = int(match.group(1))
    if declared <= len(rows):
        yield path, None
        return
    fixed = head + sep + motion[: match.start(1)] + str(len(rows)) + motion[match.end(1) :]
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / Path(path).name
        copy.write_text(fixed, encoding="utf-8")
        yield copy, (declared, len(rows))
