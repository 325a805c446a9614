"""Where each DOF's model holds: its phases, and its control intervals inside them.

A leg DOF is in the gait phase of the frame (``DS``, or ``TO``/``SS``/``L``) and, outside
double support, in the *swing* or *stance* role (the swing leg is the one off the
ground in SS, the rear leg in TO, the front leg in L). The trunk has the phase only.
A motion that is not a gait (a leg that never leaves the ground or never lands, as a
swing from a fixed hip) is one phase, ``all``.
"""

from __future__ import annotations

import itertools

import numpy as np

from pipeline import Motion
from pipeline.core.phases import runs, swing_side


def is_gait(motion: Motion) -> bool:
    """Both feet both stand and swing somewhere in the clip."""
    if motion.contact is None or motion.phase is None:
        return False
    c = np.asarray(motion.contact)
    return bool(np.all(c.max(axis=0) == 1) and np.all(c.min(axis=0) == 0))


def phase_labels(motion: Motion, dofs, *, gait: bool) -> dict[str, np.ndarray]:
    """Per DOF, ``(n_frames,)`` str: the phase key of every frame (``""`` = unknown).

    Keys are ``all``; ``DS``, ``TO``, ``SS``, ``L`` (trunk); and ``DS`` or
    ``<phase>:swing`` / ``<phase>:stance`` (legs).
    """
    n = len(motion.time_s)
    if not gait:
        return {dof: np.full(n, "all", dtype="<U10") for dof in dofs}
    phase = np.asarray(motion.phase).astype("<U10")
    side = swing_side(motion)
    out = {}
    for dof in dofs:
        if dof == "trunk":
            out[dof] = phase
            continue
        role = np.where(np.char.find(side, dof[-1]) >= 0, ":swing", ":stance")
        labels = np.char.add(phase, role)
        labels[phase == "DS"] = "DS"
        labels[phase == ""] = ""
        out[dof] = labels
    return out


def _mid_jump(second_diff: np.ndarray, cut: int, a: int, b: int) -> int:
    """The frame of ``cut - 1 .. cut + 1`` that sits mid-way in the jump of ``q̈``.

    A control switch at frame ``k`` leaves ``q̈`` samples ``A, (A + B)/2, B`` at
    ``k - 1, k, k + 1`` in the second difference of ``q``, so ``k`` is the frame whose
    value is closest to the mean of its neighbours.
    """
    best, best_gap = cut, np.inf
    for k in (cut - 1, cut, cut + 1):
        if a < k < b - 1:
            gap = abs(second_diff[k] - 0.5 * (second_diff[k - 1] + second_diff[k + 1]))
            if gap < best_gap:
                best, best_gap = k, gap
    return best


def control_intervals(
    q_ddot: np.ndarray, labels: np.ndarray, *, min_frames: int, q: np.ndarray | None = None
) -> list[tuple[str, int, int]]:
    """Control intervals ``(label, a, b)``: the segments between sign changes of
    ``q_ddot`` inside each phase run, over which identification takes a constant
    control level (not the paper's primitive movements, which split at sign changes
    of ``q_dot``: :func:`synth.control.primitives.primitive_movements`).

    ``q_ddot`` : (n_frames,) float. With the angle ``q`` : (n_frames,) given, each cut is
    moved (by at most a frame) to the middle of the jump in ``q``'s second difference,
    where a switch of a piecewise-constant control lies. Segments shorter than
    ``min_frames`` are merged into the previous one of the run (or the next, at a run's
    start); runs shorter than ``min_frames`` stay whole.
    """
    second = None if q is None else np.gradient(np.gradient(np.asarray(q, float)))
    out = []
    for label, a, b in runs(labels):
        if not label:
            continue
        sign = np.sign(q_ddot[a:b])
        cuts = [a + int(i) + 1 for i in np.flatnonzero(sign[1:] * sign[:-1] < 0)]
        if second is not None:
            cuts = sorted({_mid_jump(second, c, a, b) for c in cuts})
        bounds = [a, *cuts, b]
        merged = [a]
        for x in bounds[1:]:
            if x - merged[-1] < min_frames and x != b:
                continue
            if x == b and x - merged[-1] < min_frames and len(merged) > 1:
                merged[-1] = b
                continue
            merged.append(x)
        out.extend((label, s, e) for s, e in itertools.pairwise(merged))
    return out
