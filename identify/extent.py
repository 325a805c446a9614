"""Which identified terms carry to new postures (``model.json``'s ``extent``).

An identified term is *physical and extends* when it is a rigid-body term whose form
holds at any posture and whose coefficient the capture determined:

* **kind** (from its form): ``gravity`` — the DOF's own ``cos(q)``, or the apparent
  gravity ``cos(q)*(9.81 + hip_y_ddot) - sin(q)*hip_x_ddot`` of the hip's frame;
  ``coupling`` — ``sin(q_i - q_j)*q_j_dot**2`` or ``cos(q_i - q_j)*q_j_ddot`` with ``j`` the
  segment the DOF hangs from (thigh → shank → foot); the rest is a fit of the phase:
  ``damping`` (the DOF's own velocity: dissipation at the capture's speeds),
  ``constant``, ``posture`` (``sin(q)`` or another segment's angle: a stiffness about
  the captured postures), and couplings between segments that share the hip as their
  root (no rigid-body term links them in the hip's frame);
* **determined** (from the bagged ensemble): kept in at least ``INCLUSION_MIN`` of the
  bagged models and ``|coef| >= SIGNIFICANCE_SIGMAS * coef_std`` (its sign known at 2
  sigma);
* **sign** (from rigid-body mechanics, ``q_ddot = sum coef * term``): gravity restores a
  segment hanging from its proximal joint (trunk, thighs about the hip, swinging
  shank and foot: ``coef < 0``) and topples one standing on its distal end (a stance
  shank or foot: ``coef > 0``); the inertial coupling of a segment to the one it hangs
  from has ``coef < 0`` (``-m d_i L_j / I_i`` for both forms).

A term that passes all three is marked ``extends``; the reader (the synthesis) adds
the magnitude bound of the figure's own segments (:func:`synth.stairs.model`), which
needs the segment lengths that the identification does not know.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.core.skeleton import GRAVITY_MPS2
from pipeline.core.terms import parse_term

INCLUSION_MIN = 0.9  # the term kept in >= 90 % of the bagged models (18 of 20)
SIGNIFICANCE_SIGMAS = 2.0  # |coef| >= 2 ensemble standard deviations: the sign is known
PARENT = {"shank": "thigh", "foot": "shank"}  # the segment each hangs from (its joint)


@dataclass(frozen=True)
class TermExtent:
    """One ``rhs`` term's mark: ``kind``, ``extends`` and ``why`` (one phrase)."""

    kind: str
    extends: bool
    why: str

    def as_json(self) -> dict:
        return {"kind": self.kind, "extends": self.extends, "why": self.why}


def term_kind(dof: str, text: str) -> tuple[str, bool]:
    """The kind of ``text`` in ``dof``'s equation and whether its form is a rigid-body
    term that holds at any posture."""
    term = parse_term(text)
    names = term.variables
    hip = {v for v in names if v.startswith("hip_")}
    rest = names - hip
    compact = text.replace(" ", "")
    if rest == {f"u_{dof}"}:
        return "control", True
    if not rest:
        return "constant", False
    if rest == {dof}:
        if compact == f"cos({dof})" or (f"{GRAVITY_MPS2:g}" in compact and hip):
            return "gravity", True
        return "posture", False
    if rest <= {f"{dof}_dot"}:
        return "damping", False
    others = {v.removesuffix("_ddot").removesuffix("_dot") for v in rest} - {dof}
    if len(others) == 1 and dof in rest:
        (other,) = others
        kind, side = dof.split("_")[0], dof[len(dof.split("_")[0]) :]
        physical = PARENT.get(kind) is not None and other == PARENT[kind] + side
        return "coupling", physical
    return "posture", False


def expected_sign(dof: str, kind: str, role: str | None) -> int:
    """The sign of the ``rhs`` coefficient rigid-body mechanics gives (0: none)."""
    if kind == "coupling":
        return -1
    if kind != "gravity":
        return 0
    segment = dof.split("_")[0]
    standing = role == "stance" and segment in ("shank", "foot")
    return 1 if standing else -1


def mark_terms(dof: str, entry: dict) -> list[TermExtent]:
    """The marks of an identified ``model.json`` phase entry's ``rhs``, aligned with it."""
    rhs = entry.get("rhs") or []
    n = len(rhs)
    std = list(entry.get("coef_std") or [0.0] * n)
    inclusion = list(entry.get("inclusion") or [1.0] * n)
    out = []
    for (text, coef), sd, inc in zip(rhs, std, inclusion, strict=True):
        kind, physical = term_kind(dof, text)
        if kind == "control":
            out.append(TermExtent(kind, True, "the control"))
            continue
        if not physical:
            why = {
                "damping": "damping at the capture's speeds: a fit of this phase",
                "constant": "a constant: a fit of this phase",
                "coupling": "no rigid-body coupling between these segments",
            }.get(kind, "a stiffness about the captured postures: a fit of this phase")
            out.append(TermExtent(kind, False, why))
            continue
        sd = 0.0 if sd is None else float(sd)
        if float(inc) < INCLUSION_MIN:
            why = f"kept in {100 * float(inc):.0f} % of the bagged models (< {100 * INCLUSION_MIN:.0f} %)"
            out.append(TermExtent(kind, False, why))
            continue
        if abs(float(coef)) < SIGNIFICANCE_SIGMAS * sd:
            why = f"coefficient {float(coef):.3g} +- {sd:.2g}: sign not determined"
            out.append(TermExtent(kind, False, why))
            continue
        sign = expected_sign(dof, kind, entry.get("role"))
        if sign and sign * float(coef) < 0:
            why = f"coefficient {float(coef):.3g}: the sign contradicts rigid-body {kind}"
            out.append(TermExtent(kind, False, why))
            continue
        why = (
            f"physical {kind}, kept in {100 * float(inc):.0f} % of the bagged models, "
            f"coefficient {float(coef):.3g} +- {sd:.2g}"
        )
        out.append(TermExtent(kind, True, why))
    return out


__all__ = [
    "INCLUSION_MIN",
    "SIGNIFICANCE_SIGMAS",
    "TermExtent",
    "expected_sign",
    "mark_terms",
    "term_kind",
]
