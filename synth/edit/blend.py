"""``rotosynth blend A B``: a dynamics-based transition from one gait clip into another.

Clip A plays up to a heel strike; then one gait cycle of A, re-timed to B's cycle,
is displaced by motion displacement (eq. 4–6: ``Δq̈ = Δu``, bounded trapezoid
pulses of minimum norm between the primitive movements' knots) so that it leaves
A's state unchanged at its start and arrives exactly at B's state (angle and
velocity) at B's heel strike of the same foot; B plays on from there. The hip
over the transition is re-planted on the stance feet, a swing foot the displacement
lowered is lifted back to the base's lowest swing clearance (the clearance edit, ends
kept), and B is moved to continue from where the transition ends.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from pipeline.core.motion import Motion
from pipeline.core.phases import gait_events, runs, swing_side
from pipeline.core.resample import resampled
from pipeline.core.skeleton import SEGMENTS, SIDES
from pipeline.formats.model_io import ModelFile

from ..control.primitives import knots_of, primitive_movements
from .blend_model import model_displacement
from .clearance import clear_swings
from .displacement import EditInfeasible, PulseShape, displacement_operator
from .editing import EditOptions, captured_bounds
from .footplant import replant

#: B is entered within this many frames of its heel strike, where its state is closest.
MATCH_FRAMES = 6
MATCH_TIME_S = 0.1  # weight of velocity against angle differences in that match


@dataclass(frozen=True)
class BlendOptions:
    """Which heel strike starts the transition (``side``: default the side of A's last
    complete cycle), how many of A's cycles it spans, and the pulse shape."""

    side: str | None = None
    cycles: int = 1
    shape: PulseShape = field(default_factory=PulseShape)

    def __post_init__(self) -> None:
        if self.side not in (None, "l", "r"):
            raise ValueError(f"side must be l or r, got {self.side!r}")
        if not 1 <= self.cycles <= 4:
            raise ValueError(f"cycles must be 1 to 4, got {self.cycles}")


@dataclass(frozen=True)
class BlendResult:
    motion: Motion
    transition: tuple[int, int]  # frames [start, stop) of the transition in ``motion``
    base: Motion  # A's cycle(s), re-timed, before displacement
    info: dict


def heel_strikes(motion: Motion, side: str) -> np.ndarray:
    """Frames where ``side``'s foot comes into contact (not the first frame)."""
    c = np.asarray(motion.contact)[:, SIDES.index(side)].astype(int)
    return np.flatnonzero(np.diff(c) == 1) + 1


def _at_rate(motion: Motion, fps: float) -> Motion:
    """``motion`` re-sampled at ``fps`` (itself when it already is)."""
    if abs(motion.fps - fps) < 1e-6 * fps:
        return motion
    t0 = motion.time_s[0]
    n = int(np.floor((motion.time_s[-1] - t0) * fps + 1e-9)) + 1
    times = t0 + np.arange(n) / fps
    return resampled(motion, times, time_s=times)


def _swing_clearance_m(motion: Motion) -> float:
    """Lowest swing toe or heel over the SS runs of ``motion``, above its ground, m."""
    from .report import sole_clearance_m

    side_of = swing_side(motion)
    lows = [
        sole_clearance_m(motion, str(side_of[a]), np.arange(a, b))
        for label, a, b in runs(np.asarray(motion.phase))
        if label == "SS" and side_of[a] in SIDES
    ]
    return min(lows, default=0.0)


def _state(motion: Motion, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """Angles and angular velocities ``(7,)`` of ``motion`` at ``frame``."""
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    return motion.angles_rad[frame], v[frame]


def _cycles(a: Motion, b: Motion, options: BlendOptions):
    """The heel strikes the transition joins: ``(side, i0, i1, j0, cycle_a_s, cycle_b_s)``,
    A's cycle(s) from frame ``i0`` to ``i1``, B's first heel strike ``j0`` and the
    cycle times of A and of B (as many cycles)."""
    side = options.side
    if side is None:  # the side whose last complete cycle in A ends latest
        ends = {s: heel_strikes(a, s) for s in SIDES}
        ok = {s: h for s, h in ends.items() if len(h) > options.cycles}
        if not ok:
            raise EditInfeasible("clip A has no complete gait cycle to blend from")
        side = max(ok, key=lambda s: ok[s][-1])
    hs_a, hs_b = heel_strikes(a, side), heel_strikes(b, side)
    if len(hs_a) <= options.cycles:
        raise EditInfeasible(f"clip A has no complete {side} gait cycle to blend from")
    if len(hs_b) == 0:
        raise EditInfeasible(f"clip B has no {side} heel strike to blend into")
    i0, i1, j0 = int(hs_a[-1 - options.cycles]), int(hs_a[-1]), int(hs_b[0])
    cycle_a = a.time_s[i1] - a.time_s[i0]
    cycle_b = (b.time_s[hs_b[1]] - b.time_s[j0]) * options.cycles if len(hs_b) > 1 else cycle_a
    return side, i0, i1, j0, cycle_a, cycle_b


def _entry_frame(b: Motion, j0: int, q_end: np.ndarray, v_end: np.ndarray) -> int:
    """B is entered at the frame near its heel strike ``j0`` whose state is closest to
    the base's end (angles ``q_end``, and velocities ``v_end`` over MATCH_TIME_S)."""
    q_all = b.angles_rad
    v_all = np.gradient(q_all, b.time_s, axis=0)
    window = np.arange(max(j0 - MATCH_FRAMES, 1), min(j0 + MATCH_FRAMES + 1, b.n_frames - 1))
    cost = np.sum((q_all[window] - q_end) ** 2 + ((v_all[window] - v_end) * MATCH_TIME_S) ** 2, 1)
    return int(window[np.argmin(cost)])


def _displacement(base: Motion, x_ends: np.ndarray, options: BlendOptions, model: ModelFile | None):
    """Per DOF the displacement operator on the base's primitive movements and its
    coefficients: zero at the start, ``x_ends`` (7, 2: angle and velocity change, rad and
    rad/s) at the end, minimum ∫Δu² in between (on ``model``: min Σ ∫ (g Δu)² with Δf).
    Returns ``(ops, xs, per_dof)``; ``per_dof``: on the model, each DOF's
    ``(max |Δu|, max |Δu̇|)``."""
    movements = primitive_movements(base)
    n = base.n_frames
    ops, xs = [], []
    for k, dof in enumerate(SEGMENTS):
        knots = np.unique(np.r_[0, knots_of(movements[dof]), n - 1])
        op = displacement_operator(base.time_s, knots, shape=options.shape)
        x = np.zeros(2 * len(knots))
        x[-2], x[-1] = x_ends[k]
        free = np.arange(2, 2 * len(knots) - 2)
        if free.size and model is None:
            # ∫Δu² = Σ c_j² w_j over the pulses (c: amplitudes, w ∝ each pulse's ramp time)
            rows = op.amplitudes * np.sqrt(op.ramp_s)[:, None]
            fixed = np.r_[0, 1, 2 * len(knots) - 2, 2 * len(knots) - 1]
            x[free] = -np.linalg.lstsq(rows[:, free], rows[:, fixed] @ x[fixed], rcond=None)[0]
        ops.append(op)
        xs.append(x)
    per_dof = {}
    if model is not None:  # all DOFs at once, on the model
        knots = [op.knots for op in ops]
        xs, control, rate = model_displacement(base, knots, xs, model, shape=options.shape)
        rate = np.abs(rate)
        for k, dof in enumerate(SEGMENTS):
            per_dof[dof] = (float(np.abs(control[:, k]).max()), float(rate[:, k].max()))
    return ops, xs, per_dof


def _check_bounds(per_dof: dict, used_u: float, used_rate: float, bounds, *, on_model: bool):
    """Refuse a transition over its bounds: on the model each DOF within its own capacity,
    else the largest ``|Δu|``, ``|Δu̇|`` within the declared ones."""
    if on_model:
        over = [
            f"{d} |Δu| {u:.0f} (bound {bounds.of(d)[0]:.0f}) rad/s², |Δu̇| {r:.0f} "
            f"(bound {bounds.of(d)[1]:.0f}) rad/s³"
            for d, (u, r) in per_dof.items()
            if u > bounds.of(d)[0] or r > bounds.of(d)[1]
        ]
        if over:
            raise EditInfeasible(
                f"on the model the transition needs {'; '.join(over[:3])}"
                + (f" (and {len(over) - 3} more DOFs)" if len(over) > 3 else "")
                + "; try more --cycles"
            )
    elif used_u > bounds.du_max_radps2 or used_rate > bounds.du_rate_max_radps3:
        raise EditInfeasible(
            f"the transition needs |Δu| {used_u:.0f} rad/s², |Δu̇| {used_rate:.0f} rad/s³, "
            f"over the bounds ({bounds.du_max_radps2:.0f}, {bounds.du_rate_max_radps3:.0f}); "
            "try more --cycles"
        )


def _lift_swings(base: Motion, transition: Motion, bounds, options: BlendOptions) -> np.ndarray:
    """The transition's angles (n, 7) rad with each swing foot the displacement lowered
    lifted back to the lowest swing clearance of the base (at least the ground) by the
    clearance edit, which keeps the transition's ends and every bearing frame."""
    lifted, swings = clear_swings(
        transition,
        primitive_movements(transition),
        clearance_m=max(_swing_clearance_m(base), 0.0),
        shape=options.shape,
        bounds=bounds,
        keep_clip_ends=True,
    )
    short = [s.shortfall(transition.time_s) for s in swings if not s.reached]
    if short:  # a transition over the bounds is refused, not blended short
        raise EditInfeasible(f"the transition cannot keep its swings clear: {short[0]}")
    return lifted


def _joined(a: Motion, b: Motion, transition: Motion, t_base, *, i0: int, j0: int, side: str):
    """A up to frame ``i0``, the transition (its times ``t_base`` (n,) s from its start),
    then B from frame ``j0`` on, moved to continue from where the transition ends."""
    n = transition.n_frames
    shift = transition.hip_xy_m[-1] - b.hip_xy_m[j0]
    tail = b.frames(j0, b.n_frames)
    t0 = a.time_s[i0] + t_base[-1]
    pieces = [a.frames(0, i0), transition.frames(0, n - 1)]
    motion = a.with_(
        time_s=np.r_[a.time_s[:i0], t_base[:-1] + a.time_s[i0], tail.time_s - tail.time_s[0] + t0],
        hip_xy_m=np.concatenate([p.hip_xy_m for p in pieces] + [tail.hip_xy_m + shift]),
        angles_rad=np.concatenate([p.angles_rad for p in pieces] + [tail.angles_rad]),
        contact=np.concatenate([np.asarray(p.contact) for p in pieces] + [tail.contact]),
        phase=np.concatenate([np.asarray(p.phase) for p in pieces] + [np.asarray(tail.phase)]),
        events={},
        source={**a.source, "blend": {"into": dict(b.source), "side": side}},
    )
    return motion.with_(events=gait_events(motion.time_s, motion.contact))


def blend_motions(
    a: Motion, b: Motion, *, options: BlendOptions | None = None, model: ModelFile | None = None
) -> BlendResult:
    """The transition from ``a`` into ``b``; see the module doc. ``model``: the subject's
    identified ``model.json`` document (A's subject): the displacement is then solved on
    it (:func:`synth.edit.blend_model.model_displacement`) and its control change bounded per
    DOF by the model's capacity (:func:`synth.edit.bounds.edit_bounds`).

    Raises
    ------
    EditInfeasible
        When a clip lacks the heel strikes the transition needs, or the transition
        needs more ``Δu`` than the declared bounds.
    """
    started = time.perf_counter()
    options = options or BlendOptions()
    b = _at_rate(b, a.fps)
    side, i0, i1, j0, cycle_a, cycle_b = _cycles(a, b, options)
    # the base: A's cycle(s) played in B's cycle time
    dt = 1.0 / a.fps
    n = round(cycle_b / dt) + 1
    t_base = np.arange(n) * dt
    src = a.time_s[i0] + t_base * (cycle_a / (t_base[-1] or 1.0))
    base = resampled(a.frames(i0, i1 + 1), src, time_s=t_base + a.time_s[i0]).with_(events={})
    angles = base.angles_rad
    # the base's end state is A's at its heel strike (velocity by central differences
    # in A, scaled to the base's time: a one-sided difference lags by half a frame)
    q_end = angles[-1]
    v_end = _state(a, i1)[1] * (cycle_a / (t_base[-1] or 1.0))
    j0 = _entry_frame(b, j0, q_end, v_end)
    q_b, v_b = b.angles_rad[j0], np.gradient(b.angles_rad, b.time_s, axis=0)[j0]
    bounds = captured_bounds(a, EditOptions(), model=model)
    ops, xs, per_dof = _displacement(base, np.stack([q_b - q_end, v_b - v_end], 1), options, model)
    delta = np.zeros_like(angles)
    used_u, used_rate = 0.0, 0.0
    v_arrive = v_end.copy()
    for k, (op, x) in enumerate(zip(ops, xs, strict=True)):
        delta[:, k] = op.dq @ x
        v_arrive[k] += (op.dv @ x)[-1]
        u, r = per_dof.get(SEGMENTS[k]) or op.bounds_used(x)
        used_u, used_rate = max(used_u, u), max(used_rate, r)
    _check_bounds(per_dof, used_u, used_rate, bounds, on_model=model is not None)
    transition = replant(base.with_(angles_rad=angles + delta), reference=base)
    lifted = _lift_swings(base, transition, bounds, options)
    delta += lifted - transition.angles_rad
    transition = transition.with_(angles_rad=lifted)
    motion = _joined(a, b, transition, t_base, i0=i0, j0=j0, side=side)
    info = {
        "side": side,
        "a_frames": [i0, i1],
        "b_frame": j0,
        "cycle_s": {"a": float(cycle_a), "b": float(cycle_b)},
        "max_abs_du_radps2": used_u,
        "max_abs_du_rate_radps3": used_rate,
        "bounds": bounds.describe(),
        "solved_on": "model" if model is not None else "displacement (Δq̈ = Δu)",
        "du_used_per_dof": {
            d: {"du_radps2": u, "du_rate_radps3": r} for d, (u, r) in per_dof.items()
        }
        or None,
        "end_state_error": {
            "angle_rad": float(np.abs(angles[-1] + delta[-1] - q_b).max()),
            "velocity_radps": float(np.abs(v_arrive - v_b).max()),
        },
        "solve_time_s": time.perf_counter() - started,
    }
    return BlendResult(motion, (i0, i0 + n - 1), base, info)


def blend_report(a: Motion, b: Motion, result: BlendResult) -> dict:
    """``blend_report.json``: the junctions' continuity, the transition's feet and Δu."""
    from .report import penetration_m, skate_mm_per_frame

    m = result.motion
    i0, i1 = result.transition
    v = np.gradient(m.angles_rad, m.time_s, axis=0)
    acc = np.abs(np.diff(v, axis=0)) * m.fps

    def jump(frame: int) -> dict:
        near = acc[max(frame - 2, 0) : frame + 2]
        return {
            "frame": int(frame),
            "t_s": float(m.time_s[frame]),
            "angle_step_deg": float(
                np.degrees(np.abs(np.diff(m.angles_rad, axis=0))[frame - 1].max())
            ),
            "max_accel_radps2": float(near.max()),
        }

    delta = np.degrees(m.angles_rad[i0 : i1 + 1] - result.base.angles_rad)
    typical = float(np.percentile(acc, 99))
    return {
        "side": result.info["side"],
        "frames": m.n_frames,
        "transition": {
            "frames": [int(i0), int(i1)],
            "t_s": [float(m.time_s[i0]), float(m.time_s[i1])],
        },
        "junctions": {"a_to_transition": jump(i0), "transition_to_b": jump(i1)},
        "accel_p99_radps2": typical,
        "end_state_error": result.info["end_state_error"],
        "max_abs_du_radps2": result.info["max_abs_du_radps2"],
        "max_abs_du_rate_radps3": result.info["max_abs_du_rate_radps3"],
        "bounds": result.info["bounds"],
        "solved_on": result.info["solved_on"],
        "du_used_per_dof": result.info["du_used_per_dof"],
        "angle_change_deg": {
            "rms": float(np.sqrt(np.mean(delta**2))),
            "max": float(np.abs(delta).max()),
        },
        "stance_skate_mm_per_frame": {
            "a": skate_mm_per_frame(a, 0, a.n_frames),
            "b": skate_mm_per_frame(b, 0, b.n_frames),
            "transition": skate_mm_per_frame(m, i0, i1 + 1),
        },
        "penetration_m": {"transition": penetration_m(m, i0, i1 + 1)},
        "cycle_s": result.info["cycle_s"],
        "solve_time_s": result.info["solve_time_s"],
    }


def plot_blend(a: Motion, b: Motion, result: BlendResult, path) -> None:
    """Angles of the blended clip, the transition shaded; PNG at ``path``."""
    from .report import plot_angles

    m = result.motion
    i0, i1 = result.transition
    plot_angles(
        [
            ("blend", m.time_s, m.angles_rad, "-"),
            ("A's cycle, re-timed", result.base.time_s, result.base.angles_rad, "--"),
        ],
        [(m.time_s[i0], m.time_s[i1])],
        path,
    )
