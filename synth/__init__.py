"""Learning control: test controls, simulation, shooting, editing, synthesis (no OpenCV/GL)."""

from pipeline.core.terms import Term, TermError, evaluate_rhs, parse_term

from .control.anthropometry import gravity_coefficient, gravity_terms
from .control.learner import (
    CONTROLS,
    FAMILIES,
    DofGoal,
    Infeasible,
    Movement,
    Solution,
    fixed_time,
    solve_energy_optimal,
    solve_time_optimal,
    time_optimal,
)
from .control.model import ReducedModel, model_from_json
from .control.simulate import Simulator

__all__ = [
    "CONTROLS",
    "FAMILIES",
    "DofGoal",
    "Infeasible",
    "Movement",
    "ReducedModel",
    "Simulator",
    "Solution",
    "Term",
    "TermError",
    "evaluate_rhs",
    "fixed_time",
    "gravity_coefficient",
    "gravity_terms",
    "model_from_json",
    "parse_term",
    "solve_energy_optimal",
    "solve_time_optimal",
    "time_optimal",
]
