"""``model.json`` read back: the one reader of the identification's file and the one
rule for which phase model a DOF's dynamics come from.

The writer is ``identify.report.write_model`` (layout: ``docs/design.md``, "model.json").
Readers (model (3) for ``solve``/``edit``, the stairs' swing terms) all go through
:func:`read_model` and :func:`pick_phase`, so they agree on what a file means.
"""

from __future__ import annotations

import math
import os

from ..core.errors import BadInput
from .tomlio import read_json


class ModelFileError(BadInput, ValueError):
    """A ``model.json`` that cannot be used; the message names the file and the field."""


def read_model(path: str | os.PathLike) -> dict:
    """The document of the ``model.json`` at ``path``, its layout checked: a ``dofs``
    table whose every DOF lists ``phases``, each with a ``phase`` name and an ``rhs``
    of ``[term, coefficient]`` pairs (unless marked ``"identified": false``)."""
    try:
        doc = read_json(path, what="model")
    except BadInput as exc:
        raise ModelFileError(str(exc)) from None
    check_model(doc, where=str(path))
    return doc


def check_model(doc, *, where: str = "model.json") -> None:
    """Raise :class:`ModelFileError` unless ``doc`` has the layout of :func:`read_model`."""
    dofs = doc.get("dofs") if isinstance(doc, dict) else None
    if not isinstance(dofs, dict) or not dofs:
        raise ModelFileError(f"{where}: not a model.json (needs a non-empty 'dofs' table)")
    for dof, entry in dofs.items():
        phases = entry.get("phases") if isinstance(entry, dict) else None
        if not isinstance(phases, list):
            raise ModelFileError(f"{where}: DOF {dof} lists no 'phases'")
        for i, p in enumerate(phases):
            at = f"{where}: DOF {dof}, phase entry {i}"
            if not isinstance(p, dict) or not isinstance(p.get("phase"), str):
                raise ModelFileError(f"{at}: needs a 'phase' name")
            if not p.get("identified", True):
                continue
            rhs = p.get("rhs")
            if not isinstance(rhs, list) or not all(_is_term(t) for t in rhs):
                raise ModelFileError(f"{at}: 'rhs' must be a list of [term, coefficient]")
            control = p.get("control", {})
            levels = control.get("levels", []) if isinstance(control, dict) else None
            if not (isinstance(levels, list) and all(_is_level(v) for v in levels)):
                raise ModelFileError(
                    f"{at}: 'control' must be a table whose 'levels' list [t0_s, t1_s, u]"
                )
            extent = p.get("extent")
            if extent is not None and not (
                isinstance(extent, list)
                and len(extent) == len(rhs)
                and all(_is_mark(m) for m in extent)
            ):
                raise ModelFileError(
                    f"{at}: 'extent' must list one {{kind, extends, why}} per rhs term"
                )


def _is_number(value) -> bool:
    """A finite JSON number (not a boolean)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_term(item) -> bool:
    return (
        isinstance(item, list | tuple)
        and len(item) == 2
        and isinstance(item[0], str)
        and _is_number(item[1])
    )


def _is_level(item) -> bool:
    return isinstance(item, list | tuple) and len(item) == 3 and all(map(_is_number, item))


def _is_mark(item) -> bool:
    return (
        isinstance(item, dict)
        and isinstance(item.get("kind"), str)
        and isinstance(item.get("extends"), bool)
        and isinstance(item.get("why"), str)
    )


def term_extent(entry: dict) -> list[dict] | None:
    """The ``extent`` marks of a phase entry, aligned with its ``rhs`` (whether each term
    carries to new postures, ``identify.extent``); None for a file written before them."""
    return entry.get("extent")


def pick_phase(
    phases: list[dict], *, phase: str | None = None, role: str | None = None
) -> dict | None:
    """The phase model a DOF's dynamics come from: among the entries named ``phase``
    (any, if None) that the identification kept (not ``"identified": false``), the
    first of ``role`` (where the legs have roles, e.g. ``"swing"``), else the first
    listed; None where there is none."""
    kept = [
        p for p in phases if (phase is None or p["phase"] == phase) and p.get("identified", True)
    ]
    if role is not None:
        return next((p for p in kept if p.get("role") == role), kept[0] if kept else None)
    return kept[0] if kept else None


def has_phase(phases: list[dict], phase: str | None) -> bool:
    """Whether the DOF lists ``phase`` at all (identified or not)."""
    return phase is None or any(p["phase"] == phase for p in phases)
