"""A blend's displacement solved on the subject's identified model (``blend --model``).

Without a model the transition's displacement is the minimum ``∫Δq̈²`` one (``Δq̈ = Δu``,
eq. 4-6 with the dynamics' change neglected). On model (3), ``q̈ = g u − f(q, q̇)``, the
control change that carries the displacement is ``g Δu = Δq̈ + f(q̄ + Δq, q̄̇ + Δq̇) −
f(q̄, q̄̇)``: gravity and the couplings of the moved posture are the model's to pay. Each
frame takes the model of its phase and swing side
(:func:`synth.control.gait_models.phase_dynamics`: the identified terms, Winter's gravity
where none); ``Δf`` is linearised about the base (central differences, every DOF's
angle and velocity), so the knot states of all DOFs that minimise ``Σ_i ∫ (g_i Δu_i)²
dt`` over the frames come from one least-squares solve; the control change is then
evaluated with the model's own, nonlinear ``f`` for the bounds.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import swing_side
from pipeline.core.terms import parse_term
from pipeline.formats.model_io import ModelFile

from ..control.gait_models import phase_dynamics
from .displacement import displacement_operator

EPS = 1e-5


#: Samples per frame the control change is measured on (a movement of one frame has no
#: frame inside its pulses: measured on the frames alone, its knots would cost nothing).
SUBSAMPLES = 8


class _ModelF:
    """``f`` of every DOF on every sample under its sample's phase model (``phase``,
    ``side``: ``(n,)`` labels)."""

    def __init__(self, phase: np.ndarray, side: np.ndarray, skeleton, doc: ModelFile) -> None:
        self.groups = []  # (samples, {dof: [(Term, coef), ...]})
        for ph, sw in sorted({(str(p), str(s)) for p, s in zip(phase, side, strict=True)}):
            rows = np.flatnonzero((phase == ph) & (side == sw))
            dyns = phase_dynamics(doc, skeleton, phase=ph, swing=sw if ph != "DS" else "")
            terms = {d: [(parse_term(t), float(c)) for t, c in dyns[d].f_terms] for d in SEGMENTS}
            self.groups.append((rows, terms))

    def __call__(self, angles_rad: np.ndarray, velocity_radps: np.ndarray) -> np.ndarray:
        """``(n, 7)`` rad/s²: ``f`` at the states ``(n, 7)`` each."""
        out = np.zeros_like(angles_rad)
        for rows, terms in self.groups:
            values = {d: angles_rad[rows, j] for j, d in enumerate(SEGMENTS)}
            values.update({f"{d}_dot": velocity_radps[rows, j] for j, d in enumerate(SEGMENTS)})
            for j, d in enumerate(SEGMENTS):
                for term, coef in terms[d]:
                    out[rows, j] += coef * term(values)
        return out

    def jacobians(self, angles_rad, velocity_radps) -> tuple[np.ndarray, np.ndarray]:
        """``(∂f_i/∂q_j, ∂f_i/∂q̇_j)``, ``(n, 7, 7)`` each, by central differences."""
        n = len(angles_rad)
        jq, jv = np.zeros((n, 7, 7)), np.zeros((n, 7, 7))
        for j in range(7):
            for arr, jac, is_q in ((angles_rad, jq, True), (velocity_radps, jv, False)):
                up, down = arr.copy(), arr.copy()
                up[:, j] += EPS
                down[:, j] -= EPS
                if is_q:
                    diff = self(up, velocity_radps) - self(down, velocity_radps)
                else:
                    diff = self(angles_rad, up) - self(angles_rad, down)
                jac[:, :, j] = diff / (2 * EPS)
        return jq, jv


def model_displacement(
    base: Motion, knots: list, fixed: list[np.ndarray], doc: ModelFile, *, shape
):
    """The knot states of every DOF's displacement on the model.

    Parameters
    ----------
    base : Motion
        The motion displaced (its phases pick each frame's model).
    knots : list of (n_knots,) int
        Per DOF (in :data:`SEGMENTS` order) its knot frames.
    fixed : list of (2 n_knots,) float
        Per DOF its knot states with the fixed ones set (the first and last knot) and
        the others zero; the others are solved.
    shape : PulseShape

    Returns
    -------
    x : list of (2 n_knots,) float
        Per DOF its knot states.
    control : (n_samples, 7) float, rad/s²
        The model's control change ``g Δu = Δq̈ + Δf`` (nonlinear ``f``) on
        :data:`SUBSAMPLES` samples per frame.
    rate : (n_samples - 1, 7) float, rad/s³
        Its rate between neighbouring samples, 0 where the phase model changes between
        them (there ``Δf`` steps from one model's to the next's: no control's rate).
    """
    n = base.n_frames
    grid = np.arange((n - 1) * SUBSAMPLES + 1) / SUBSAMPLES
    t = np.interp(grid, np.arange(n), base.time_s)
    frame = np.minimum(np.floor(grid).astype(int), n - 1)
    spline = CubicSpline(base.time_s, base.angles_rad, axis=0)  # smooth velocities between frames
    angles, velocity = spline(t), spline(t, 1)
    f = _ModelF(np.asarray(base.phase)[frame], swing_side(base)[frame], base.skeleton, doc)
    jq, jv = f.jacobians(angles, velocity)
    ops = [displacement_operator(t, SUBSAMPLES * np.asarray(k), shape=shape) for k in knots]
    w = np.sqrt(np.gradient(t))
    m = len(t)
    free = [np.arange(2, len(x) - 2) for x in fixed]
    offsets = np.r_[0, np.cumsum([len(c) for c in free])]
    rows = np.zeros((7 * m, offsets[-1]))
    rhs = np.zeros(7 * m)
    for i in range(7):  # g Δu_i = du_i x_i + Σ_j (∂f_i/∂q_j dq_j + ∂f_i/∂q̇_j dv_j) x_j
        block = slice(i * m, (i + 1) * m)
        for j in range(7):
            a = (i == j) * ops[j].du + jq[:, i, j, None] * ops[j].dq + jv[:, i, j, None] * ops[j].dv
            rows[block, offsets[j] : offsets[j + 1]] = w[:, None] * a[:, free[j]]
            rhs[block] -= w * (a @ fixed[j])
    sol = np.linalg.lstsq(rows, rhs, rcond=None)[0] if offsets[-1] else np.zeros(0)
    xs = []
    for j in range(7):
        x = fixed[j].copy()
        x[free[j]] = sol[offsets[j] : offsets[j + 1]]
        xs.append(x)
    dq = np.stack([op.dq @ x for op, x in zip(ops, xs, strict=True)], axis=1)
    dv = np.stack([op.dv @ x for op, x in zip(ops, xs, strict=True)], axis=1)
    du = np.stack([op.du @ x for op, x in zip(ops, xs, strict=True)], axis=1)
    control = du + f(angles + dq, velocity + dv) - f(angles, velocity)
    rate = np.diff(control, axis=0) / np.diff(t)[:, None]
    label = np.char.add(
        np.asarray(base.phase)[frame].astype(str), swing_side(base)[frame].astype(str)
    )
    rate[label[1:] != label[:-1]] = 0.0
    return xs, control, rate
