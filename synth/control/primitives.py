"""A captured motion as the paper's primitive point-to-point movements.

Per step the common knots are the phase boundaries (TO, SS, L; DS carried as one
movement) and, inside SS, the frames where the swing shank's and the swing thigh's
velocities change sign: five movements per step. Each DOF is then split further
where its own velocity changes sign inside a movement, so that no velocity changes
sign inside a primitive movement. A motion that is not a gait is split by the
velocity sign changes alone.
"""

from __future__ import annotations

import hashlib
import itertools
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import runs, swing_side

# A velocity sign change counts only once |v| has passed this on both sides.
MIN_SPEED_RADPS = 0.05
MIN_SPEED_FRACTION = 0.02


@dataclass(frozen=True)
class PrimitiveMovement:
    """One DOF's movement between two knots, with its boundary states.

    ``i0``/``i1`` are the knot frames (inclusive; consecutive movements share a knot).
    ``phase`` is the gait phase at ``i0`` (``""`` for a motion that is not a gait),
    ``side`` the swing leg (``""`` in DS), ``step`` the index of the SS run the
    movement belongs to or follows (-1 before the first), ``part`` its place in its
    phase run.
    """

    dof: str
    phase: str
    side: str
    step: int
    part: int
    i0: int
    i1: int
    t0_s: float
    t1_s: float
    q0_rad: float
    v0_radps: float
    qf_rad: float
    vf_radps: float


def velocity_sign_changes(v: np.ndarray, a: int, b: int, *, min_speed_radps: float) -> list[int]:
    """Frames in ``(a, b)`` where ``v`` changes sign, with a dead band.

    The sign is only read where ``|v| > min_speed_radps``; a change between two such
    frames is placed at the frame of smallest ``|v|`` between them.
    """
    seg = np.asarray(v[a:b], dtype=float)
    strong = np.flatnonzero(np.abs(seg) > min_speed_radps)
    out = []
    for j, k in itertools.pairwise(strong):
        if np.sign(seg[j]) != np.sign(seg[k]):
            out.append(a + j + int(np.argmin(np.abs(seg[j : k + 1]))))
    return [x for x in out if a < x < b]


def _add_knots(knots: set[int], candidates, *, min_frames: int) -> None:
    for c in candidates:
        if all(abs(c - k) >= min_frames for k in knots):
            knots.add(int(c))


def common_knots(motion: Motion, velocity: np.ndarray, *, min_frames: int = 3) -> list[int]:
    """Knot frames shared by every DOF: phase boundaries and the SS splits."""
    n = motion.n_frames
    knots = {0, n - 1}
    phase = np.asarray(motion.phase)
    if not np.any(phase != ""):
        return sorted(knots)
    pieces = runs(phase)
    knots.update(a for _, a, _ in pieces[1:])
    side = swing_side(motion)
    for label, a, b in pieces:
        if label != "SS" or side[a] not in ("l", "r"):
            continue
        for seg in (f"shank_{side[a]}", f"thigh_{side[a]}"):
            v = velocity[:, SEGMENTS.index(seg)]
            _add_knots(
                knots,
                velocity_sign_changes(v, a, b, min_speed_radps=_dead_band(v)),
                min_frames=min_frames,
            )
    return sorted(knots)


def _dead_band(v: np.ndarray) -> float:
    return max(MIN_SPEED_RADPS, MIN_SPEED_FRACTION * float(np.percentile(np.abs(v), 95)))


def motion_key(motion: Motion) -> bytes:
    """A digest of what a motion's primitive movements and edits depend on: its times,
    hip, angles, contacts, phases, ground and skeleton."""
    h = hashlib.blake2b(digest_size=16)
    for arr in (motion.time_s, motion.hip_xy_m, motion.angles_rad):
        h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    for arr in (motion.contact, motion.phase):
        h.update(b"-" if arr is None else np.asarray(arr).astype(str).tobytes())
    h.update(repr((motion.ground_height_m, motion.skeleton)).encode())
    return h.digest()


#: The movements of the last few motions asked for (the studio re-edits one motion).
_KEPT = 8
_CACHE: OrderedDict[tuple, dict[str, tuple[PrimitiveMovement, ...]]] = OrderedDict()


def primitive_movements(
    motion: Motion, *, min_frames: int = 3, dofs=SEGMENTS
) -> dict[str, list[PrimitiveMovement]]:
    """Every DOF's primitive movements, in time order (those of a motion asked for
    before, with equal content, are handed out again, as new lists).

    Parameters
    ----------
    motion : Motion
        With ``phase`` and ``contact`` for a gait (else split by velocity alone).
    min_frames : int
        Knots closer than this to another are not added.

    Returns
    -------
    dict dof -> list of PrimitiveMovement
        Consecutive movements share their knot; together they cover the clip.
    """
    key = (motion_key(motion), min_frames, tuple(dofs))
    if key not in _CACHE:
        _CACHE[key] = {d: tuple(v) for d, v in _movements(motion, min_frames, dofs).items()}
        while len(_CACHE) > _KEPT:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return {d: list(v) for d, v in _CACHE[key].items()}


def _movements(motion: Motion, min_frames: int, dofs) -> dict[str, list[PrimitiveMovement]]:
    t = motion.time_s
    velocity = np.gradient(motion.angles_rad, t, axis=0)
    shared = common_knots(motion, velocity, min_frames=min_frames)
    phase = np.asarray(motion.phase)
    side = swing_side(motion) if np.any(phase != "") else np.full(len(t), "")
    ss_starts = [a for label, a, _ in runs(phase) if label == "SS"]
    out = {}
    for dof in dofs:
        j = SEGMENTS.index(dof)
        v = velocity[:, j]
        knots = set(shared)
        band = _dead_band(v)
        for a, b in itertools.pairwise(shared):
            _add_knots(
                knots, velocity_sign_changes(v, a, b, min_speed_radps=band), min_frames=min_frames
            )
        ordered = sorted(knots)
        moves, part, last_phase = [], 0, None
        for a, b in itertools.pairwise(ordered):
            label = str(phase[a])
            part = part + 1 if label == last_phase and label else 0
            last_phase = label
            # a TO leads into the next SS: it belongs to that step
            step = int(np.searchsorted(ss_starts, a, side="right")) - (label != "TO")
            moves.append(
                PrimitiveMovement(
                    dof=dof,
                    phase=label,
                    side=str(side[a]) if label in ("TO", "SS", "L") else "",
                    step=step,
                    part=part,
                    i0=a,
                    i1=b,
                    t0_s=float(t[a]),
                    t1_s=float(t[b]),
                    q0_rad=float(motion.angles_rad[a, j]),
                    v0_radps=float(v[a]),
                    qf_rad=float(motion.angles_rad[b, j]),
                    vf_radps=float(v[b]),
                )
            )
        out[dof] = moves
    return out


def knots_of(movements: list[PrimitiveMovement]) -> np.ndarray:
    """The knot frames of one DOF's movements, ``(n_movements + 1,)`` int."""
    return np.array([movements[0].i0, *(m.i1 for m in movements)], dtype=int)
