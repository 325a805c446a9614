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
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline import SEGMENTS, Motion, forward_kinematics
from pipeline.phases import contact_points, runs, swing_side

from .displacement import PulseShape, displacement_operator
from .edit_bounds import DisplacementBounds, edit_bounds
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
#: The lift keeps the knee above this hyperextension (deg), or within ``KNEE_SLACK_DEG``
#: of the motion's own where that is lower (inside the edit's check of 5 / 0.5 deg).
KNEE_LIMIT_DEG = 4.9
KNEE_SLACK_DEG = 0.4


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
    """What one step's clearance edit did.

    ``reached``: the swing clears ``wanted_m``; if not, it is lifted as far as the
    bounds allow (``clearance_after_m``), and ``needs`` holds the ``Δu`` bounds the full
    lift (its least angle change) would use: the largest (``du_max_radps2``,
    ``du_rate_max_radps3``) and ``per_dof``, each DOF's use and its bound (None: no lift
    reaches it within the angle-change bound).
    """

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
    wanted_m: float = 0.0
    reached: bool = True
    needs: dict | None = None
    used: dict | None = None  # per DOF (|Δu|, |Δu̇|) of the lift made

    def shortfall(self, time_s: np.ndarray) -> str:
        """One line on a swing that does not reach its clearance: per DOF the bound the
        full lift would need where it is over the DOF's bound."""
        return (
            f"the {self.side} swing at {time_s[self.frames[0]]:.2f} s (step {self.step}) "
            f"reaches {1000 * self.clearance_after_m:.1f} mm of the {1000 * self.wanted_m:.0f} "
            f"mm clearance within the bounds; {needs_text(self.needs)}"
        )


def needs_text(needs: dict | None) -> str:
    """What a full lift would need, per DOF over its bound: ``it would need |Δu| shank_l
    212 (bound 99) rad/s², |Δu̇| ...``."""
    if not needs:
        return "no Δu bound reaches it within the angle-change bound"
    parts = []
    for key, sym, unit in (
        ("du_max_radps2", "|Δu|", "rad/s²"),
        ("du_rate_max_radps3", "|Δu̇|", "rad/s³"),
    ):
        over = [
            f"{dof} {n[key]:.0f} (bound {n['bound_' + key]:.0f})"
            for dof, n in needs.get("per_dof", {}).items()
            if n[key] > n["bound_" + key] * (1 + 1e-9)
        ]
        if over:
            parts.append(f"{sym} {', '.join(over)} {unit}")
    if not parts:  # over no single bound (the lift fell between the bisection's steps)
        parts.append(
            f"|Δu| {needs['du_max_radps2']:.0f} rad/s², |Δu̇| {needs['du_rate_max_radps3']:.0f} rad/s³"
        )
    return "it would need " + "; ".join(parts)


#: The shortest ramp from a swing's edge to the clearance, s: two frames at 60 fps (a toe
#: leaves the floor at ~0.5 m/s, 2 cm in 40 ms).
MIN_RAMP_S = 1.0 / 30.0


def ramp_times_s(motion: Motion, *, clearance_m: float) -> tuple[float, float]:
    """How long the clip's own swing soles take to rise to ``clearance_m`` after SS
    starts and to come down from it before SS ends, s: medians over the swings that
    reach it and are not cut by the clip (at least :data:`MIN_RAMP_S`)."""
    side_of = swing_side(motion)
    t = motion.time_s
    up, down = [], []
    for label, a, b in runs(np.asarray(motion.phase)):
        side = str(side_of[a])
        if label != "SS" or side not in ("l", "r"):
            continue
        frames = np.arange(a, b)
        heights = (
            sole_heights_m(motion.angles_rad, motion.hip_xy_m, motion.skeleton, side, frames)
            - motion.ground_height_m
        )
        clear = np.flatnonzero(heights >= clearance_m)
        if clear.size and a > 0:
            up.append(t[frames[clear[0]]] - t[a])
        if clear.size and b < motion.n_frames:
            down.append(t[b - 1] - t[frames[clear[-1]]])
    return tuple(max(MIN_RAMP_S, float(np.median(v))) if v else MIN_RAMP_S for v in (up, down))


def sole_heights_m(angles_rad, hip_xy_m, skeleton, side: str, frames) -> np.ndarray:
    """Height of the lower of heel and toe of ``side`` on ``frames``, ``(len(frames),)`` m
    (the heights of :func:`pipeline.forward_kinematics`, that side's alone)."""
    q = np.asarray(angles_rad, dtype=float)[frames]
    th, sh, ft = (q[:, SEGMENTS.index(f"{k}_{side}")] for k in LEG)
    ax, ay = skeleton.ankle_in_foot_m
    ankle = (
        np.asarray(hip_xy_m, dtype=float)[frames, 1]
        + skeleton.length(f"thigh_{side}") * np.sin(th)
        + skeleton.length(f"shank_{side}") * np.sin(sh)
    )
    heel = ankle - (np.sin(ft) * ax + np.cos(ft) * ay)
    toe = heel + skeleton.length(f"foot_{side}") * np.sin(ft)
    return np.minimum(toe, heel)


def _lowest_frame(angles, hip, skeleton, side, frames) -> int:
    return int(frames[np.argmin(sole_heights_m(angles, hip, skeleton, side, frames))])


def clear_swings(
    motion: Motion,
    movements: dict[str, list[PrimitiveMovement]],
    *,
    clearance_m: float,
    shape: PulseShape | None = None,
    bounds: DisplacementBounds | None = None,
    lift_s: tuple[float, float] | None = None,
    keep_clip_ends: bool = False,
) -> tuple[np.ndarray, list[SwingEdit]]:
    """Displace the swing legs' SS knots until every swing sole clears ``clearance_m``,
    or as far as the bounds allow.

    Parameters
    ----------
    motion : Motion
        A gait with phases and contacts.
    movements : dict dof -> list of PrimitiveMovement
        From :func:`synth.primitives.primitive_movements` of ``motion``.
    clearance_m : float
        Wanted height of the swing toe and heel above the ground through SS.
    bounds : DisplacementBounds, optional
        Per DOF ``|Δu|``, ``|Δu̇|`` bounds; default the capture's own peaks
        (:func:`synth.edit_bounds.edit_bounds` without a model).
    lift_s : (take-off, landing) float, s, optional
        Next to a kept end of the displaced span (the foot still bearing, or an SS
        edge with no TO / L beside it) lower than ``clearance_m``, the wanted clearance
        ramps from that height to ``clearance_m`` over this time after a take-off and
        before a landing; elsewhere in SS it is ``clearance_m``. Default: the clip's own
        (:func:`ramp_times_s`).
    keep_clip_ends : bool
        Keep the states of the clip's first and last frames too (a piece that other
        motion joins at both ends); by default a swing cut by a clip end may move there.

    Returns
    -------
    angles : (n_frames, 7) float, rad
        The edited segment angles.
    edits : list of SwingEdit
        One per step that needed an edit; a swing the bounds cannot lift to
        ``clearance_m`` is lifted as far as they allow (``reached`` False).
    """
    shape = shape or PulseShape()
    bounds = bounds or edit_bounds(motion)
    lift_s = lift_s or ramp_times_s(motion, clearance_m=clearance_m)
    angles = motion.angles_rad.copy()
    side_of = swing_side(motion)
    edits = []
    phase_runs = runs(np.asarray(motion.phase))
    bearing = {
        k: np.isfinite(v[:, 0])
        for k, v in contact_points(
            motion.points(), motion.contact, ground_m=motion.ground_height_m
        ).items()
    }
    ss_runs = [r for r, (label, _, _) in enumerate(phase_runs) if label == "SS"]
    for step, r in enumerate(ss_runs):
        side = str(side_of[phase_runs[r][1]])
        if side not in ("l", "r"):
            continue
        swing = _Swing.of(
            motion,
            angles,
            phase_runs,
            r,
            bearing[side],
            side=side,
            step=step,
            keep_clip_ends=keep_clip_ends,
            lift_s=lift_s,
            shape=shape,
        )
        swing = replace(swing, before_m=swing.clearance_m(angles, clearance_m))
        if swing.before_m >= clearance_m:
            continue
        started = time.perf_counter()
        solved = swing.solve(movements, clearance_m, bounds)
        needs = None
        if solved is None:
            solved = swing.highest(movements, clearance_m, bounds)
            needs = swing.least_needs(movements, clearance_m, bounds)
        if solved is not None:
            angles = solved.apply(angles)
        after = swing.clearance_m(angles, clearance_m)
        edits.append(
            SwingEdit(
                side=side,
                step=step,
                frames=(swing.a, swing.b),
                knots=solved.knot_report() if solved is not None else {},
                scale=solved.scale if solved is not None else 0.0,
                clearance_before_m=swing.before_m,
                clearance_after_m=after,
                du_max_radps2=solved.used_u if solved is not None else 0.0,
                du_rate_max_radps3=solved.used_rate if solved is not None else 0.0,
                solve_time_s=time.perf_counter() - started,
                wanted_m=clearance_m,
                reached=after >= clearance_m - 1e-6,
                needs=needs,
                used={d: (u, r) for d, u, r in solved.used} if solved is not None else None,
            )
        )
    return angles, edits


@dataclass(frozen=True)
class _Lift:
    """A solved knot displacement of one swing leg."""

    ops: dict
    free: dict
    x: dict
    scale: float
    used_u: float
    used_rate: float
    used: tuple = ()  # ((dof, |Δu|, |Δu̇|), ...)

    def needs(self, bounds: DisplacementBounds) -> dict:
        """This lift's use of the bounds: the largest and, per DOF, its use and bound."""
        return {
            "du_max_radps2": self.used_u,
            "du_rate_max_radps3": self.used_rate,
            "per_dof": {
                d: {
                    "du_max_radps2": u,
                    "du_rate_max_radps3": r,
                    "bound_du_max_radps2": bounds.of(d)[0],
                    "bound_du_rate_max_radps3": bounds.of(d)[1],
                }
                for d, u, r in self.used
            },
        }

    def full(self, dof: str) -> np.ndarray:
        out = np.zeros(self.ops[dof].dq.shape[1])
        out[self.free[dof]] = self.scale * self.x[dof]
        return out

    def apply(self, angles: np.ndarray) -> np.ndarray:
        out = angles.copy()
        for dof, op in self.ops.items():
            out[:, SEGMENTS.index(dof)] += op.dq @ self.full(dof)
        return out

    def knot_report(self) -> dict:
        report = {}
        for dof, op in self.ops.items():
            full = self.full(dof)
            report[dof] = [
                {
                    "frame": int(kn),
                    "free": bool(2 * i in self.free[dof]),
                    "dq_rad": float(full[2 * i]),
                    "dv_radps": float(full[2 * i + 1]),
                }
                for i, kn in enumerate(op.knots)
            ]
        return report


#: Bisection steps on the clearance a swing the bounds cannot fully lift reaches.
PARTIAL_STEPS = 8
#: Bisection steps on the common scale of the bounds a full lift needs (log scale), and
#: the largest scale tried.
NEED_STEPS = 4
MAX_NEED_SCALE = 1e3


@dataclass(frozen=True)
class _Swing:
    """One swing to lift: the SS run ``[a, b)`` and the span ``frames`` that moves."""

    motion: Motion
    angles: np.ndarray
    side: str
    step: int
    a: int
    b: int
    lo: int
    hi: int
    before_m: float
    keep_clip_ends: bool = False
    lift_s: tuple[float, float] = (1.0 / 30.0, 1.0 / 30.0)
    shape: PulseShape | None = None
    #: the displacement operators of each knot set solved so far (filled by :meth:`solve`)
    operators: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(
        cls, motion, angles, phase_runs, r, bearing, *, side, step, lift_s, keep_clip_ends, shape
    ):
        """The swing of SS run ``r``: from the last frame its foot bears on the ground in
        TO to the first in L; those keep their states (so no planted foot moves), the SS
        start and end move with the lift. Its ramps are ``lift_s`` within the swing's
        first and last quarter: the clearance that matters is mid-swing's (where the toe
        passes lowest in normal gait), and a capture whose swings scuff there cannot
        lengthen them over it."""
        _, a, b = phase_runs[r]
        n = motion.n_frames
        end = min(b, n - 1)
        lo = phase_runs[r - 1][1] if r > 0 and phase_runs[r - 1][0] == "TO" else a
        nxt = phase_runs[r + 1] if r + 1 < len(phase_runs) else None
        hi = min(nxt[2], n - 1) if nxt is not None and nxt[0] == "L" else end
        bears = np.flatnonzero(bearing)
        lo = int(max((f for f in bears if lo <= f <= a), default=lo))
        hi = int(min((f for f in bears if end <= f <= hi), default=hi))
        quarter = 0.25 * (motion.time_s[end] - motion.time_s[a])
        ramps = tuple(max(MIN_RAMP_S, min(r, quarter)) for r in lift_s)
        return cls(
            motion,
            angles,
            side,
            step,
            int(a),
            int(b),
            lo,
            hi,
            0.0,
            keep_clip_ends=keep_clip_ends,
            lift_s=ramps,
            shape=shape,
        )

    @property
    def kept(self) -> tuple[bool, bool]:
        n = self.motion.n_frames
        return self.lo > 0 or self.keep_clip_ends, self.hi < n - 1 or self.keep_clip_ends

    @property
    def frames(self) -> np.ndarray:
        lo_kept, hi_kept = self.kept
        return np.arange(self.lo + 1 if lo_kept else self.lo, self.hi if hi_kept else self.hi + 1)

    def clearance_m(self, angles: np.ndarray, wanted_m: float | None = None) -> float:
        """The swing sole's least height through SS, m: where ``wanted_m`` is given, over
        the frames it is wanted at in full (not the ramps from a low edge)."""
        m = self.motion
        frames = np.arange(self.a, self.b)
        if wanted_m is not None:
            target = self.target_m(wanted_m)
            full = np.isin(self.frames, frames) & (target >= wanted_m - 1e-9)
            frames = self.frames[full] if full.any() else frames
        low = sole_heights_m(angles, m.hip_xy_m, m.skeleton, self.side, frames)
        return float(low.min() - m.ground_height_m)

    def target_m(self, clearance_m: float) -> np.ndarray:
        """The wanted sole height of each frame of the span, m."""
        m, frames, t = self.motion, self.frames, self.motion.time_s
        low_now = sole_heights_m(self.angles, m.hip_xy_m, m.skeleton, self.side, frames)
        low_now = low_now - m.ground_height_m
        in_ss = (frames >= self.a) & (frames < self.b)
        # through SS the wanted clearance; in TO and L no foot point lower than it was
        # (so no frame comes to bear that did not, and the stance skate stays as it was)
        target = np.where(in_ss, clearance_m, low_now)
        # near an end of the span that stays (the foot still bearing, or the SS edge
        # itself when no TO / L is beside it) and is lower than the clearance, the wanted
        # clearance ramps up from its height over ``lift_s``
        for edge, fixed, ramp_s in zip((self.lo, self.hi), self.kept, self.lift_s, strict=True):
            height = float(
                sole_heights_m(self.angles, m.hip_xy_m, m.skeleton, self.side, [edge])[0]
                - m.ground_height_m
            )
            if fixed and height < clearance_m:
                share = np.minimum(np.abs(t[frames] - t[edge]) / ramp_s + 1e-9, 1.0)
                ramp = height + (clearance_m - height) * share
                target = np.where(in_ss, np.minimum(target, ramp), target)
        return target

    def solve(self, movements, clearance_m: float, bounds: DisplacementBounds) -> _Lift | None:
        """The least knot displacement giving ``clearance_m`` within ``bounds``, or None.

        Knots: the sub-movement knots inside SS, one at the lowest frame if none is
        near it, and more where the lift cannot be met between the knots so far.
        """
        m, frames = self.motion, self.frames
        in_ss = (frames >= self.a) & (frames < self.b)
        target = self.target_m(clearance_m)
        splits = [_lowest_frame(self.angles, m.hip_xy_m, m.skeleton, self.side, frames[in_ss])]
        for refinement in range(REFINEMENTS + 1):
            key = (id(movements), tuple(splits))  # the operators depend on the knots only
            if key not in self.operators:
                self.operators[key] = _swing_operators(
                    m.time_s,
                    movements,
                    self.side,
                    self.lo,
                    self.hi,
                    m.n_frames,
                    splits,
                    self.shape or PulseShape(),
                    keep_clip_ends=self.keep_clip_ends,
                )
            ops, free = self.operators[key]
            x, scale = _design_and_scale(
                m, self.angles, self.side, frames, ops, free, target_m=target, bounds=bounds
            )
            if x is not None:
                lift = _Lift(ops, free, x, scale, 0.0, 0.0)
                used = [(dof, *op.bounds_used(lift.full(dof))) for dof, op in ops.items()]
                if any(
                    u > bounds.of(d)[0] * (1 + 1e-9) or r > bounds.of(d)[1] * (1 + 1e-9)
                    for d, u, r in used
                ):
                    return None
                used_u, used_rate = max(u[1] for u in used), max(u[2] for u in used)
                return replace(lift, used_u=used_u, used_rate=used_rate, used=tuple(used))
            # too stiff: every sub-movement long enough is split in two
            knots = np.unique(np.concatenate([op.knots for op in ops.values()]))
            halves = [
                (k0 + k1) // 2
                for k0, k1 in itertools.pairwise(knots)
                if k1 - k0 > 2 * MIN_SPLIT_FRAMES
            ]
            if refinement == REFINEMENTS or not halves:
                return None
            splits += halves
        return None

    def least_needs(self, movements, clearance_m: float, bounds: DisplacementBounds):
        """What the full lift needs (:meth:`_Lift.needs`) at the least common scale of
        ``bounds`` that gives it (bisected, :data:`NEED_STEPS` steps in log scale), or
        None when no scale up to :data:`MAX_NEED_SCALE` does."""
        best = self.solve(movements, clearance_m, bounds.scaled(MAX_NEED_SCALE))
        if best is None:
            return None
        lo = 1.0
        hi = max(max(u / bounds.of(d)[0], r / bounds.of(d)[1]) for d, u, r in best.used)
        for _ in range(NEED_STEPS):
            if hi <= lo * (1 + 1e-3):
                break
            mid = float(np.sqrt(lo * hi))
            lift = self.solve(movements, clearance_m, bounds.scaled(mid))
            lo, hi, best = (lo, mid, lift) if lift is not None else (mid, hi, best)
        return best.needs(bounds)

    def highest(self, movements, clearance_m: float, bounds: DisplacementBounds) -> _Lift | None:
        """The lift to the highest clearance below ``clearance_m`` the bounds allow
        (bisection), or None when none above the swing's own."""
        lo, hi, best = self.before_m, clearance_m, None
        for _ in range(PARTIAL_STEPS):
            mid = 0.5 * (lo + hi)
            lift = self.solve(movements, mid, bounds)
            if lift is None:
                hi = mid
            else:
                lo, best = mid, lift
        return best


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

    Solved by DAQP's dual active-set method (exact for this small dense QP) on a problem
    scaled to unit diagonal and unit constraint rows.
    """
    import daqp

    nx = hess.shape[0]
    scale = 1.0 / np.sqrt(np.maximum(np.diag(hess), 1e-12 * max(np.diag(hess).max(), 1e-300)))
    h = hess * scale[:, None] * scale[None, :] + 1e-9 * np.eye(nx)
    g = upper * scale[None, :]
    norm = np.linalg.norm(g, axis=1)
    keep = norm > 0
    g, lim = g[keep] / norm[keep, None], limit[keep] / norm[keep]
    if np.any(limit[~keep] < 0):
        return np.zeros(nx), False
    y, _, exitflag, _ = daqp.solve(
        2 * h, np.zeros(nx), np.ascontiguousarray(g), np.ascontiguousarray(lim)
    )
    y = np.asarray(y)
    return scale * y, bool(exitflag > 0 and np.all(g @ y - lim <= 1e-6))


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
    amp_rows, rate_rows, amp_lim, rate_lim = [], [], [], []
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
        du_max, rate_max = bounds.of(d)
        amp_lim.append(np.full(len(amp), du_max))
        rate_lim.append(np.full(len(amp), rate_max))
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
    # no knee bent backwards past the edit's geometry check (editing._check_geometry:
    # 5 deg of hyperextension, or 0.5 deg past the motion's own), with a small margin
    knee_now = angles[span, SEGMENTS.index(dofs[0])] - angles[span, SEGMENTS.index(dofs[1])]
    knee_low = np.minimum(np.radians(-KNEE_LIMIT_DEG), knee_now - np.radians(KNEE_SLACK_DEG))
    upper = np.vstack([-lift, amp, -amp, rate, -rate, q_rows, -q_rows, -(th - sh)])
    limit = np.concatenate(
        [
            -need,
            np.tile(np.concatenate(amp_lim), 2),
            np.tile(np.concatenate(rate_lim), 2),
            np.full(2 * len(q_rows), bounds.max_change_rad),
            knee_now - knee_low,
        ]
    )
    x, ok = min_norm_qp(hess, upper, limit)
    if not ok:
        return None, 0.0

    base = angles[frames]
    step = np.zeros_like(base)
    for d in dofs:
        step[:, SEGMENTS.index(d)] = (blocks[d] @ x)[frames]
    hip = motion.hip_xy_m[frames]
    rows = np.arange(len(frames))

    def margin(scale: float) -> float:
        low = sole_heights_m(base + scale * step, hip, motion.skeleton, side, rows)
        return float(np.min(low - motion.ground_height_m - target_m))

    lo, hi = 0.0, 1.0
    while margin(hi) < 0:
        lo, hi = hi, hi * 1.25
        if hi > 2.0:  # the linearised lift falls short: not these knots
            return None, 0.0
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if margin(mid) < 0 else (lo, mid)
    return {d: x[offsets[i] : offsets[i + 1]] for i, d in enumerate(dofs)}, hi
