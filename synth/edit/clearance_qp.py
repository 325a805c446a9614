"""The clearance edit's lift of one swing leg on one knot set: a small QP, then its scale.

The knot displacement is the one of least (weighted) joint-angle change whose linearised
sole lift gives the wanted heights within the declared ``Δu`` bounds
(:class:`LiftProblem`, solved by DAQP); its size is then found on the true (nonlinear)
sole heights (:func:`least_scale`). A problem is assembled once per knot set and solved
for as many wanted heights and bounds as the edit asks (its bisections do).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline import SEGMENTS

from .bounds import DisplacementBounds
from .clearance_geometry import sole_heights_m, sole_lift_jacobian, sole_points_y_m

#: Weights of the joint-angle change the displacement minimises, relative to the knee's:
#: the lift comes first from knee flexion (the main source of swing toe clearance),
#: then from the hip, least from the ankle.
HIP_WEIGHT = 2.0
ANKLE_WEIGHT = 3.0
#: The lift keeps the knee above this hyperextension (deg), or within ``KNEE_SLACK_DEG``
#: of the motion's own where that is lower (inside the edit's check of 5 / 0.5 deg).
KNEE_LIMIT_DEG = 4.9
KNEE_SLACK_DEG = 0.4
#: The scale of the lift is found to this (a share of the designed displacement).
SCALE_TOL = 1e-6
#: Secant steps before :func:`least_scale` falls back to bisection.
SECANT_STEPS = 20
#: Infeasible limits a problem remembers (a tighter limit is then known infeasible).
KEPT_INFEASIBLE = 16


#: No bound (DAQP's infinity).
UNBOUNDED = 1e30


class MinNormQP:
    """``min xᵀ H x`` subject to ``lower <= rows @ x <= upper``, for one ``H`` and
    ``rows`` and any bounds.

    Solved by DAQP's dual active-set method (exact for this small dense QP) on a problem
    scaled to unit diagonal and unit constraint rows (the scaling made once).
    """

    def __init__(self, hess: np.ndarray, rows: np.ndarray) -> None:
        nx = hess.shape[0]
        diag = np.diag(hess)
        self.scale = 1.0 / np.sqrt(np.maximum(diag, 1e-12 * max(diag.max(), 1e-300)))
        h = hess * self.scale[:, None] * self.scale[None, :] + 1e-9 * np.eye(nx)
        g = rows * self.scale[None, :]
        norm = np.linalg.norm(g, axis=1)
        self.keep = norm > 0
        self.norm = norm[self.keep]
        self.h2 = 2 * h
        self.g = np.ascontiguousarray(g[self.keep] / self.norm[:, None])
        self.nx = nx

    def solve(self, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, bool]:
        """``(x, feasible)`` for the bounds, ``(n_rows,)`` each (±:data:`UNBOUNDED`: none)."""
        import daqp

        if np.any(lower[~self.keep] > 0) or np.any(upper[~self.keep] < 0):
            return np.zeros(self.nx), False
        lo = np.maximum(lower[self.keep] / self.norm, -UNBOUNDED)
        hi = np.minimum(upper[self.keep] / self.norm, UNBOUNDED)
        y, _, exitflag, _ = daqp.solve(
            self.h2, np.zeros(self.nx), self.g, np.ascontiguousarray(hi), np.ascontiguousarray(lo)
        )
        y = np.asarray(y)
        gy = self.g @ y
        return self.scale * y, bool(
            exitflag > 0 and np.all(gy - hi <= 1e-6) and np.all(lo - gy <= 1e-6)
        )


def min_norm_qp(hess: np.ndarray, upper: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, bool]:
    """``min xᵀ H x`` subject to ``upper @ x <= limit``; returns ``(x, feasible)``
    (:class:`MinNormQP` for one limit)."""
    return MinNormQP(hess, upper).solve(np.full(len(limit), -UNBOUNDED), limit)


def least_scale(margins, *, hi: float = 1.0, most: float = 2.0) -> float | None:
    """The least scale ``s`` in ``(0, most]`` at which no frame's margin
    ``margins(s)`` (an array, m) is negative, to :data:`SCALE_TOL`, or None.

    The bracket is grown from ``(0, hi)`` by 1.25 until no margin is negative at its
    top, then narrowed about the largest of the frames' secant roots (each frame's
    margin is nearly linear in the scale; their least is not, where the lowest frame
    changes): the two scales :data:`SCALE_TOL` apart around it are tried, which closes
    the bracket at once when the root is that close; by bisection after
    :data:`SECANT_STEPS`.
    """
    lo, m_lo = 0.0, margins(0.0)
    m_hi = margins(hi)
    while m_hi.min() < 0:
        lo, m_lo, hi = hi, m_hi, hi * 1.25
        if hi > most:  # the linearised lift falls short: not these knots
            return None
        m_hi = margins(hi)
    steps = 0
    while hi - lo > SCALE_TOL:
        steps += 1
        low = m_lo < 0
        if steps <= SECANT_STEPS and low.any():
            rise = np.maximum(m_hi[low] - m_lo[low], 1e-300)
            root = lo + (hi - lo) * float(np.max(-m_lo[low] / rise))
            trials = (root - 0.4 * SCALE_TOL, root + 0.4 * SCALE_TOL)
        else:
            trials = (0.5 * (lo + hi),)
        for s in trials:
            if lo < s < hi:
                m = margins(s)
                lo, m_lo, hi, m_hi = (s, m, hi, m_hi) if m.min() < 0 else (lo, m_lo, s, m)
    return hi


@dataclass(frozen=True)
class LiftProblem:
    """The clearance QP of one swing on one knot set, assembled for any wanted heights
    and bounds (:meth:`solve`); made by :meth:`of` from the span's moving frames and,
    per swing-leg DOF, its displacement operator and the knot-state columns that may
    move. ``x``: those columns of the three DOFs, ``(nx,)`` (rad, rad/s).
    """

    dofs: tuple
    offsets: np.ndarray
    frame_steps: dict  # dof -> (len(frames), nx): Δq of the DOF on the frames per x
    lift: np.ndarray  # (2 len(frames), nx): linearised toe and heel lift
    sole_y_m: np.ndarray  # (2 len(frames),): the toe and heel heights now
    amp_dofs: np.ndarray  # the DOF index of each amplitude row
    ramp_s: np.ndarray  # each amplitude row's ramp time, s
    n_change: int  # rows of the angle-change bound
    knee_limit: np.ndarray  # per span frame how far the knee may still extend, rad
    qp: MinNormQP
    #: limits found infeasible: one no looser anywhere is infeasible too
    infeasible: list = field(default_factory=list, compare=False, repr=False)

    @classmethod
    def of(cls, motion, angles, side: str, frames: np.ndarray, ops: dict, free: dict):
        """The problem of lifting ``side``'s sole on ``frames`` of ``angles`` with ``ops``."""
        dofs = tuple(ops)
        offsets = np.r_[0, np.cumsum([len(free[d]) for d in dofs])]
        nx = int(offsets[-1])
        jac = sole_lift_jacobian(angles[frames], motion.skeleton, side)
        toe_y, heel_y = sole_points_y_m(angles, motion.hip_xy_m, motion.skeleton, side, frames)
        span = slice(int(ops[dofs[0]].knots[0]), int(ops[dofs[0]].knots[-1]) + 1)
        blocks, amps, ramps, amp_dofs = {}, [], [], []
        for i, d in enumerate(dofs):
            block = np.zeros((ops[d].dq.shape[0], nx))
            block[:, offsets[i] : offsets[i + 1]] = ops[d].dq[:, free[d]]
            blocks[d] = block
            amp = np.zeros((ops[d].amplitudes.shape[0], nx))
            amp[:, offsets[i] : offsets[i + 1]] = ops[d].amplitudes[:, free[d]]
            amps.append(amp)
            ramps.append(ops[d].ramp_s)
            amp_dofs.append(np.full(len(amp), i))
        lift = np.vstack(
            [
                sum(jac[p][:, i, None] * blocks[d][frames] for i, d in enumerate(dofs))
                for p in ("toe", "heel")
            ]
        )
        amp, ramp_s = np.vstack(amps), np.concatenate(ramps)
        # the angle change is measured in joint angles, as an animator would: hip
        # (Δthigh), knee (Δthigh - Δshank) and ankle (Δfoot - Δshank), hip and ankle
        # weighted up: the lift comes mostly from more knee flexion, then from the hip
        th, sh, ft = (blocks[d][span] for d in dofs)
        joints = np.vstack([HIP_WEIGHT * th, th - sh, ANKLE_WEIGHT * (ft - sh)])
        q_rows = np.vstack([th, sh, ft])
        # no knee bent backwards past the edit's geometry check (editing._check_geometry:
        # 5 deg of hyperextension, or 0.5 deg past the motion's own), with a small margin
        knee_now = angles[span, SEGMENTS.index(dofs[0])] - angles[span, SEGMENTS.index(dofs[1])]
        knee_low = np.minimum(np.radians(-KNEE_LIMIT_DEG), knee_now - np.radians(KNEE_SLACK_DEG))
        # rows: the lift (at least the need), the pulse amplitudes (|c| within the |Δu|
        # bound and the ramp times the |Δu̇| bound), the angle change, the knee
        rows = np.vstack([lift, amp, q_rows, th - sh])
        return cls(
            dofs=dofs,
            offsets=offsets,
            frame_steps={d: blocks[d][frames] for d in dofs},
            lift=lift,
            sole_y_m=np.concatenate([toe_y, heel_y]),
            amp_dofs=np.concatenate(amp_dofs),
            ramp_s=ramp_s,
            n_change=len(q_rows),
            knee_limit=knee_now - knee_low,
            qp=MinNormQP(joints.T @ joints, rows),
        )

    def design(self, target_m: np.ndarray, ground_m: float, bounds: DisplacementBounds):
        """The knot displacement ``x`` ``(nx,)`` of least angle change whose linearised
        lift brings the sole to ``target_m`` (per frame, above ``ground_m``) within
        ``bounds``, or None."""
        need = np.tile(target_m + ground_m, 2) - self.sole_y_m
        du_lim = np.array([bounds.of(d)[0] for d in self.dofs])[self.amp_dofs]
        rate_lim = np.array([bounds.of(d)[1] for d in self.dofs])[self.amp_dofs]
        amp_lim = np.minimum(du_lim, rate_lim * self.ramp_s)
        change = np.full(self.n_change, bounds.max_change_rad)
        free = np.full(len(need), UNBOUNDED)
        lower = np.concatenate([need, -amp_lim, -change, -self.knee_limit])
        upper = np.concatenate([free, amp_lim, change, np.full(len(self.knee_limit), UNBOUNDED)])
        if any(np.all(lower >= lo) and np.all(upper <= hi) for lo, hi in self.infeasible):
            return None
        x, ok = self.qp.solve(lower, upper)
        if not ok:
            self.infeasible[:] = [(lower, upper), *self.infeasible[: KEPT_INFEASIBLE - 1]]
        return x if ok else None

    def solve(self, motion, angles, side, frames, *, target_m, bounds):
        """``(x per DOF, scale)``: :meth:`design`, then the least scale of it that lifts
        the true sole heights to ``target_m``; ``(None, 0)`` when these knots cannot."""
        x = self.design(target_m, motion.ground_height_m, bounds)
        if x is None:
            return None, 0.0
        base = angles[frames]
        step = np.zeros_like(base)
        for d in self.dofs:
            step[:, SEGMENTS.index(d)] = self.frame_steps[d] @ x
        hip = motion.hip_xy_m[frames]
        rows = np.arange(len(frames))

        def margins(scale: float) -> np.ndarray:
            low = sole_heights_m(base + scale * step, hip, motion.skeleton, side, rows)
            return low - motion.ground_height_m - target_m

        scale = least_scale(margins)
        if scale is None:
            return None, 0.0
        return {d: x[self.offsets[i] : self.offsets[i + 1]] for i, d in enumerate(self.dofs)}, scale
