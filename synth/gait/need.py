"""The control a movement may use and the least it needs.

The *envelope* of a DOF and phase (:func:`envelopes_of`) bounds the synthesis's
controls: the control the model needs to follow the capture there, widened.

A movement of one DOF from ``(q0, v0)`` to ``(qf, vf)`` in ``T`` on model (3),
``q_ddot = g u - f``, with ``f`` taken along a path (the task's), is within reach of
``|u| <= B`` only if ``B`` is at least the optimum of a linear program: ``min B`` over
piecewise-constant ``u`` on :data:`LP_SAMPLES` equal steps with ``|u| <= B`` and the
two end conditions (velocity and position, both linear in ``u``). No test-control family
(bang-slope-bang, the extremal, ...) can do the movement within a smaller bound; a
refusal names this bound beside the energy optimum's peak.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import swing_side

from ..control.gait_models import capture_envelope

#: The envelope's widening on each side, as a share of its range: the identified levels
#: are the means of piecewise-constant controls over whole primitive movements, and a
#: continuous control of the same impulse over a movement spans about its level +- half
#: the step between neighbouring levels.
ENVELOPE_MARGIN = 0.5
#: Least half-width of an envelope, rad/s^2 (a DOF whose levels are all equal).
MIN_ENVELOPE_RADPS2 = 1.0

#: Equal steps of the piecewise-constant control of the linear program.
LP_SAMPLES = 120


def midpoints_s(T_s: float) -> np.ndarray:
    """The program's step midpoints from the movement's start, ``(LP_SAMPLES,)`` s."""
    return (np.arange(LP_SAMPLES) + 0.5) * (T_s / LP_SAMPLES)


def least_bound_radps2(
    q0: float, qf: float, v0: float, vf: float, T_s: float, gain: float, f: np.ndarray
) -> float:
    """The least ``B`` with ``|u| <= B`` that takes ``q_ddot = gain u - f`` from
    ``(q0, v0)`` to ``(qf, vf)`` in ``T_s``; ``f``: ``(LP_SAMPLES,)`` at
    :func:`midpoints_s`, rad/s^2."""
    n, dt = LP_SAMPLES, T_s / LP_SAMPLES
    t = midpoints_s(T_s)
    cost = np.r_[np.zeros(n), 1.0]
    a_eq = np.zeros((2, n + 1))
    a_eq[0, :n], a_eq[1, :n] = gain * dt, gain * (T_s - t) * dt
    b_eq = [vf - v0 + f.sum() * dt, qf - q0 - v0 * T_s + ((T_s - t) * f).sum() * dt]
    a_ub = np.block([[np.eye(n), -np.ones((n, 1))], [-np.eye(n), -np.ones((n, 1))]])
    bounds = [(None, None)] * n + [(0.0, None)]
    res = linprog(cost, A_ub=a_ub, b_ub=np.zeros(2 * n), A_eq=a_eq, b_eq=b_eq, bounds=bounds)
    return float(res.x[-1]) if res.success else float("nan")


def derivatives(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    return v, np.gradient(v, motion.time_s, axis=0)


def envelopes_of(captured: Motion, dynamics: dict, margin: float) -> dict:
    """Per ``(phase, swing, dof)``: ``(lo, hi, from)`` of the control envelope, widened by
    ``margin`` x its range on each side (at least :data:`MIN_ENVELOPE_RADPS2`).

    The envelope is the control the model used needs to follow the capture over that
    phase's frames (:func:`synth.control.gait_models.capture_envelope`), which the identified
    piecewise-constant levels (their means over each primitive movement) lie inside;
    a phase the capture does not show takes the DOF's whole clip.
    """
    v, a = derivatives(captured)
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


def least_bounds(plan, key, goals, a: int, T: float) -> list[float]:
    """Per DOF the least ``|u|`` bound any control needs for the movement of ``goals``
    starting at template frame ``a`` and lasting ``T`` s (:mod:`synth.gait.need`; ``f``
    along the task's path)."""
    t = plan.template.time_s[a] + plan.rate * midpoints_s(T)
    return [
        least_bound_radps2(
            g.q0,
            g.qf,
            g.v0,
            g.vf,
            T,
            plan.dynamics[key][dof].gain,
            np.interp(t, plan.template.time_s, plan.path_f[key][:, j]),
        )
        for j, (dof, g) in enumerate(zip(SEGMENTS, goals, strict=True))
    ]
