"""One swing the clearance edit lifts: its span, wanted heights, knots and solves.

The swing moves from the last frame its foot bears on the ground in TO to the first in
L; its SS sub-movement knots (one more at the lowest frame if none is near it, more
where the lift cannot be met between them) are displaced (:class:`Swing`); the lift of
one knot set is :class:`synth.edit.clearance_qp.LiftProblem`'s, made once and solved again for
each wanted clearance and bound its bisections ask.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline import SEGMENTS, Motion

from ..control.primitives import knots_of
from .bounds import DisplacementBounds
from .clearance_geometry import LEG, lowest_frame, sole_heights_m
from .clearance_qp import LiftProblem
from .displacement import PulseShape, displacement_operator

MIN_SPLIT_FRAMES = 2
#: Times a targeted SS whose lift the knots cannot give is refined (its movements halved).
REFINEMENTS = 2
#: The shortest ramp from a swing's edge to the clearance, s: two frames at 60 fps (a toe
#: leaves the floor at ~0.5 m/s, 2 cm in 40 ms).
MIN_RAMP_S = 1.0 / 30.0
#: Bisection steps on the clearance a swing the bounds cannot fully lift reaches.
PARTIAL_STEPS = 8
#: Bisection steps on the common scale of the bounds a full lift needs (log scale), and
#: the largest scale tried.
NEED_STEPS = 4
MAX_NEED_SCALE = 1e3


@dataclass(frozen=True)
class Lift:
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


@dataclass(frozen=True)
class Swing:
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
    lift_s: tuple[float, float] = (MIN_RAMP_S, MIN_RAMP_S)
    shape: PulseShape | None = None
    #: per knot set solved so far its operators and lift problem (filled by :meth:`solve`)
    problems: dict = field(default_factory=dict, compare=False, repr=False)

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
        swing = cls(motion, angles, side, step, int(a), int(b), lo, hi, 0.0)
        return replace(swing, keep_clip_ends=keep_clip_ends, lift_s=ramps, shape=shape)

    @property
    def kept(self) -> tuple[bool, bool]:
        n = self.motion.n_frames
        return self.lo > 0 or self.keep_clip_ends, self.hi < n - 1 or self.keep_clip_ends

    @property
    def frames(self) -> np.ndarray:
        lo_kept, hi_kept = self.kept
        return np.arange(self.lo + 1 if lo_kept else self.lo, self.hi if hi_kept else self.hi + 1)

    def heights_m(self, angles: np.ndarray, frames) -> np.ndarray:
        """The swing sole's height above the ground on ``frames`` of ``angles``, m."""
        m = self.motion
        return sole_heights_m(angles, m.hip_xy_m, m.skeleton, self.side, frames) - m.ground_height_m

    def clearance_m(self, angles: np.ndarray, wanted_m: float | None = None) -> float:
        """The swing sole's least height through SS, m: where ``wanted_m`` is given, over
        the frames it is wanted at in full (not the ramps from a low edge)."""
        frames = np.arange(self.a, self.b)
        if wanted_m is not None:
            target = self.target_m(wanted_m)
            full = np.isin(self.frames, frames) & (target >= wanted_m - 1e-9)
            frames = self.frames[full] if full.any() else frames
        return float(self.heights_m(angles, frames).min())

    def target_m(self, clearance_m: float) -> np.ndarray:
        """The wanted sole height of each frame of the span, m."""
        frames, t = self.frames, self.motion.time_s
        if "now" not in self.problems:  # the heights the wanted ones start from
            edges = self.heights_m(self.angles, [self.lo, self.hi])
            self.problems["now"] = (self.heights_m(self.angles, frames), edges)
        low_now, edges = self.problems["now"]
        in_ss = (frames >= self.a) & (frames < self.b)
        # through SS the wanted clearance; in TO and L no foot point lower than it was
        # (so no frame comes to bear that did not, and the stance skate stays as it was)
        target = np.where(in_ss, clearance_m, low_now)
        # near an end of the span that stays (the foot still bearing, or the SS edge
        # itself when no TO / L is beside it) and is lower than the clearance, the wanted
        # clearance ramps up from its height over ``lift_s``
        for edge, height, fixed, ramp_s in zip(
            (self.lo, self.hi), edges, self.kept, self.lift_s, strict=True
        ):
            if fixed and height < clearance_m:
                share = np.minimum(np.abs(t[frames] - t[edge]) / ramp_s + 1e-9, 1.0)
                ramp = height + (clearance_m - height) * share
                target = np.where(in_ss, np.minimum(target, ramp), target)
        return target

    def problem(self, movements, splits: list[int]):
        """``(ops, free, LiftProblem)`` of the knot set with ``splits`` (made once)."""
        key = (id(movements), tuple(splits))  # the operators depend on the knots only
        if key not in self.problems:
            m = self.motion
            ops, free = swing_operators(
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
            problem = LiftProblem.of(m, self.angles, self.side, self.frames, ops, free)
            self.problems[key] = (ops, free, problem)
        return self.problems[key]

    def solve(self, movements, clearance_m: float, bounds: DisplacementBounds) -> Lift | None:
        """The least knot displacement giving ``clearance_m`` within ``bounds``, or None.

        Knots: the sub-movement knots inside SS, one at the lowest frame if none is
        near it, and more where the lift cannot be met between the knots so far.
        """
        m, frames = self.motion, self.frames
        in_ss = (frames >= self.a) & (frames < self.b)
        target = self.target_m(clearance_m)
        splits = [lowest_frame(self.angles, m.hip_xy_m, m.skeleton, self.side, frames[in_ss])]
        for refinement in range(REFINEMENTS + 1):
            ops, free, problem = self.problem(movements, splits)
            x, scale = problem.solve(
                m, self.angles, self.side, frames, target_m=target, bounds=bounds
            )
            if x is not None:
                return _within(Lift(ops, free, x, scale, 0.0, 0.0), bounds)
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
        """What the full lift needs (:meth:`Lift.needs`) at the least common scale of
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

    def highest(self, movements, clearance_m: float, bounds: DisplacementBounds) -> Lift | None:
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


def _within(lift: Lift, bounds: DisplacementBounds) -> Lift | None:
    """``lift`` with its use of the bounds, or None where it goes over any."""
    used = [(dof, *op.bounds_used(lift.full(dof))) for dof, op in lift.ops.items()]
    if any(
        u > bounds.of(d)[0] * (1 + 1e-9) or r > bounds.of(d)[1] * (1 + 1e-9) for d, u, r in used
    ):
        return None
    used_u, used_rate = max(u[1] for u in used), max(u[2] for u in used)
    return replace(lift, used_u=used_u, used_rate=used_rate, used=tuple(used))


def swing_operators(t, movements, side, a, end, n, splits, shape, *, keep_clip_ends):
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
