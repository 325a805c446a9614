"""The knots of a re-synthesis: where its TPBVPs begin and end on the capture's frames.

Every DOF's primitive-movement knots together (:mod:`synth.control.primitives`), each
interval between them cut further where its phase's model diverges fast.
"""

from __future__ import annotations

import itertools

import numpy as np

from pipeline import SEGMENTS, Motion

from ..control.gait_models import DofDynamics, model_f
from ..control.primitives import primitive_movements

#: A movement is split into equal parts (at the task's states on the frames between)
#: so that each part lasts at most this many time constants of its model's fastest
#: unstable mode (``lambda = sqrt(-df_i/dq_i)`` where positive): the shooting's
#: sensitivity to its parameters grows like ``exp(lambda T)``.
MAX_UNSTABLE_LAMBDA_T = 0.5


def shared_knots(motion: Motion) -> np.ndarray:
    """Every DOF's primitive-movement knots together, ``(n_knots,)`` frames."""
    moves = primitive_movements(motion)
    return np.array(sorted({k for ms in moves.values() for m in ms for k in (m.i0, m.i1)}))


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
