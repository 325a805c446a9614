"""Swing-foot clearance by motion displacement (the paper's Fig. 2).

For each step whose swing toe or heel comes closer to the ground than the wanted
clearance during SS, the boundary states of the swing leg's SS sub-movements (the
knots inside SS of its thigh, shank and foot) are displaced; the SS start and end,
and every other DOF and movement, keep their states (next to an SS edge that is
itself lower than the clearance, the wanted clearance ramps up over a few frames). The displacement direction is
the minimum-norm one (smallest angle change over the swing) whose linearised sole
lift gives the clearance within the declared ``Δu`` bounds; its size is then found
by bisection on the true (nonlinear) clearance.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from pipeline import SEGMENTS, Motion, forward_kinematics
from pipeline.phases import contact_points, runs, swing_side

from .displacement import EditInfeasible, PulseShape, displacement_operator
from .primitives import PrimitiveMovement, knots_of

LEG = ("thigh", "shank", "foot")
MIN_SPLIT_FRAMES = 2
#: Times a targeted SS whose lift the knots cannot give is refined (its movements halved).
REFINEMENTS = 2
#: Weights of the joint-angle change the displacement minimises, relative to the knee's:
#: the lift comes first from knee flexion (the main source of swing toe clearance),
#: then from the hip, least from the ankle.
HIP_WEIGHT = 2.0
ANKLE_WEIGHT = 3.0


@dataclass(frozen=True)
class DisplacementBounds:
    """Declared bounds of the control change: ``|Δu| ≤ du_max``, ``|Δu̇| ≤ du_rate_max``."""

    du_max_radps2: float = 400.0
    du_rate_max_radps3: float = 40000.0
    max_change_rad: float = 0.2


def sole_lift_jacobian(angles_rad: np.ndarray, skeleton, side: str) -> dict[str, np.ndarray]:
    """``∂y/∂(thigh, shank, foot)`` of the toe and the heel, ``(n_frames, 3)`` m/rad each."""
    th, sh, ft = (angles_rad[:, SEGMENTS.index(f"{k}_{side}")] for k in LEG)
    lth, lsh = skeleton.length(f"thigh_{side}"), skeleton.length(f"shank_{side}")
    lft = skeleton.length(f"foot_{side}")
    ax, ay = skeleton.ankle_in_foot_m
    heel_foot = -(np.cos(ft) * ax - np.sin(ft) * ay)
    heel = np.stack([lth * np.cos(th), lsh * np.cos(sh), heel_foot], axis=-1)
    toe = heel.copy()
    toe[:, 2] += lft * np.cos(ft)
    return {"toe": toe, "heel": heel}


@dataclass(frozen=True)
class SwingEdit:
    """What one step's clearance edit did."""

    side: str
    step: int
    frames: tuple[int, int]
    knots: dict
    scale: float
    clearance_before_m: float
    clearance_after_m: float
    du_max_radps2: float
    du_rate_max_radps3: float
    solve_time_s: float


def sole_heights_m(angles_rad, hip_xy_m, skeleton, side: str, frames) -> np.ndarray:
    """Height of the lower of heel and toe of ``side`` on ``frames``, ``(len(frames),)`` m."""
    pts = forward_kinematics(angles_rad[frames], hip_xy_m[frames], skeleton)
    return np.minimum(pts[f"toe_{side}"][:, 1], pts[f"heel_{side}"][:, 1])


def _lowest_frame(angles, hip, skeleton, side, frames) -> int:
    return int(frames[np.argmin(sole_heights_m(angles, hip, skeleton, side, frames))])


def _sole_clearance(angles, hip, skeleton, side, frames) -> float:
    return float(sole_heights_m(angles, hip, skeleton, side, frames).min())


def clear_swings(
    motion: Motion,
    movements: dict[str, list[PrimitiveMovement]],
    *,
    clearance_m: float,
    shape: PulseShape | None = None,
    bounds: DisplacementBounds | None = None,
    lift_s: float = 1.0 / 30.0,
    keep_clip_ends: bool = False,
) -> tuple[np.ndarray, list[SwingEdit]]:
    """Displace the swing legs' SS knots until every swing sole clears ``clearance_m``.

    Parameters
    ----------
    motion : Motion
        A gait with phases and contacts.
    movements : dict dof -> list of PrimitiveMovement
        From :func:`synth.primitives.primitive_movements` of ``motion``.
    clearance_m : float
        Wanted height of the swing toe and heel above the ground through SS.
    lift_s : float
        Next to a kept end of the displaced span (the foot still bearing, or an SS
        edge with no TO / L beside it) lower than ``clearance_m``, the wanted clearance
        ramps from that height to ``clearance_m`` over this time (two frames at 60 fps:
        a toe leaves the floor at ~0.5 m/s); elsewhere in SS it is ``clearance_m``.
    keep_clip_ends : bool
        Keep the states of the clip's first and last frames too (a piece that other
        motion joins at both ends); by default a swing cut by a clip end may move there.

    Returns
    -------
    angles : (n_frames, 7) float, rad
        The edited segment angles.
    edits : list of SwingEdit
        One per step that needed an edit.

    Raises
    ------
    EditInfeasible
        When no displacement within the bounds gives the clearance.
    """
    shape = shape or PulseShape()
    bounds = bounds or DisplacementBounds()
    angles = motion.angles_rad.copy()
    hip = motion.hip_xy_m
    t = motion.time_s
    n = motion.n_frames
    ground = motion.ground_height_m
    side_of = swing_side(motion)
    edits = []
    step = -1
    phase_runs = runs(np.asarray(motion.phase))
    bearing = {
        k: np.isfinite(v[:, 0])
        for k, v in contact_points(
            motion.points(), motion.contact, ground_m=motion.ground_height_m
        ).items()
    }
    for r, (label, a, b) in enumerate(phase_runs):
        if label != "SS":
            continue
        step += 1
        side = str(side_of[a])
        if side not in ("l", "r"):
            continue
        end = min(b, n - 1)
        ss = np.arange(a, b)
        before = _sole_clearance(angles, hip, motion.skeleton, side, ss) - ground
        if before >= clearance_m:
            continue
        started = time.perf_counter()
        # the displaced span: the swing leg from the last frame its foot bears on the
        # ground in TO to the first in L; those keep their states (so no planted foot
        # moves), the SS start and end move with the lift
        lo = phase_runs[r - 1][1] if r > 0 and phase_runs[r - 1][0] == "TO" else a
        hi = (
            min(phase_runs[r + 1][2], n - 1)
            if r + 1 < len(phase_runs) and (phase_runs[r + 1][0] == "L")
            else end
        )
        bears = np.flatnonzero(bearing[side])
        lo = int(max((f for f in bears if lo <= f <= a), default=lo))
        hi = int(min((f for f in bears if end <= f <= hi), default=hi))
        lo_kept, hi_kept = lo > 0 or keep_clip_ends, hi < n - 1 or keep_clip_ends
        frames = np.arange(lo + 1 if lo_kept else lo, hi if hi_kept else hi + 1)
        low_now = sole_heights_m(angles, hip, motion.skeleton, side, frames) - ground
        in_ss = (frames >= a) & (frames < b)
        # through SS the wanted clearance; in TO and L no foot point lower than it was
        # (so no frame comes to bear that did not, and the stance skate stays as it was)
        target = np.where(in_ss, clearance_m, low_now)
        # near an end of the span that stays (the foot still bearing, or the SS edge
        # itself when no TO / L is beside it) and is lower than the clearance, the wanted
        # clearance ramps up from its height over ``lift_s``
        for edge, fixed in ((lo, lo_kept), (hi, hi_kept)):
            height = _sole_clearance(angles, hip, motion.skeleton, side, [edge]) - ground
            if fixed and height < clearance_m:
                share = np.minimum(np.abs(t[frames] - t[edge]) / lift_s + 1e-9, 1.0)
                ramp = height + (clearance_m - height) * share
                target = np.where(in_ss, np.minimum(target, ramp), target)
        # knots: the sub-movement knots inside SS, one at the lowest frame if none is
        # near it, and more where the lift cannot be met between the knots so far
        splits = [_lowest_frame(angles, hip, motion.skeleton, side, frames[in_ss])]
        for refinement in range(REFINEMENTS + 1):
            ops, free = _swing_operators(
                t, movements, side, lo, hi, n, splits, shape, keep_clip_ends=keep_clip_ends
            )
            x, scale = _design_and_scale(
                motion, angles, side, frames, ops, free, target_m=target, bounds=bounds
            )
            if x is not None:
                break
            # too stiff: every sub-movement long enough is split in two
            knots = np.unique(np.concatenate([op.knots for op in ops.values()]))
            halves = [
                (k0 + k1) // 2
                for k0, k1 in itertools.pairwise(knots)
                if k1 - k0 > 2 * MIN_SPLIT_FRAMES
            ]
            if refinement == REFINEMENTS or not halves:
                raise EditInfeasible(
                    f"no swing posture within the bounds gives {clearance_m:g} m clearance "
                    f"to the {side} foot at {t[a]:.2f} s"
                )
            splits += halves
        used_u, used_rate = 0.0, 0.0
        knot_report = {}
        for dof, op in ops.items():
            full = np.zeros(op.dq.shape[1])
            full[free[dof]] = scale * x[dof]
            angles[:, SEGMENTS.index(dof)] += op.dq @ full
            u, rate = op.bounds_used(full)
            used_u, used_rate = max(used_u, u), max(used_rate, rate)
            knot_report[dof] = [
                {
                    "frame": int(kn),
                    "free": bool(2 * i in free[dof]),
                    "dq_rad": float(full[2 * i]),
                    "dv_radps": float(full[2 * i + 1]),
                }
                for i, kn in enumerate(op.knots)
            ]
        after = _sole_clearance(angles, hip, motion.skeleton, side, frames) - ground
        if used_u > bounds.du_max_radps2 * (1 + 1e-9) or used_rate > bounds.du_rate_max_radps3 * (
            1 + 1e-9
        ):
            raise EditInfeasible(
                f"clearance {clearance_m:g} m in the {side} swing at {t[a]:.2f} s needs "
                f"|Δu| {used_u:.0f} rad/s², |Δu̇| {used_rate:.0f} rad/s³, over the bounds"
            )
        edits.append(
            SwingEdit(
                side=side,
                step=step,
                frames=(int(a), int(b)),
                knots=knot_report,
                scale=float(scale),
                clearance_before_m=before,
                clearance_after_m=after,
                du_max_radps2=used_u,
                du_rate_max_radps3=used_rate,
                solve_time_s=time.perf_counter() - started,
            )
        )
    return angles, edits


def _swing_operators(t, movements, side, a, end, n, splits, shape, *, keep_clip_ends):
    """Per swing-leg DOF its displacement operator over SS and the columns that may move."""
    ops, free = {}, {}
    for k in LEG:
        dof = f"{k}_{side}"
        knots = knots_of(movements[dof])
        span = knots[(knots >= a) & (knots <= end)]
        for frame in splits:
            inner = span[(span > a) & (span < end)]
            if not np.any(np.abs(inner - frame) <= MIN_SPLIT_FRAMES):
                span = np.r_[span, frame]
        span = np.unique(np.r_[a, span, end])
        op = displacement_operator(t, span, shape=shape)
        fixed_ends = [
            i for i, kn in enumerate(span) if kn in (a, end) and (keep_clip_ends or 0 < kn < n - 1)
        ]
        cols = [c for i in range(len(span)) if i not in fixed_ends for c in (2 * i, 2 * i + 1)]
        ops[dof], free[dof] = op, np.array(cols, dtype=int)
    return ops, free


def min_norm_qp(hess: np.ndarray, upper: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, bool]:
    """``min xᵀ H x`` subject to ``upper @ x <= limit``; returns ``(x, feasible)``.

    Solved with SLSQP on a problem scaled to unit diagonal and unit constraint rows.
    """
    nx = hess.shape[0]
    scale = 1.0 / np.sqrt(np.maximum(np.diag(hess), 1e-12 * max(np.diag(hess).max(), 1e-300)))
    h = hess * scale[:, None] * scale[None, :] + 1e-9 * np.eye(nx)
    g = upper * scale[None, :]
    norm = np.linalg.norm(g, axis=1)
    keep = norm > 0
    g, lim = g[keep] / norm[keep, None], limit[keep] / norm[keep]
    if np.any(limit[~keep] < 0):
        return np.zeros(nx), False
    result = minimize(
        lambda y: y @ h @ y,
        np.zeros(nx),
        jac=lambda y: 2 * h @ y,
        constraints=[{"type": "ineq", "fun": lambda y: lim - g @ y, "jac": lambda y: -g}],
        method="SLSQP",
        options={"maxiter": 500, "ftol": 1e-14},
    )
    y = result.x
    return scale * y, bool(np.all(g @ y - lim <= 1e-7))


def _design_and_scale(motion, angles, side, frames, ops, free, *, target_m, bounds):
    """Minimum-norm knot displacement for the linearised lift, then its bisected scale.

    Returns ``(x, scale)``, or ``(None, 0)`` when the lift cannot be met with these knots.
    """
    dofs = list(ops)
    sizes = [len(free[d]) for d in dofs]
    offsets = np.r_[0, np.cumsum(sizes)]
    nx = int(offsets[-1])
    jac = sole_lift_jacobian(angles[frames], motion.skeleton, side)
    pts = forward_kinematics(angles[frames], motion.hip_xy_m[frames], motion.skeleton)
    span = slice(int(ops[dofs[0]].knots[0]), int(ops[dofs[0]].knots[-1]) + 1)
    lift_rows, need = [], []
    q_rows = np.zeros((0, nx))
    amp_rows, rate_rows = [], []
    blocks = {}
    for i, d in enumerate(dofs):
        block = np.zeros((ops[d].dq.shape[0], nx))
        block[:, offsets[i] : offsets[i + 1]] = ops[d].dq[:, free[d]]
        blocks[d] = block
        q_rows = np.vstack([q_rows, block[span]])
        amp = np.zeros((ops[d].amplitudes.shape[0], nx))
        amp[:, offsets[i] : offsets[i + 1]] = ops[d].amplitudes[:, free[d]]
        amp_rows.append(amp)
        rate_rows.append(amp / ops[d].ramp_s[:, None])
    for p in ("toe", "heel"):
        lift = sum(jac[p][:, i, None] * blocks[d][frames] for i, d in enumerate(dofs))
        lift_rows.append(lift)
        need.append(target_m + motion.ground_height_m - pts[f"{p}_{side}"][:, 1])
    lift, need = np.vstack(lift_rows), np.concatenate(need)
    amp, rate = np.vstack(amp_rows), np.vstack(rate_rows)
    # the angle change is measured in joint angles, as an animator would: hip (Δthigh),
    # knee (Δthigh - Δshank) and ankle (Δfoot - Δshank), hip and ankle weighted up: the
    # lift comes mostly from more knee flexion, then from the hip
    th, sh, ft = (blocks[d][span] for d in dofs)
    joints = np.vstack([HIP_WEIGHT * th, th - sh, ANKLE_WEIGHT * (ft - sh)])
    hess = joints.T @ joints
    upper = np.vstack([-lift, amp, -amp, rate, -rate, q_rows, -q_rows])
    limit = np.concatenate(
        [
            -need,
            np.full(2 * len(amp), bounds.du_max_radps2),
            np.full(2 * len(rate), bounds.du_rate_max_radps3),
            np.full(2 * len(q_rows), bounds.max_change_rad),
        ]
    )
    x, ok = min_norm_qp(hess, upper, limit)
    t0 = motion.time_s[frames[0]]
    if not ok:
        return None, 0.0

    def margin(scale: float) -> float:
        trial = angles.copy()
        for d in dofs:
            trial[:, SEGMENTS.index(d)] += scale * (blocks[d] @ x)
        low = sole_heights_m(trial, motion.hip_xy_m, motion.skeleton, side, frames)
        return float(np.min(low - motion.ground_height_m - target_m))

    lo, hi = 0.0, 1.0
    while margin(hi) < 0:
        lo, hi = hi, hi * 1.25
        if hi > 2.0:
            raise EditInfeasible(
                f"clearance {target_m.max():g} m for the {side} foot at {t0:.2f} s is not reached "
                "by scaling the displacement"
            )
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if margin(mid) < 0 else (lo, mid)
    return {d: x[offsets[i] : offsets[i + 1]] for i, d in enumerate(dofs)}, hi
