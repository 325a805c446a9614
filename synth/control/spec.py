"""``rotosynth solve`` specs (TOML): read and validated once into a :class:`SolveSpec`."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from pipeline.core.terms import TermError, parse_term
from pipeline.formats.tomlio import read_toml

from .derivative import jacobian_program
from .learner import CONTROLS, COSTS, FAMILIES, DofGoal, Movement
from .model import ReducedModel, model_from_json

_DOF_KEYS = {"q0", "qf", "v0", "vf", "u_max", "du_max", "f"}
_TOP_KEYS = {"objective", "control", "T_s", "cost", "dof", "model", "phase", "n_steps"}


class SpecError(ValueError):
    """A malformed spec; the message names the key."""


@dataclass(frozen=True, eq=False)
class SolveSpec:
    """One point-to-point movement to solve."""

    movement: Movement
    objective: str
    control: str
    T_s: float | None
    cost: str


def _number(table: dict, key: str, where: str, default: float | None = None) -> float | None:
    if key not in table:
        if default is None:
            raise SpecError(f"{where}: missing {key}")
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SpecError(f"{where}.{key}: expected a finite number, got {value!r}")
    return float(value)


def read_spec(path: str | os.PathLike) -> SolveSpec:
    """Parse and check a spec; raises :class:`SpecError` when bad (``BadInput`` for a
    missing or malformed TOML file)."""
    doc = read_toml(path, what="spec")
    unknown = set(doc) - _TOP_KEYS
    if unknown:
        raise SpecError(f"unknown key(s) {', '.join(sorted(unknown))}")
    objective, control, cost = _method(doc)
    T = _number(doc, "T_s", "spec", default=math.nan)
    if objective == "energy":
        if not T > 0:
            raise SpecError("T_s: an energy objective needs a positive prescribed time")
    else:
        T = None
    n_steps = doc.get("n_steps", 200)
    if not isinstance(n_steps, int) or not 10 <= n_steps <= 100000:
        raise SpecError("n_steps: an integer from 10 to 100000")
    dofs = doc.get("dof")
    if not isinstance(dofs, dict) or not dofs:
        raise SpecError("no [dof.<name>] tables")
    goals, f_terms = [], {}
    for name, table in dofs.items():
        goals.append(_dof_goal(table, f"dof.{name}", control=control))
        f_terms[name] = table.get("f", "0")
    model = _model(doc, Path(path).parent, f_terms, control=control)
    return SolveSpec(
        movement=Movement(model, tuple(goals), n_steps=n_steps),
        objective=objective,
        control=control,
        T_s=T,
        cost=cost,
    )


def _method(doc: dict) -> tuple[str, str, str]:
    """The spec's objective, control family and cost, checked against each other."""
    objective = doc.get("objective", "energy")
    if objective not in ("energy", "time"):
        raise SpecError(f"objective must be 'energy' or 'time', got {objective!r}")
    control = doc.get("control", "bang-slope-bang" if objective == "energy" else "bang-bang")
    # the time objective synchronises DOFs with a test-control family; extremal
    # controls are energy extremals, learned at a prescribed time
    allowed = CONTROLS if objective == "energy" else FAMILIES
    if control not in allowed:
        raise SpecError(
            f"control must be one of {', '.join(allowed)} for objective = {objective!r}, "
            f"got {control!r}"
        )
    cost = doc.get("cost", "u2")
    if cost not in COSTS:
        raise SpecError(f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
    if control == "extremal" and cost != "u2":
        raise SpecError("control = 'extremal' minimises int u^2 dt: cost must be 'u2'")
    return objective, control, cost


def _dof_goal(table, where: str, *, control: str) -> DofGoal:
    """One ``[dof.<name>]`` table (``where``) as its boundary states and bounds."""
    if not isinstance(table, dict):
        raise SpecError(f"{where}: expected a table")
    bad = set(table) - _DOF_KEYS
    if bad:
        raise SpecError(f"{where}: unknown key(s) {', '.join(sorted(bad))}")
    u_max = _number(table, "u_max", where)
    du_max = table.get("du_max")
    if du_max is not None:
        du_max = _number(table, "du_max", where)
        if control not in ("bang-slope-bang", "auto"):
            raise SpecError(
                f"{where}.du_max: a slope bound needs control = 'bang-slope-bang' or 'auto'"
            )
    if u_max <= 0 or (du_max is not None and du_max <= 0):
        raise SpecError(f"{where}: u_max and du_max must be positive")
    goal = DofGoal(
        q0=_number(table, "q0", where),
        qf=_number(table, "qf", where),
        v0=_number(table, "v0", where, 0.0),
        vf=_number(table, "vf", where, 0.0),
        u_max=u_max,
        du_max=du_max,
    )
    if not isinstance(table.get("f", "0"), str):
        raise SpecError(f"{where}.f: expected a term string")
    return goal


def _model(doc: dict, folder: Path, f_terms: dict[str, str], *, control: str) -> ReducedModel:
    """The spec's model: its ``model.json`` (``model`` key, relative to the spec's
    ``folder``) or its DOFs' ``f`` terms; an extremal control needs its Jacobian."""
    names = tuple(f_terms)
    allowed = set(names) | {f"{d}_dot" for d in names}
    try:
        if "model" in doc:
            model = model_from_json(folder / str(doc["model"]), phase=doc.get("phase"), dofs=names)
        else:
            for f in f_terms.values():
                parse_term(f, allowed=allowed)
            model = ReducedModel.from_terms(f_terms)
    except TermError as exc:
        raise SpecError(str(exc)) from None
    except ValueError as exc:  # model_from_json: a bad model.json (read_model's refusals)
        raise SpecError(f"model: {exc}") from None
    if control == "extremal":
        try:
            jacobian_program(model.f_terms, model.dofs)
        except ValueError as exc:
            raise SpecError(f"control = 'extremal': {exc}") from None
    return model
