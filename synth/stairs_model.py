"""Model (3) of the stairs' learned DOFs: Winter gravity about each segment's pivot, or the
identified swing dynamics of a ``model.json`` (``rotosynth stairs --model``)."""

from __future__ import annotations

from pipeline.skeleton import ANTHROPOMETRY, Skeleton

from .anthropometry import GRAVITY_MPS2
from .model import ReducedModel


def identified_swing_terms(doc: dict) -> dict[str, list[tuple[str, float]]]:
    """From an identification ``model.json`` document, per DOF the ``f`` terms of its first
    SS model that model (3) can use: no accelerations (``_ddot``), no controls. SS models
    the identification refused (``"identified": false``) are skipped; a DOF left
    without one takes the Winter gravity default (:func:`gravity_model`).

    Raises ``ValueError`` when the document holds no identified SS model.
    """
    from pipeline.model_io import check_model, pick_phase
    from pipeline.terms import hip_at_rest, parse_term

    check_model(doc)
    out = {}
    for dof, entry in doc["dofs"].items():
        # the swing leg's model where the legs have roles, else the one SS model
        ss = pick_phase(entry["phases"], phase="SS", role="swing")
        if ss is None:
            continue
        terms = []
        for text, coef in ss["rhs"]:
            term = parse_term(hip_at_rest(text))  # model (3) has no hip
            if any(v.endswith("_ddot") or v.startswith("u_") for v in term.variables):
                continue
            terms.append((term.text, -float(coef)))  # q_ddot = u - f
        out[dof] = terms
    if not out:
        raise ValueError("the model holds no identified SS (single-support) models")
    return out


def gravity_model(
    dofs: tuple[str, ...], skeleton: Skeleton, pivots: dict, identified: dict | None = None
) -> ReducedModel:
    """Model (3) of ``dofs`` with Winter gravity: ``f = ±c cos(q)`` about each segment's
    pivot (``pivots[dof]``: "proximal" for a free segment, "distal" for a stance segment
    turning about its lower end, None for none). ``identified``: identified ``f`` terms
    (:func:`identified_swing_terms`) used instead for free segments whose terms read
    only ``dofs``."""
    from pipeline.terms import parse_term

    names = set(dofs) | {f"{d}_dot" for d in dofs}
    f = {}
    for dof in dofs:
        terms = (identified or {}).get(dof)
        if (
            pivots.get(dof) == "proximal"
            and terms is not None
            and all(parse_term(t).variables <= names for t, _ in terms)
        ):
            f[dof] = list(terms)
            continue
        kind = dof.split("_")[0]
        length = skeleton.length(dof)
        lc = ANTHROPOMETRY[kind]["com_from_proximal"] * length
        rg = ANTHROPOMETRY[kind]["gyration_about_com"] * length
        pivot = pivots.get(dof)
        if pivot is None:
            f[dof] = []
        elif pivot == "proximal":
            f[dof] = [(f"cos({dof})", GRAVITY_MPS2 * lc / (lc**2 + rg**2))]
        else:
            ld = length - lc
            f[dof] = [(f"cos({dof})", -GRAVITY_MPS2 * ld / (ld**2 + rg**2))]
    return ReducedModel.from_terms(f)


__all__ = ["gravity_model", "identified_swing_terms"]
