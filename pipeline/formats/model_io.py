"""``model.json`` read back: the one reader of the identification's file, parsed once
into frozen dataclasses, and the one rule for which phase model a DOF's dynamics come
from.

The writer is ``identify.report.write_model`` (layout: ``docs/design.md``, "model.json").
Readers (model (3) for ``solve``/``edit``, the stages' phase models, the stairs' swing
terms) all take a :class:`ModelFile` from :func:`read_model` (or :func:`parse_model` of a
document in memory) and choose through :func:`pick_phase`, so they agree on what a file
means; no stage reads the JSON document itself.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from ..core.errors import BadInput
from .tomlio import read_json


class ModelFileError(BadInput, ValueError):
    """A ``model.json`` that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class TermMark:
    """Whether an ``rhs`` term carries to new postures (``identify.extent``): its
    ``kind`` (gravity, coupling, ...), whether it ``extends`` and ``why``."""

    kind: str
    extends: bool
    why: str


@dataclass(frozen=True)
class PhaseEntry:
    """One ``phases`` entry of a DOF.

    ``rhs``: ``q̈ = Σ coefficient · term`` as ``(term, coefficient)`` pairs (empty where
    the identification refused the phase); ``control_levels``: the identified control's
    ``(t0_s, t1_s, u)`` levels; ``extent``: one :class:`TermMark` per ``rhs`` term (None
    for a file written before them); ``reason``: why a refused phase was refused.
    """

    phase: str
    role: str | None = None
    identified: bool = True
    reason: str = ""
    rhs: tuple[tuple[str, float], ...] = ()
    control_levels: tuple[tuple[float, float, float], ...] = ()
    extent: tuple[TermMark, ...] | None = None


@dataclass(frozen=True)
class ModelFile:
    """A checked ``model.json``: per DOF (in the file's order) its phase entries, and
    the identification's ``skipped`` notes (``"dof"`` or ``"dof/phase[:role]"`` ->
    why); ``where``: the file, for messages."""

    dofs: tuple[tuple[str, tuple[PhaseEntry, ...]], ...]
    skipped: tuple[tuple[str, str], ...] = ()
    where: str = "model.json"

    def names(self) -> tuple[str, ...]:
        """The DOFs the file models, in its order."""
        return tuple(name for name, _ in self.dofs)

    def phases(self, dof: str) -> tuple[PhaseEntry, ...] | None:
        """The phase entries of ``dof``; None where the file has no such DOF."""
        return next((phases for name, phases in self.dofs if name == dof), None)

    def skip_reason(self, key: str) -> str | None:
        """Why the identification skipped ``key`` (None: not skipped)."""
        return next((why for k, why in self.skipped if k == key), None)


def read_model(path: str | os.PathLike) -> ModelFile:
    """The :class:`ModelFile` of the ``model.json`` at ``path``: a ``dofs`` table whose
    every DOF lists ``phases``, each with a ``phase`` name and an ``rhs`` of ``[term,
    coefficient]`` pairs (unless marked ``"identified": false``); any other layout is a
    :class:`ModelFileError` naming the file and the field."""
    try:
        doc = read_json(path, what="model")
    except BadInput as exc:
        raise ModelFileError(str(exc)) from None
    return parse_model(doc, where=str(path))


def parse_model(doc, *, where: str = "model.json") -> ModelFile:
    """The :class:`ModelFile` of the JSON document ``doc`` (layout of :func:`read_model`)."""
    dofs = doc.get("dofs") if isinstance(doc, dict) else None
    if not isinstance(dofs, dict) or not dofs:
        raise ModelFileError(f"{where}: not a model.json (needs a non-empty 'dofs' table)")
    table = []
    for dof, entry in dofs.items():
        phases = entry.get("phases") if isinstance(entry, dict) else None
        if not isinstance(phases, list):
            raise ModelFileError(f"{where}: DOF {dof} lists no 'phases'")
        table.append(
            (
                dof,
                tuple(
                    _phase(p, at=f"{where}: DOF {dof}, phase entry {i}")
                    for i, p in enumerate(phases)
                ),
            )
        )
    skipped = doc.get("skipped", {})
    if not (isinstance(skipped, dict) and all(isinstance(v, str) for v in skipped.values())):
        raise ModelFileError(f"{where}: 'skipped' must be a table of reasons (text)")
    return ModelFile(dofs=tuple(table), skipped=tuple(skipped.items()), where=where)


def _phase(p, *, at: str) -> PhaseEntry:
    """One checked phase entry (``at``: where it is, for the message)."""
    if not isinstance(p, dict) or not isinstance(p.get("phase"), str):
        raise ModelFileError(f"{at}: needs a 'phase' name")
    role, identified, reason = p.get("role"), p.get("identified", True), p.get("reason", "")
    if not (role is None or isinstance(role, str)):
        raise ModelFileError(f"{at}: 'role' must be a name or null")
    if not isinstance(identified, bool) or not isinstance(reason, str):
        raise ModelFileError(f"{at}: 'identified' must be true or false, 'reason' a text")
    if not identified:
        return PhaseEntry(p["phase"], role, identified=False, reason=reason)
    rhs = p.get("rhs")
    if not isinstance(rhs, list) or not all(_is_term(t) for t in rhs):
        raise ModelFileError(f"{at}: 'rhs' must be a list of [term, coefficient]")
    control = p.get("control", {})
    levels = control.get("levels", []) if isinstance(control, dict) else None
    if not (isinstance(levels, list) and all(_is_level(v) for v in levels)):
        raise ModelFileError(f"{at}: 'control' must be a table whose 'levels' list [t0_s, t1_s, u]")
    extent = p.get("extent")
    if extent is not None and not (
        isinstance(extent, list) and len(extent) == len(rhs) and all(_is_mark(m) for m in extent)
    ):
        raise ModelFileError(f"{at}: 'extent' must list one {{kind, extends, why}} per rhs term")
    return PhaseEntry(
        p["phase"],
        role,
        reason=reason,
        rhs=tuple((term, float(coef)) for term, coef in rhs),
        control_levels=tuple(tuple(float(v) for v in level) for level in levels),
        extent=None
        if extent is None
        else tuple(TermMark(m["kind"], m["extends"], m["why"]) for m in extent),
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


def pick_phase(
    phases: tuple[PhaseEntry, ...], *, phase: str | None = None, role: str | None = None
) -> PhaseEntry | None:
    """The phase model a DOF's dynamics come from: among the entries named ``phase``
    (any, if None) that the identification kept (not ``"identified": false``), the
    first of ``role`` (where the legs have roles, e.g. ``"swing"``), else the first
    listed; None where there is none."""
    kept = [p for p in phases if (phase is None or p.phase == phase) and p.identified]
    if role is not None:
        return next((p for p in kept if p.role == role), kept[0] if kept else None)
    return kept[0] if kept else None


def has_phase(phases: tuple[PhaseEntry, ...], phase: str | None) -> bool:
    """Whether the DOF lists ``phase`` at all (identified or not)."""
    return phase is None or any(p.phase == phase for p in phases)
