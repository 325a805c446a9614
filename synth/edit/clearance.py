"""Swing-foot clearance by motion displacement (the paper's Fig. 2).

For each step whose swing toe or heel comes closer to the ground than the wanted
clearance during SS, the boundary states of the swing leg's SS sub-movements (the
knots inside SS of its thigh, shank and foot) are displaced; the SS start and end,
and every other DOF and movement, keep their states (next to an SS edge that is
itself lower than the clearance, the wanted clearance ramps up over a few frames). The
displacement direction is the minimum-norm one (smallest angle change over the swing)
whose linearised sole lift gives the clearance within the declared ``Δu`` bounds; its
size is then found on the true (nonlinear) clearance.

The parts: the sole's geometry (:mod:`synth.edit.clearance_geometry`), one swing's span,
knots and solves (:mod:`synth.edit.clearance_swing`), the QP of one knot set and its scale
(:mod:`synth.edit.clearance_qp`); this module edits a motion's swings with them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from pipeline import Motion
from pipeline.core.phases import contact_points, runs, swing_side

from ..control.primitives import PrimitiveMovement
from .bounds import DisplacementBounds, edit_bounds
from .clearance_geometry import LEG, sole_heights_m, sole_lift_jacobian
from .clearance_qp import ANKLE_WEIGHT, HIP_WEIGHT, KNEE_LIMIT_DEG, KNEE_SLACK_DEG, min_norm_qp
from .clearance_swing import (
    MAX_NEED_SCALE,
    MIN_RAMP_S,
    MIN_SPLIT_FRAMES,
    NEED_STEPS,
    PARTIAL_STEPS,
    REFINEMENTS,
    Lift,
    Swing,
)
from .displacement import PulseShape

__all__ = [
    "ANKLE_WEIGHT",
    "HIP_WEIGHT",
    "KNEE_LIMIT_DEG",
    "KNEE_SLACK_DEG",
    "LEG",
    "MAX_NEED_SCALE",
    "MIN_RAMP_S",
    "MIN_SPLIT_FRAMES",
    "NEED_STEPS",
    "PARTIAL_STEPS",
    "REFINEMENTS",
    "SwingEdit",
    "clear_swings",
    "min_norm_qp",
    "needs_text",
    "ramp_times_s",
    "sole_heights_m",
    "sole_lift_jacobian",
]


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
    max_change_rad: float | None = None  # the angle-change bound the lift was held to
    # where no Δu bound lifts it within that bound: the angle change the full lift needs
    # (its largest per segment, the Δu bounds widened as ``needs`` widens them; None:
    # none within a quarter turn either)
    change_needed_rad: float | None = None

    def shortfall(self, time_s: np.ndarray) -> str:
        """One line on a swing that does not reach its clearance: per DOF the bound the
        full lift would need where it is over the DOF's bound."""
        return (
            f"the {self.side} swing at {time_s[self.frames[0]]:.2f} s (step {self.step}) "
            f"reaches {1000 * self.clearance_after_m:.1f} mm of the {1000 * self.wanted_m:.0f} "
            f"mm clearance within the bounds; "
            f"{needs_text(self.needs, max_change_rad=self.max_change_rad, change_needed_rad=self.change_needed_rad)}"
        )


def needs_text(
    needs: dict | None,
    *,
    max_change_rad: float | None = None,
    change_needed_rad: float | None = None,
) -> str:
    """What a full lift would need, per DOF over its bound: ``it would need |Δu| shank_l
    212 (bound 99) rad/s², |Δu̇| ...``; with no lift within the angle-change bound, that
    bound (``max_change_rad``, where given) and the change the full lift would need
    (``change_needed_rad``, where one is found)."""
    if not needs:
        bound = "" if max_change_rad is None else f" of {np.degrees(max_change_rad):.1f} deg"
        said = f"no Δu bound reaches it within the angle-change bound{bound} per segment"
        if change_needed_rad is not None:
            return f"{said}; it would need {np.degrees(change_needed_rad):.1f} deg"
        return f"{said} (nor within a quarter turn)" if max_change_rad is not None else said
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
        From :func:`synth.control.primitives.primitive_movements` of ``motion``.
    clearance_m : float
        Wanted height of the swing toe and heel above the ground through SS.
    bounds : DisplacementBounds, optional
        Per DOF ``|Δu|``, ``|Δu̇|`` bounds; default the capture's own peaks
        (:func:`synth.edit.bounds.edit_bounds` without a model).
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
    phase_runs = runs(np.asarray(motion.phase))
    bearing = {
        k: np.isfinite(v[:, 0])
        for k, v in contact_points(
            motion.points(), motion.contact, ground_m=motion.ground_height_m
        ).items()
    }
    ss_runs = [r for r, (label, _, _) in enumerate(phase_runs) if label == "SS"]
    edits = []
    for step, r in enumerate(ss_runs):
        side = str(side_of[phase_runs[r][1]])
        if side not in ("l", "r"):
            continue
        swing = Swing.of(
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
        if swing.before_m < clearance_m:
            angles, edit = _lift(swing, angles, movements, clearance_m=clearance_m, bounds=bounds)
            edits.append(edit)
    return angles, edits


def _lift(swing: Swing, angles, movements, *, clearance_m, bounds) -> tuple[np.ndarray, SwingEdit]:
    """``angles`` with ``swing`` lifted to ``clearance_m``, or as far as ``bounds`` allow
    (then with what the full lift would need), and what was done."""
    started = time.perf_counter()
    solved: Lift | None = swing.solve(movements, clearance_m, bounds)
    needs = change = None
    if solved is None:
        solved = swing.highest(movements, clearance_m, bounds)
        needs = swing.least_needs(movements, clearance_m, bounds)
        if needs is None:
            change = _change_needed(swing, angles, movements, clearance_m, bounds)
    if solved is not None:
        angles = solved.apply(angles)
    after = swing.clearance_m(angles, clearance_m)
    edit = SwingEdit(
        side=swing.side,
        step=swing.step,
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
        max_change_rad=bounds.max_change_rad,
        change_needed_rad=change,
    )
    return angles, edit


#: the widest angle change per segment looked at for a lift the bound stopped
QUARTER_TURN_RAD = np.pi / 2


def _change_needed(swing: Swing, angles, movements, clearance_m, bounds) -> float | None:
    """The largest angle change per segment of the full lift with the angle-change bound
    lifted to a quarter turn (the Δu bounds widened as far as :meth:`least_needs`
    looks), or None when none reaches ``clearance_m`` even so."""
    wide = replace(bounds.scaled(MAX_NEED_SCALE), max_change_rad=QUARTER_TURN_RAD)
    lift = swing.solve(movements, clearance_m, wide)
    if lift is None:
        return None
    return float(np.abs(lift.apply(angles) - angles).max())
