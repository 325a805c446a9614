"""Re-synthesis of a gait from its identified model (``rotosynth synth``).

The capture is cut into the paper's primitive movements (:mod:`synth.primitives`: per
step TO, SS split where the swing shank and thigh velocities change sign, L, DS; each
DOF split further where its own velocity changes sign). The knots of all DOFs
together cut the clip into intervals in which no DOF's velocity changes sign; each
interval is one TPBVP of all seven DOFs at once (so they finish together), on model
(3) of its phase (:mod:`synth.gait_models`: the identified terms of each DOF's phase
and role, Winter's gravity where the identification gave none), from the captured
boundary states moved to the task (:mod:`synth.gait_task`) and solved by the learner
under the energy criterion (``sum int u^2 dt``). The controls are bounded by each DOF's
control envelope widened by ``envelope_margin``. The hip then follows from the foot
plant (:func:`synth.footplant.planted_hip`) and the stance legs hold the planted feet
(:func:`synth.footplant.plant_feet`).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import gait_events, swing_side
from pipeline.core.resample import resampled
from pipeline.core.terms import TermError

from .editing import with_foot_phases
from .footplant import plant_feet, planted_hip
from .gait_models import DofDynamics, capture_envelope, model_f, phase_dynamics, phase_model
from .gait_task import TaskRefused, angle_scale_for_stride, task_template
from .learner import CONTROLS, DofGoal, Infeasible, Movement, Solution, fixed_time
from .primitives import primitive_movements

#: The envelope's widening on each side, as a share of its range: the identified levels
#: are the means of piecewise-constant controls over whole primitive movements, and a
#: continuous control of the same impulse over a movement spans about its level +- half
#: the step between neighbouring levels.
ENVELOPE_MARGIN = 0.5
#: Least half-width of an envelope, rad/s^2 (a DOF whose levels are all equal).
MIN_ENVELOPE_RADPS2 = 1.0
SAMPLES_PER_MOVEMENT = 41
#: A movement is split into equal parts (at the task's states on the frames between)
#: so that each part lasts at most this many time constants of its model's fastest
#: unstable mode (``lambda = sqrt(-df_i/dq_i)`` where positive): the shooting's
#: sensitivity to its parameters grows like ``exp(lambda T)``.
MAX_UNSTABLE_LAMBDA_T = 0.5
#: Integrator steps per second of movement (at least ``MIN_STEPS`` per movement).
STEPS_PER_S = 400.0
MIN_STEPS = 12


class SynthInfeasible(ValueError):
    """A task the model cannot do within its control envelope (one line: DOF, phase, bound)."""


@dataclass(frozen=True)
class SynthOptions:
    """The task. ``steps``: single-support runs in the result (None: as captured);
    ``control``: the learner's family (``auto``: bang-slope-bang or the extremal, the
    lesser energy); ``envelope_margin``: see :data:`ENVELOPE_MARGIN`."""

    step_length_scale: float = 1.0
    rate_scale: float = 1.0
    steps: int | None = None
    control: str = "bang-slope-bang"
    envelope_margin: float = ENVELOPE_MARGIN

    def __post_init__(self) -> None:
        if not 0.5 <= self.step_length_scale <= 1.6:
            raise ValueError(f"step-length scale must be 0.5 to 1.6, got {self.step_length_scale}")
        if not 0.25 <= self.rate_scale <= 4.0:
            raise ValueError(f"rate scale must be 0.25 to 4, got {self.rate_scale}")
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


def _derivatives(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    return v, np.gradient(v, motion.time_s, axis=0)


def shared_knots(motion: Motion) -> np.ndarray:
    """Every DOF's primitive-movement knots together, ``(n_knots,)`` frames."""
    moves = primitive_movements(motion)
    return np.array(sorted({k for ms in moves.values() for m in ms for k in (m.i0, m.i1)}))


def unstable_rate(dyns: dict[str, DofDynamics], angles_rad: np.ndarray, velocity_radps) -> float:
    """``max_i sqrt(-df_i/dq_i)`` (1/s, 0 where every DOF is stable) at the states
    ``(n, 7)``: the fastest divergence of a DOF of the model, by central differences."""
    worst = float(np.max(_instability(dyns, angles_rad, velocity_radps)))
    return float(np.sqrt(worst)) if worst > 0 else 0.0


def _instability(dyns: dict[str, DofDynamics], angles_rad: np.ndarray, velocity_radps):
    """Per state the largest ``-df_i/dq_i`` over the DOFs (0 at least), ``(n,)``."""
    worst = np.zeros(len(angles_rad))
    eps = 1e-5
    for dof, dyn in dyns.items():
        if not dyn.f_terms:
            continue
        j = SEGMENTS.index(dof)
        up, down = angles_rad.copy(), angles_rad.copy()
        up[:, j] += eps
        down[:, j] -= eps
        slope = (model_f(dyn, up, velocity_radps) - model_f(dyn, down, velocity_radps)) / (2 * eps)
        worst = np.maximum(worst, -slope)
    return worst


def split_knots(knots, phase, side, dynamics, angles_rad, velocity_radps, time_s) -> np.ndarray:
    """``knots`` with every interval cut into equal parts of at most
    :data:`MAX_UNSTABLE_LAMBDA_T` time constants of its model (frames; one frame at least)."""
    # each phase's model on every knot at once (an interval's rate: the worst of its ends)
    knots = np.asarray(knots, dtype=int)
    keys = [(str(phase[a]), str(side[a])) for a in knots[:-1]]
    worst = {
        key: _instability(dynamics[key], angles_rad[knots], velocity_radps[knots])
        for key in set(keys)
    }
    out = [int(knots[0])]
    for i, (a, b) in enumerate(itertools.pairwise(knots)):
        w = float(max(worst[keys[i]][i], worst[keys[i]][i + 1]))
        lam = float(np.sqrt(w)) if w > 0 else 0.0
        parts = int(
            np.clip(np.ceil(lam * (time_s[b] - time_s[a]) / MAX_UNSTABLE_LAMBDA_T), 1, b - a)
        )
        out += [round(x) for x in np.linspace(a, b, parts + 1)[1:]]
    return np.array(out)


def envelopes_of(captured: Motion, dynamics: dict, margin: float) -> dict:
    """Per ``(phase, swing, dof)``: ``(lo, hi, from)`` of the control envelope, widened by
    ``margin`` x its range on each side (at least :data:`MIN_ENVELOPE_RADPS2`).

    The envelope is the control the model used needs to follow the capture over that
    phase's frames (:func:`synth.gait_models.capture_envelope`), which the identified
    piecewise-constant levels (their means over each primitive movement) lie inside;
    a phase the capture does not show takes the DOF's whole clip.
    """
    v, a = _derivatives(captured)
    phase = np.asarray(captured.phase)
    side = swing_side(captured)
    out = {}
    for (ph, sw), dyns in dynamics.items():
        frames = np.flatnonzero((phase == ph) & (side == sw))
        src = "capture"
        if not frames.size:
            frames, src = np.arange(captured.n_frames), "capture (whole clip)"
        for dof, dyn in dyns.items():
            lo, hi = capture_envelope(dyn, captured.angles_rad, v, a, frames)
            if dyn.envelope is not None:  # the levels lie inside (they are its means)
                lo, hi = min(lo, dyn.envelope[0]), max(hi, dyn.envelope[1])
            pad = max(margin * (hi - lo), MIN_ENVELOPE_RADPS2)
            out[(ph, sw, dof)] = (lo - pad, hi + pad, src)
    return out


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
    except TaskRefused as exc:  # the capture's; any other error is ours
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
        motion, captured, template, intervals, dynamics, envelopes, options, controls, timings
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
    v_t, a_t = _derivatives(template)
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
        sol = _solve(plan.models[key], goals, float(tb - ta), control, where=where, start_u=start)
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


def _solve(model, goals, T: float, control: str, *, where: str, start_u=None) -> Solution | None:
    """The movement's energy-optimal controls within the envelope bounds; None when the
    shooting does not converge even with the bounds lifted (x 100); ``SynthInfeasible``
    naming the DOFs and the bounds they would need when only the bounds stop it."""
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
    over = [
        f"{dof} needs |u| {p:.0f} rad/s^2 > its envelope bound {g.u_max:.0f}"
        for dof, p, g in zip(model.dofs, peak, goals, strict=True)
        if p > g.u_max
    ]
    if not over:  # within the bounds once solved: the bounded start failed, not the bound
        return sol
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
    "DofDynamics",
    "Interval",
    "SynthInfeasible",
    "SynthOptions",
    "SynthResult",
    "synthesise_gait",
]
