"""Learning control: test controls, simulation, shooting, editing, synthesis (no OpenCV/GL)."""

from .terms import Term, TermError, evaluate_rhs, parse_term

__all__ = ["Term", "TermError", "evaluate_rhs", "parse_term"]
