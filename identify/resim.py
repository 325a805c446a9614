"""Validation by re-simulation: each identified DOF model integrated over its movements.

Every control interval starts from the measured state ``(q, q̇)`` of its first frame
and is integrated (RK4, one step per frame) with the identified ``f`` and control,
while the other DOFs follow their measurements (interpolated linearly inside a step).
All movements of a DOF are integrated together, as one batch.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pipeline.core.rk4 import rk4_step
from pipeline.core.terms import parse_term


def resimulate(
    dof: str,
    movements: list[tuple[int, int]],
    terms: list[str],
    coef: np.ndarray,
    drive: np.ndarray,
    values: Mapping[str, np.ndarray],
    *,
    dt_s: float,
    held: bool,
    v0: np.ndarray | None = None,
) -> list[np.ndarray]:
    """Re-simulated angle of ``dof`` over each movement.

    Parameters
    ----------
    dof : str
    movements : list of (a, b)
        Frame ranges ``[a, b)``.
    terms : list of str
        Terms of the right-hand side (without the control).
    coef : (n_movements, n_terms) float
        Coefficient of each term in the model of each movement's phase.
    drive : (n_movements, n_frames) float, rad/s²
        The control's contribution to ``q̈`` per frame, for each movement.
    values : dict name -> (n_frames,) float
        Measured angles, velocities and accelerations of every DOF.
    held : bool
        ``drive`` is held over each frame interval (else interpolated linearly).
    v0 : (n_movements,) float, optional
        Initial velocities (default: the measured ``<dof>_dot`` at each start).

    Returns
    -------
    list of (b - a,) float arrays, rad
    """
    if not movements:
        return []
    parsed = [parse_term(t) for t in terms]
    start = np.array([a for a, _ in movements])
    length = np.array([b - a for a, b in movements])
    n_frames = len(values[dof])
    q = np.asarray(values[dof], float)[start].copy()
    v = np.asarray(values[f"{dof}_dot"], float)[start].copy() if v0 is None else np.array(v0)
    exo = {k: np.asarray(x, float) for k, x in values.items() if k not in (dof, f"{dof}_dot")}
    rows = np.arange(len(movements))
    out = np.zeros((len(movements), int(length.max())))
    out[:, 0] = q
    n_mov = len(movements)

    def rate(y, frame):
        qb, vb = y[:n_mov], y[n_mov:]
        i0 = np.minimum(np.floor(frame).astype(int), n_frames - 1)
        i1 = np.minimum(i0 + 1, n_frames - 1)
        w = frame - i0
        env = {k: x[i0] * (1 - w) + x[i1] * w for k, x in exo.items()}
        env[dof], env[f"{dof}_dot"] = qb, vb
        acc = np.zeros_like(qb)
        for j, term in enumerate(parsed):
            acc += coef[:, j] * np.broadcast_to(term(env), qb.shape)
        if held:
            acc = acc + drive[rows, np.minimum(np.floor(frame + 1e-9).astype(int), n_frames - 1)]
        else:
            acc = acc + drive[rows, i0] * (1 - w) + drive[rows, i1] * w
        return np.concatenate([vb, acc])

    y = np.concatenate([q, v])
    with np.errstate(all="ignore"):  # an unstable model may diverge; the caller reports it
        for step in range(int(length.max()) - 1):
            f0 = (start + step).astype(float)
            # one step a frame; a held drive stays at its value of this interval through
            # the whole step, so the last stage reads it just inside the interval
            clock = (f0 + 0.5, f0 + (0.999999 if held else 1.0))
            y = rk4_step(rate, y, f0, dt_s, clock=clock)
            out[:, step + 1] = y[:n_mov]
    return [out[m, : length[m]] for m in range(len(movements))]


def start_velocity(q: np.ndarray, a: int, b: int, *, dt_s: float, frames: int = 6) -> float:
    """Velocity at frame ``a`` from a one-sided cubic through the movement's first frames.

    Inside a movement the control is one level, so ``q`` is smooth there; the kink of
    ``q̇`` at the switch that starts it would bias a centred derivative.
    """
    k = min(frames, b - a)
    if k < 3:
        return float((q[min(a + 1, len(q) - 1)] - q[a]) / dt_s) if len(q) > 1 else 0.0
    t = np.arange(k) * dt_s
    coef = np.polynomial.polynomial.polyfit(t, q[a : a + k], min(3, k - 1))
    return float(coef[1])
