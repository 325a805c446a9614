"""A gait task from a capture: the boundary states of every primitive movement moved
to a new step length, rate and number of steps (the kinematic plan that
:mod:`synth.gait.resynth` then solves on the identified model).

* **Steps** (``steps``): a step is a single-support run (its SS, then L, DS and TO up to
  the next SS). Fewer steps than the clip holds cut it at the start of the next SS;
  more continue the gait cycle: the clip's last whole cycle (from an SS start to the
  next SS start of the same leg), its drift over the cycle removed (angles and hip
  height, linearly), is repeated with the hip moved on by the cycle's advance.
* **Step length** (``step_length_scale`` S): thigh and shank angles about the vertical
  and their velocities times S (``q + pi/2 -> S (q + pi/2)``, as ``edit
  --step-length-scale`` scales its knots); feet and trunk keep theirs.
* **Rate** (``rate_scale`` R): movement times divided by R, velocities times R.
* **Clearance** (``clearance_m``): the swing soles lifted as the clearance edit lifts
  them (:func:`synth.edit.clearance.clear_swings`: the swing leg's SS knot states
  displaced, minimum angle change, within the edit's ``Δu`` bounds: with a model
  ``F × R_u`` of each DOF's identified swing control, else the capture's own peaks), on
  the task's frames with the hip planted; the movements are then solved between the
  lifted knot states.
"""

from __future__ import annotations

import numpy as np

from pipeline import SEGMENTS, SIDES, Motion
from pipeline.core.phases import gait_events, runs

from ..control.primitives import primitive_movements
from ..edit.bounds import MODEL_FRACTION, edit_bounds
from ..edit.clearance import SwingEdit, clear_swings
from ..edit.footplant import planted_hip

#: The clearance a synthesis lifts its swing soles to by default, m: the clearance edit's
#: own default (``rotosynth run --clearance``).
CLEARANCE_M = 0.02


class TaskRefused(ValueError):
    """The capture cannot give the task asked (too few steps or strides in it)."""


SCALED_DOFS = ("thigh_l", "shank_l", "thigh_r", "shank_r")


def ss_starts(motion: Motion) -> list[int]:
    """First frames of the single-support runs, in order."""
    return [a for label, a, _ in runs(np.asarray(motion.phase)) if label == "SS"]


def _cycle_copy(motion: Motion, a: int, b: int, copies: int) -> Motion:
    """``motion[:a]`` followed by ``copies`` drift-free copies of frames ``[a, b)`` and
    the first frame of one more."""
    period = b - a
    k = np.arange(period)
    ramp = (k / period)[:, None]
    drift = motion.angles_rad[b] - motion.angles_rad[a]
    cycle_q = motion.angles_rad[a:b] - ramp * drift
    hip = motion.hip_xy_m
    advance = hip[b, 0] - hip[a, 0]
    cycle_hip = hip[a:b].copy()
    cycle_hip[:, 1] -= ramp[:, 0] * (hip[b, 1] - hip[a, 1])
    q = [motion.angles_rad[:a]]
    h = [hip[:a]]
    for c in range(copies):
        q.append(cycle_q)
        h.append(cycle_hip + np.array([c * advance, 0.0]))
    q.append(cycle_q[:1])
    h.append(cycle_hip[:1] + np.array([copies * advance, 0.0]))
    contact = np.concatenate(
        [motion.contact[:a]] + [motion.contact[a:b]] * copies + [motion.contact[a : a + 1]]
    )
    phase = np.concatenate(
        [motion.phase[:a]] + [motion.phase[a:b]] * copies + [motion.phase[a : a + 1]]
    )
    n = len(contact)
    t = motion.time_s[0] + np.arange(n) / motion.fps
    return motion.with_(
        time_s=t,
        hip_xy_m=np.concatenate(h),
        angles_rad=np.concatenate(q),
        contact=contact,
        phase=phase,
        events=gait_events(t, contact),
    )


def with_steps(motion: Motion, steps: int) -> Motion:
    """The gait cut or continued to ``steps`` single-support runs, ending at the first
    frame of the next one (see the module doc).

    Raises :class:`TaskRefused` when more steps are asked than the clip holds and it has
    no whole gait cycle to continue.
    """
    starts = ss_starts(motion)
    if steps < len(starts):
        return motion.frames(0, starts[steps] + 1)
    if len(starts) < 3:
        raise TaskRefused(
            f"{steps} steps asked, the clip holds {len(starts)} and no whole gait cycle "
            "(two single-support runs of each leg) to continue"
        )
    # the last whole cycle: from the third-last SS start to the last one
    a, b = starts[-3], starts[-1]
    have = len(starts) - 3  # SS runs before a
    copies = int(np.ceil((steps + 1 - have) / 2))
    long = _cycle_copy(motion, a, b, copies)
    return with_steps(long, steps) if len(ss_starts(long)) > steps else long


def scaled_step_length(angles_rad: np.ndarray, scale: float) -> np.ndarray:
    """Thigh and shank angles scaled about the vertical: ``(n, 7)`` rad."""
    out = np.array(angles_rad, dtype=float, copy=True)
    for dof in SCALED_DOFS:
        j = SEGMENTS.index(dof)
        out[:, j] = -np.pi / 2 + scale * (out[:, j] + np.pi / 2)
    return out


def task_template(motion: Motion, *, steps: int | None, step_length_scale: float) -> Motion:
    """The capture with its steps and step length moved to the task, on the capture's
    own frame times (the rate is applied when the movements are solved). The hip's
    forward travel is scaled with the step length (the foot plant sets the hip later)."""
    out = motion if steps is None else with_steps(motion, steps)
    if step_length_scale != 1.0:
        hip = out.hip_xy_m.copy()
        hip[:, 0] = hip[0, 0] + step_length_scale * (hip[:, 0] - hip[0, 0])
        out = out.with_(
            angles_rad=scaled_step_length(out.angles_rad, step_length_scale), hip_xy_m=hip
        )
    return out


def cleared_template(
    template: Motion,
    captured: Motion,
    model,
    *,
    clearance_m: float,
    fraction: float = MODEL_FRACTION,
) -> tuple[Motion, list[SwingEdit]]:
    """``template`` with every swing sole lifted to ``clearance_m`` where the bounds allow
    (module doc), and the swings' edits (a swing short of it says the bound it needs).

    The ``Δu`` bounds are the captured motion's (:func:`synth.edit.bounds.edit_bounds`
    with ``model`` (a ``ModelFile``) and ``fraction``), the hip the task's own foot plant."""
    planted = template.with_(hip_xy_m=planted_hip(template))
    bounds = edit_bounds(captured, model=model, fraction=fraction)
    angles, swings = clear_swings(
        planted, primitive_movements(planted), clearance_m=clearance_m, bounds=bounds
    )
    return template.with_(angles_rad=angles), swings


def heel_strike_x_m(motion: Motion, contact: np.ndarray) -> dict[str, list[float]]:
    """Per side, the heel's x at each heel strike of ``contact`` (its first frame), m."""
    pts = motion.points()
    out = {}
    for i, side in enumerate(SIDES):
        onsets = np.flatnonzero(np.diff(np.asarray(contact)[:, i].astype(int)) == 1) + 1
        out[side] = [float(pts[f"heel_{side}"][k, 0]) for k in onsets]
    return out


def strides_m(motion: Motion, contact: np.ndarray | None = None) -> list[float]:
    """Stride lengths (heel strike to the next of the same foot), m."""
    xs = heel_strike_x_m(motion, motion.contact if contact is None else contact)
    return [float(d) for side in SIDES for d in np.diff(xs[side])]


def planted_stride_m(template: Motion) -> float:
    """Mean stride of ``template`` with its hip from the foot plant, m."""
    return float(np.mean(strides_m(template.with_(hip_xy_m=planted_hip(template)))))


def angle_scale_for_stride(
    motion: Motion, *, steps: int | None, stride_scale: float, iterations: int = 6
) -> float:
    """The thigh/shank angle scale (about the vertical) whose planted template strides
    ``stride_scale`` times the capture's mean stride (secant iterations; a stride is
    not linear in the angles: ``sin`` and the foot's roll).

    Raises :class:`TaskRefused` when the capture holds no whole stride.
    """
    captured = strides_m(motion)
    if not captured:
        raise TaskRefused("the motion holds no whole stride (two heel strikes of one foot)")
    target = stride_scale * float(np.mean(captured))

    def miss(s: float) -> float:
        return planted_stride_m(task_template(motion, steps=steps, step_length_scale=s)) - target

    s0, s1 = 1.0, stride_scale
    f0, f1 = miss(s0), miss(s1)
    for _ in range(iterations):
        if abs(f1) < 1e-4 * target or f1 == f0:
            break
        s0, s1, f0 = s1, s1 - f1 * (s1 - s0) / (f1 - f0), f1
        f1 = miss(s1)
    return float(s1)
