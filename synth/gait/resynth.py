"""Re-synthesis of a gait from its identified model (``rotosynth synth``).

The capture is cut into the paper's primitive movements (:mod:`synth.control.primitives`:
per step TO, SS split where the swing shank and thigh velocities change sign, L, DS; each
DOF split further where its own velocity changes sign). The knots of all DOFs together cut
the clip into intervals in which no DOF's velocity changes sign; each interval is one TPBVP
of all seven DOFs at once (so they finish together), on model (3) of its phase
(:mod:`synth.control.gait_models`: the identified terms of each DOF's phase and role,
Winter's gravity where the identification gave none), from the captured boundary states
moved to the task (:mod:`synth.gait.task`) and solved by the learner under the energy
criterion (``sum int u^2 dt``). The controls are bounded by each DOF's control envelope
widened by ``envelope_margin``. The hip then follows from the foot plant
(:func:`synth.edit.footplant.planted_hip`) and the stance legs hold the planted feet
(:func:`synth.edit.footplant.plant_feet`). With ``clearance_m`` the task's swing soles are
first lifted as the clearance edit lifts them (:func:`synth.gait.task.cleared_template`),
so the movements are solved between the lifted knot states.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import gait_events, swing_side
from pipeline.core.resample import resampled
from pipeline.core.terms import TermError

from ..control.gait_models import (
    DofDynamics,
    model_f,
    phase_dynamics,
    phase_model,
)
from ..control.learner import CONTROLS, DofGoal, Infeasible, Movement, Solution, fixed_time
from ..edit.bounds import ModelUnusable
from ..edit.editing import check_gait_changes, with_foot_phases
from ..edit.footplant import plant_feet, planted_hip
from .knots import shared_knots, split_knots
from .need import ENVELOPE_MARGIN, derivatives, envelopes_of, least_bounds
from .task import (
    CLEARANCE_M,
    TaskRefused,
    angle_scale_for_stride,
    cleared_template,
    task_template,
)

SAMPLES_PER_MOVEMENT = 41
#: Integrator steps per second of movement (at least ``MIN_STEPS`` per movement).
STEPS_PER_S = 400.0
MIN_STEPS = 12


class SynthInfeasible(ValueError):
    """A task the model cannot do within its control envelope (one line: DOF, phase, bound)."""


@dataclass(frozen=True)
class SynthOptions:
    """The task. ``steps``: single-support runs in the result (None: as captured);
    ``control``: the learner's family (``auto``: bang-slope-bang or the extremal, the
    lesser energy); ``envelope_margin``: see :data:`ENVELOPE_MARGIN`; ``clearance_m``:
    the swing soles' clearance the task lifts them to (None: as captured; see
    :data:`synth.gait.task.CLEARANCE_M`)."""

    step_length_scale: float = 1.0
    rate_scale: float = 1.0
    steps: int | None = None
    control: str = "bang-slope-bang"
    envelope_margin: float = ENVELOPE_MARGIN
    clearance_m: float | None = CLEARANCE_M

    def __post_init__(self) -> None:
        check_gait_changes(self.clearance_m, self.step_length_scale, self.rate_scale)
        if self.steps is not None and not 1 <= self.steps <= 200:
            raise ValueError(f"steps must be 1 to 200, got {self.steps}")
        if self.control not in CONTROLS:
            raise ValueError(f"control must be one of {', '.join(CONTROLS)}")
        if not 0.0 <= self.envelope_margin <= 10.0:
            raise ValueError(f"envelope margin must be 0 to 10, got {self.envelope_margin}")


@dataclass(frozen=True)
class Interval:
    """One solved TPBVP: template frames ``[i0, i1]``, its phase, swing side, time (s)."""

    i0: int
    i1: int
    phase: str
    swing: str
    T_s: float
    solution: Solution


@dataclass(frozen=True)
class SynthResult:
    motion: Motion
    captured: Motion
    template: Motion
    intervals: list[Interval]
    dynamics: dict  # (phase, swing) -> {dof: DofDynamics}
    envelopes: dict  # (phase, swing, dof) -> (lo, hi, "levels" | "capture")
    options: SynthOptions
    controls: np.ndarray  # (n_frames, 7) the solved u on the output frames, rad/s^2
    timings_s: dict = field(default_factory=dict)
    swings: list = field(default_factory=list)  # the clearance edit's SwingEdits


def _sample(sol: Solution, t_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles and controls of ``sol`` at ``t_rel`` (s from its start): ``(m, n_dof)`` each."""
    t, q, v, u = sol.sample(SAMPLES_PER_MOVEMENT)
    angles = CubicHermiteSpline(t, q, v, axis=0)(t_rel)
    controls = np.stack([np.interp(t_rel, t, u[:, i]) for i in range(u.shape[1])], axis=-1)
    return angles, controls


def synthesise_gait(captured: Motion, model, options: SynthOptions) -> SynthResult:
    """The gait task of ``options`` synthesised on ``model``'s identified model (a
    ``pipeline.formats.model_io.ModelFile``; None: Winter's gravity throughout).

    Raises
    ------
    SynthInfeasible
        When the capture has no steps, or a movement cannot be met within its envelope.
    """
    started = time.perf_counter()
    captured, _ = with_foot_phases(captured)
    if not np.any(np.asarray(captured.phase) == "SS"):
        raise SynthInfeasible("the motion has no detectable steps (no single support phase)")
    try:
        scale = 1.0
        if options.step_length_scale != 1.0:  # the stride, not the angles, is the task
            scale = angle_scale_for_stride(
                captured, steps=options.steps, stride_scale=options.step_length_scale
            )
        template = task_template(captured, steps=options.steps, step_length_scale=scale)
        swings = []
        if options.clearance_m is not None:
            template, swings = cleared_template(
                template, captured, model, clearance_m=options.clearance_m
            )
    except (TaskRefused, ModelUnusable) as exc:  # the capture's, the file's; others are ours
        raise SynthInfeasible(str(exc)) from None
    plan = _plan(captured, template, model, options)
    rate, dynamics, envelopes = plan.rate, plan.dynamics, plan.envelopes
    t_plan = time.perf_counter()
    t0 = template.time_s[0]
    t_out, angles, controls, intervals = _solve_movements(plan, captured.fps, options.control)
    t_solve = time.perf_counter()
    motion = _planted(template, angles, t0 + t_out, rate)
    motion = motion.with_(
        source={
            **captured.source,
            "synthesised": {
                "step_length_scale": options.step_length_scale,
                "angle_scale": scale,
                "rate_scale": rate,
                "steps": options.steps,
                "control": options.control,
                "clearance_m": options.clearance_m,
            },
        }
    )
    timings = {
        "plan_s": t_plan - started,
        "solve_s": t_solve - t_plan,
        "plant_s": time.perf_counter() - t_solve,
        "total_s": time.perf_counter() - started,
    }
    return SynthResult(
        motion,
        captured,
        template,
        intervals,
        dynamics,
        envelopes,
        options,
        controls,
        timings,
        swings,
    )


@dataclass(frozen=True)
class _Plan:
    """The task's movements before solving: the template's states (``q``, ``v``, ``a``:
    ``(n, 7)``), knots, phases, each phase's dynamics, envelopes and model, and ``f``
    along the path (``path_f``: per phase ``(n, 7)``)."""

    template: Motion
    rate: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    knots: np.ndarray
    phase: np.ndarray
    side: np.ndarray
    dynamics: dict
    envelopes: dict
    models: dict
    path_f: dict


def _plan(captured: Motion, template: Motion, model_doc, options: SynthOptions) -> _Plan:
    """The knots, models and envelopes of the task ``template`` of ``captured``."""
    rate = options.rate_scale
    q_t = template.angles_rad
    v_t, a_t = derivatives(template)
    knots = shared_knots(template)
    phase, side = np.asarray(template.phase), swing_side(template)
    keys = sorted({(str(p), str(s)) for p, s in zip(phase, side, strict=True)})
    try:
        dynamics = {
            k: phase_dynamics(model_doc, captured.skeleton, phase=k[0], swing=k[1]) for k in keys
        }
    except TermError as exc:  # the model file's terms, not ours
        raise SynthInfeasible(f"model.json: {exc}") from None
    envelopes = envelopes_of(captured, dynamics, options.envelope_margin)
    models = {k: phase_model(d) for k, d in dynamics.items()}
    knots = split_knots(knots, phase, side, dynamics, q_t, v_t, template.time_s)
    # each phase's f along the task's path, on every frame (the learner's starts)
    path_f = {
        k: np.stack([model_f(d[dof], q_t, rate * v_t) for dof in SEGMENTS], axis=1)
        for k, d in dynamics.items()
    }
    return _Plan(
        template, rate, q_t, v_t, a_t, knots, phase, side, dynamics, envelopes, models, path_f
    )


def _solve_movements(plan: _Plan, fps: float, control: str):
    """Every movement of ``plan`` solved by the learner (one that does not converge is
    halved): ``(t_out (m,) s, angles (m, 7), controls (m, 7), intervals)``."""
    template, rate, q_t, v_t, a_t = plan.template, plan.rate, plan.q, plan.v, plan.a
    phase, side, envelopes, dynamics = plan.phase, plan.side, plan.envelopes, plan.dynamics
    knots = plan.knots
    t0 = template.time_s[0]
    duration = (template.time_s[-1] - t0) / rate
    n_out = int(np.floor(duration * fps + 1e-3)) + 1
    t_out = np.arange(n_out) / fps
    angles = np.zeros((n_out, len(SEGMENTS)))
    controls = np.zeros((n_out, len(SEGMENTS)))
    intervals = []
    knots = [int(k) for k in knots]
    m = 0
    while m < len(knots) - 1:
        a, b = knots[m], knots[m + 1]
        key = (str(phase[a]), str(side[a]))
        goals = tuple(
            DofGoal(
                q0=float(q_t[a, j]),
                qf=float(q_t[b, j]),
                v0=float(rate * v_t[a, j]),
                vf=float(rate * v_t[b, j]),
                u_max=max(abs(envelopes[(*key, dof)][0]), abs(envelopes[(*key, dof)][1])),
            )
            for j, dof in enumerate(SEGMENTS)
        )
        ta, tb = (template.time_s[a] - t0) / rate, (template.time_s[b] - t0) / rate
        where = (
            f"{key[0]}{f' ({key[1]} swing)' if key[1] else ''} movement at "
            f"{t0 + ta:.3f}-{t0 + tb:.3f} s"
        )
        # Newton starts from the control the model needs to follow the task's path
        ends = np.array([a, b])
        start = np.stack(
            [
                (rate**2 * a_t[ends, j] + plan.path_f[key][ends, j]) / dyn.gain
                for j, dyn in enumerate(dynamics[key][d] for d in SEGMENTS)
            ]
        )
        need = partial(least_bounds, plan, key, goals, a, float(tb - ta))
        sol = _solve(
            plan.models[key], goals, float(tb - ta), control, where=where, start_u=start, need=need
        )
        if sol is None:  # the shooting found no solution, whatever the bounds: halve it
            if b - a < 2:
                raise SynthInfeasible(f"{where}: the learner does not converge on this model")
            knots.insert(m + 1, (a + b) // 2)
            continue
        last = m == len(knots) - 2
        sel = (t_out >= ta - 1e-9) & ((t_out <= tb + 0.5 / fps) if last else (t_out < tb - 1e-9))
        angles[sel], controls[sel] = _sample(sol, t_out[sel] - ta)
        intervals.append(Interval(int(a), int(b), *key, float(tb - ta), sol))
        m += 1
    return t_out, angles, controls, intervals


def _solve(
    model, goals, T: float, control: str, *, where: str, start_u=None, need=None
) -> Solution | None:
    """The movement's energy-optimal controls within the envelope bounds; None when the
    shooting does not converge even with the bounds lifted (x 100); ``SynthInfeasible``
    naming the DOFs and the bounds they would need when only the bounds stop it: the
    least bound of any control (``need()``, per DOF) beside the energy optimum's peak."""
    n_steps = max(MIN_STEPS, int(np.ceil(STEPS_PER_S * T)))
    try:
        return fixed_time(
            Movement(model, goals, n_steps=n_steps), T, family=control, start_u=start_u
        )
    except Infeasible as exc:
        first = exc
    wide = tuple(DofGoal(g.q0, g.qf, g.v0, g.vf, u_max=100 * g.u_max) for g in goals)
    try:
        sol = fixed_time(Movement(model, wide, n_steps=n_steps), T, family=control, start_u=start_u)
    except Infeasible:
        return None
    _, _, _, u = sol.sample(SAMPLES_PER_MOVEMENT)
    peak = np.abs(u).max(axis=0)
    if not np.any(peak > [g.u_max for g in goals]):  # the bounded start failed, not the bound
        return sol
    least = need() if need is not None else [float("nan")] * len(goals)
    over = [
        f"{dof} needs |u| {n:.0f} rad/s^2 > its envelope bound {g.u_max:.0f} (any control; "
        f"the energy optimum {p:.0f}; f taken along the task's path)"
        for dof, p, n, g in zip(model.dofs, peak, least, goals, strict=True)
        if n > g.u_max
    ]
    within = [
        f"{dof} |u| {p:.0f} > {g.u_max:.0f}"
        + (f", though {n:.0f} would do" if np.isfinite(n) else " (the least bound not found)")
        for dof, p, n, g in zip(model.dofs, peak, least, goals, strict=True)
        if p > g.u_max and not n > g.u_max
    ]
    if not over:  # a control within every bound exists: the learner did not find it
        raise SynthInfeasible(
            f"{where}: the learner finds no control within the envelopes ({'; '.join(within)}; "
            f"{first})"
        )
    raise SynthInfeasible(f"{where}: {'; '.join(over)} ({first})")


def _planted(template: Motion, angles: np.ndarray, time_s: np.ndarray, rate: float) -> Motion:
    """The solved angles on the output frames, the hip from the foot plant, the stance
    legs holding the planted feet."""
    t0 = template.time_s[0]
    reference = resampled(template, t0 + (time_s - t0) * rate, time_s=time_s)
    motion = reference.with_(angles_rad=angles)
    motion = motion.with_(hip_xy_m=planted_hip(motion, reference=reference))
    motion = plant_feet(motion)
    return motion.with_(events=gait_events(motion.time_s, motion.contact))


__all__ = [
    "ENVELOPE_MARGIN",
    "DofDynamics",
    "Interval",
    "SynthInfeasible",
    "SynthOptions",
    "SynthResult",
    "synthesise_gait",
]
