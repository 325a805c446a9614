"""The identified model of every DOF in a gait phase, as model (3) for the learner.

For a phase (``DS``, ``TO``, ``SS``, ``L``) and its swing side, each DOF takes the model
the identification wrote for that phase and the DOF's role (the swing or stance leg;
the trunk has none), read through :func:`pipeline.formats.model_io.pick_phase`. Model (3) is
``q_ddot = g u - f(q, q_dot)``: the ``u_<dof>`` coefficient is the gain ``g``; terms of the
hip's frame are read with the hip at rest; terms with an acceleration (``*_ddot``, the
couplings of the identification's library) are not functions of ``(q, q_dot)`` and are
left out, listed in ``dropped`` (the learned control carries what they did). A DOF
whose phase the identification did not model (skipped as too short, or refused) takes
Winter's gravity about the segment's pivot (the proximal joint of a free segment, the
distal end of a stance thigh or shank, none for a stance foot), and says why.

The *control envelope* of a DOF and phase is the range of the control its model
needs: the identified levels (``control.levels``) where the identification fitted
them, else the inverse dynamics of the capture under the model used
(``u = (q_ddot + f) / g`` over the phase's frames; see :func:`capture_envelope`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pipeline import SEGMENTS, Skeleton
from pipeline.core.terms import TermError, hip_at_rest, parse_term
from pipeline.formats.model_io import ModelFile, PhaseEntry, pick_phase

from .anthropometry import gravity_coefficient, gravity_coefficient_distal
from .model import ReducedModel


@dataclass(frozen=True)
class DofDynamics:
    """One DOF's model (3) in one phase and role, and where it came from.

    ``f_terms``: ``f = sum(coef * term)``; ``source``: ``"identified"`` or ``"default"``
    (then ``reason`` says why); ``envelope``: ``(lo, hi)`` of the identified control
    levels, or None where the identification gave none.
    """

    dof: str
    phase: str
    role: str | None
    source: str
    f_terms: tuple
    gain: float
    reason: str = ""
    dropped: tuple = ()
    envelope: tuple[float, float] | None = None

    def describe(self) -> dict:
        return {
            "dof": self.dof,
            "phase": self.phase,
            "role": self.role,
            "source": self.source,
            "reason": self.reason,
            "f": [[t, float(c)] for t, c in self.f_terms],
            "gain": self.gain,
            "dropped_terms": list(self.dropped),
            "envelope_identified": None if self.envelope is None else list(self.envelope),
        }


def role_of(dof: str, swing: str) -> str | None:
    """``"swing"`` / ``"stance"`` for a leg DOF given the swing side, None for the trunk
    and in double support (where the identification gives the legs no role)."""
    if dof == "trunk" or swing not in ("l", "r"):
        return None
    return "swing" if dof.endswith(f"_{swing}") else "stance"


def default_terms(dof: str, role: str | None, skeleton: Skeleton) -> tuple:
    """Winter's gravity of ``dof`` about its pivot, ``((term, coef),)`` (empty: none)."""
    kind = dof.split("_")[0]
    length = skeleton.length(dof)
    if dof == "trunk" or role == "swing":
        return ((f"cos({dof})", gravity_coefficient(kind, length)),)
    if kind == "foot":  # a stance (or double-support) foot rests on the ground
        return ()
    return ((f"cos({dof})", gravity_coefficient_distal(kind, length)),)


def _identified(dof: str, phase: str, role: str | None, entry: PhaseEntry) -> DofDynamics:
    gain, f, dropped = 0.0, [], []
    names = set(SEGMENTS) | {f"{d}_dot" for d in SEGMENTS}
    for text, coef in entry.rhs:
        if text.strip() == f"u_{dof}":
            gain += float(coef)
            continue
        rest = parse_term(hip_at_rest(text))
        if not rest.variables <= names:  # accelerations, another DOF's control
            dropped.append(text)
            continue
        f.append((rest.text, -float(coef)))  # q_ddot = g u - f
    us = [level[2] for level in entry.control_levels]
    envelope = (min(us), max(us)) if us else None
    if gain == 0.0:
        raise TermError(f"DOF {dof} [{phase}]: the rhs has no u_{dof} term")
    return DofDynamics(
        dof, phase, role, "identified", tuple(f), gain, dropped=tuple(dropped), envelope=envelope
    )


def phase_dynamics(
    model: ModelFile | None, skeleton: Skeleton, *, phase: str, swing: str
) -> dict[str, DofDynamics]:
    """Every DOF's model (3) in ``phase`` with ``swing`` the swing side (``""`` in DS).

    ``model``: a checked ``model.json`` (:func:`pipeline.formats.model_io.read_model`), or
    None for Winter's gravity throughout.
    """
    out = {}
    for dof in SEGMENTS:
        role = role_of(dof, swing)
        entry = None
        reason = "no model.json given"
        phases = model.phases(dof) if model is not None else None
        if phases is not None:
            entry = pick_phase(phases, phase=phase, role=role)
            if entry is not None and role is not None and entry.role not in (role, None):
                entry = None  # pick_phase's fall-back to the other role: not this leg's
            refused = [p for p in phases if p.phase == phase and not p.identified]
            key = f"{dof}/{phase}" + (f":{role}" if role else "")
            skipped = model.skip_reason(key)
            reason = (
                f"refused by the identification ({refused[0].reason})"
                if refused
                else f"not identified ({skipped})"
                if skipped is not None
                else "not identified"
            )
        elif model is not None:
            reason = "the DOF is not in model.json (it does not move)"
        if entry is not None:
            out[dof] = _identified(dof, phase, role, entry)
        else:
            out[dof] = DofDynamics(
                dof, phase, role, "default", default_terms(dof, role, skeleton), 1.0, reason=reason
            )
    return out


def phase_model(dynamics: dict[str, DofDynamics]) -> ReducedModel:
    """Model (3) of the DOFs of ``dynamics`` (in :data:`SEGMENTS` order)."""
    dofs = tuple(d for d in SEGMENTS if d in dynamics)
    return ReducedModel.from_terms(
        {d: list(dynamics[d].f_terms) for d in dofs}, gains={d: dynamics[d].gain for d in dofs}
    )


@lru_cache(maxsize=1024)
def _term(text: str):
    """The parsed term of ``text`` (the models' few terms, parsed once)."""
    return parse_term(text)


def model_f(dyn: DofDynamics, angles_rad: np.ndarray, velocity_radps: np.ndarray) -> np.ndarray:
    """``f`` of one DOF's model on frames, ``(n,)``; ``angles_rad``, ``velocity_radps``:
    ``(n, 7)`` in :data:`SEGMENTS` order."""
    values = {d: angles_rad[:, j] for j, d in enumerate(SEGMENTS)}
    values.update({f"{d}_dot": velocity_radps[:, j] for j, d in enumerate(SEGMENTS)})
    total = np.zeros(len(angles_rad))
    for text, coef in dyn.f_terms:
        total = total + float(coef) * _term(text)(values)
    return total


def capture_envelope(
    dyn: DofDynamics,
    angles_rad: np.ndarray,
    velocity_radps: np.ndarray,
    accel_radps2: np.ndarray,
    frames: np.ndarray,
) -> tuple[float, float]:
    """``(lo, hi)`` of the control the model needs to follow the capture on ``frames``:
    ``u = (q_ddot + f) / g`` (arrays ``(n_frames, 7)``)."""
    j = SEGMENTS.index(dyn.dof)
    f = model_f(dyn, angles_rad[frames], velocity_radps[frames])
    u = (accel_radps2[frames, j] + f) / dyn.gain
    return float(u.min()), float(u.max())
