"""Model (3) of the stairs' learned DOFs: Winter gravity about each segment's pivot, with
the subject's identified terms where they carry to stair postures
(``rotosynth stairs --model``).

Which terms come from the subject: a free segment (the trunk, the swing leg: turning
about its proximal joint) takes the terms of its identified SS swing model that the
identification marked *physical and extends* (``extent``, :mod:`identify.extent`:
own or apparent gravity, the coupling to the segment it hangs from; determined by the
bagged ensemble; the rigid-body sign) and whose coefficient a rigid segment of this
figure can have: ``d / (d**2 + rho**2) <= 1 / (2 rho)`` for gravity (``g`` times that for
a plain ``cos(q)``), ``L_j`` times that for the coupling to segment ``j``, with ``rho``
the segment's Winter radius of gyration. Acceleration couplings (``*_ddot``) are not
functions of ``(q, q_dot)`` and stay out. Where the subject's gravity is not taken,
Winter's is; a stance segment (the chain rooted at the stance foot, turning about
its distal end) always takes Winter's, as the identification's stance models turn
about the hip in the hip's frame. Every choice is listed (:class:`TermChoice`).
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.core.skeleton import ANTHROPOMETRY, Skeleton
from pipeline.formats.model_io import ModelFile, TermMark

from ..control.anthropometry import GRAVITY_MPS2, gravity_coefficient, gravity_coefficient_distal
from ..control.model import ReducedModel

PARENT = {"shank": "thigh", "foot": "shank"}  # the segment each hangs from
ACCELERATION = TermMark(
    kind="coupling",
    extends=False,
    why="an acceleration coupling: model (3) is in (q, q_dot); the learned control carries it",
)


@dataclass(frozen=True)
class TermChoice:
    """One term of a free segment's ``f`` (``f = sum coef * term``) and where it came
    from: ``source`` ``"subject"``, ``"default"`` (Winter) or ``"unused"`` (a subject
    term left out), and ``why``."""

    dof: str
    term: str
    coef: float
    source: str
    why: str

    def as_json(self) -> dict:
        return {
            "dof": self.dof,
            "term": self.term,
            "coef": self.coef,
            "source": self.source,
            "why": self.why,
        }


def identified_swing_terms(doc: ModelFile) -> dict[str, list[tuple[str, float]]]:
    """From an identification ``model.json`` (:class:`ModelFile`), per DOF the ``f`` terms of its first
    SS model that model (3) can use: no accelerations (``_ddot``), no controls. SS models
    the identification refused (``"identified": false``) are skipped.

    Raises ``ValueError`` when the document holds no identified SS model.
    """
    out = {}
    for dof, (_entry, usable) in _swing_entries(doc).items():
        out[dof] = [(text, coef) for text, coef, mark in usable if mark is not ACCELERATION]
    if not out:
        raise ValueError("the model holds no identified SS (single-support) models")
    return out


def _swing_entries(doc: ModelFile) -> dict:
    """Per DOF its SS swing entry and its ``(f term, f coef, extent mark or None)``
    (:data:`ACCELERATION` the mark of a term with an acceleration)."""
    from pipeline.core.terms import hip_at_rest, parse_term
    from pipeline.formats.model_io import pick_phase

    out = {}
    for dof, phases in doc.dofs:
        ss = pick_phase(phases, phase="SS", role="swing")
        if ss is None:
            continue
        marks = ss.extent or [None] * len(ss.rhs)
        usable = []
        for (text, coef), mark in zip(ss.rhs, marks, strict=True):
            term = parse_term(hip_at_rest(text))  # model (3) has no hip
            if any(v.startswith("u_") for v in term.variables):
                continue
            if any(v.endswith("_ddot") for v in term.variables):
                mark = ACCELERATION
            usable.append((term.text, -float(coef), mark))  # q_ddot = u - f
        out[dof] = (ss, usable)
    return out


def _bound(dof: str, term: str, kind: str, skeleton: Skeleton) -> float:
    """The largest ``|coef|`` a rigid segment of this figure gives ``term`` (1/s^2)."""
    segment = dof.split("_")[0]
    rho = ANTHROPOMETRY[segment]["gyration_about_com"] * skeleton.length(dof)
    if kind == "coupling":
        side = dof[len(segment) :]
        return skeleton.length(PARENT[segment] + side) / (2.0 * rho)
    # the apparent gravity carries g inside its term: its coefficient is d / (d^2 + rho^2)
    return (1.0 if f"{GRAVITY_MPS2:g}" in term else GRAVITY_MPS2) / (2.0 * rho)


def subject_terms(doc: ModelFile, skeleton: Skeleton) -> dict[str, tuple[TermChoice, ...]]:
    """Per free segment of ``doc``'s model (or of the skeleton), the ``f`` terms the
    stairs use and every subject term left out, each with why (module doc)."""
    entries = _swing_entries(doc)
    out = {}
    for dof in ("trunk", "thigh_l", "shank_l", "foot_l", "thigh_r", "shank_r", "foot_r"):
        choices, gravity = [], False
        entry, usable = entries.get(dof, (None, []))
        for text, coef, mark in usable:
            if mark is None:
                why = "model.json has no extent marks (written before them): re-identify"
                choices.append(TermChoice(dof, text, coef, "unused", why))
                continue
            if not mark.extends:
                choices.append(TermChoice(dof, text, coef, "unused", mark.why))
                continue
            bound = _bound(dof, text, mark.kind, skeleton)
            if abs(coef) > bound:
                why = f"|coef| {abs(coef):.3g} beyond a rigid {dof}'s {bound:.3g} 1/s^2"
                choices.append(TermChoice(dof, text, coef, "unused", why))
                continue
            gravity = gravity or mark.kind == "gravity"
            choices.append(TermChoice(dof, text, coef, "subject", mark.why))
        if not gravity:
            why = (
                "no identified SS swing model"
                if entry is None
                else "the subject's gravity term does not extend"
            )
            kind = dof.split("_")[0]
            c = gravity_coefficient(kind, skeleton.length(dof))
            choices.append(TermChoice(dof, f"cos({dof})", c, "default", f"Winter; {why}"))
        out[dof] = tuple(choices)
    return out


def stance_defaults() -> list[dict]:
    """The listing of the stance chain's terms: Winter's throughout, and why."""
    why = (
        "the stance leg is rooted at its foot (gravity about the distal end); the "
        "identification's stance models turn about the hip in the hip's frame"
    )
    return [{"dof": "stance thigh, shank", "source": "default", "why": f"Winter; {why}"}]


def gravity_model(
    dofs: tuple[str, ...],
    skeleton: Skeleton,
    pivots: dict,
    subject: dict[str, tuple[TermChoice, ...]] | None = None,
) -> ReducedModel:
    """Model (3) of ``dofs`` with Winter gravity: ``f = ±c cos(q)`` about each segment's
    pivot (``pivots[dof]``: "proximal" for a free segment, "distal" for a stance segment
    turning about its lower end, None for none). ``subject``: the choices of
    :func:`subject_terms` for the free segments (their terms that read a DOF not learned
    here are left out: that DOF follows the key postures)."""
    from pipeline.core.terms import parse_term

    names = set(dofs) | {f"{d}_dot" for d in dofs}
    f = {}
    for dof in dofs:
        kind = dof.split("_")[0]
        length = skeleton.length(dof)
        pivot = pivots.get(dof)
        if pivot == "proximal" and subject is not None and dof in subject:
            f[dof] = [
                (c.term, c.coef)
                for c in subject[dof]
                if c.source != "unused" and parse_term(c.term).variables <= names
            ]
        elif pivot is None:
            f[dof] = []
        elif pivot == "proximal":
            f[dof] = [(f"cos({dof})", gravity_coefficient(kind, length))]
        else:
            f[dof] = [(f"cos({dof})", gravity_coefficient_distal(kind, length))]
    return ReducedModel.from_terms(f)


__all__ = [
    "TermChoice",
    "gravity_model",
    "identified_swing_terms",
    "stance_defaults",
    "subject_terms",
]
