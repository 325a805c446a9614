"""The model-term language of DESIGN.md, parsed safely and compiled to numpy.

A term is an expression over segment angles by name (``thigh_r``), velocities
(``thigh_r_dot``), accelerations (``thigh_r_ddot``), controls (``u_thigh_r``), the
hip's position and its derivatives (``hip_x``, ``hip_y_dot``, ``hip_y_ddot``, m and
m/s, m/s²), the functions ``sin cos abs sign``, numbers, ``+ - * / **`` and parentheses. It is
parsed with :mod:`ast`, checked against that grammar, and evaluated by walking
the tree with numpy — never with ``eval``: a model file may come from anyone.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

FUNCTIONS: Mapping[str, Callable[[np.ndarray], np.ndarray]] = {
    "sin": np.sin,
    "cos": np.cos,
    "abs": np.abs,
    "sign": np.sign,
}
_BINARY = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
}
_NAME = re.compile(r"^(u_)?([a-z][a-z0-9]*(?:_[lr])?)(_dot|_ddot)?$|^hip_[xy](_dot|_ddot)?$")
_HIP = re.compile(r"^hip_[xy](_dot|_ddot)$")


class TermError(ValueError):
    """A term outside the language (bad syntax, an unknown name or function)."""


@dataclass(frozen=True)
class Term:
    """A parsed term: its text, the variables it reads, and a numpy evaluator."""

    text: str
    variables: frozenset[str]
    _tree: ast.AST

    def __call__(self, values: Mapping[str, np.ndarray | float]) -> np.ndarray:
        """Evaluate with ``values`` mapping variable names to arrays (broadcast together)."""
        missing = self.variables - set(values)
        if missing:
            raise TermError(f"term {self.text!r} needs {', '.join(sorted(missing))}")
        with np.errstate(all="ignore"):
            return np.asarray(_evaluate(self._tree, values), dtype=float)


def _evaluate(node: ast.AST, values):
    if isinstance(node, ast.Expression):
        return _evaluate(node.body, values)
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return values[node.id]
    if isinstance(node, ast.UnaryOp):
        operand = _evaluate(node.operand, values)
        return -operand if isinstance(node.op, ast.USub) else +operand
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_evaluate(node.left, values), _evaluate(node.right, values))
    if isinstance(node, ast.Call):
        return FUNCTIONS[node.func.id](_evaluate(node.args[0], values))
    raise TermError(f"unsupported node {type(node).__name__}")  # unreachable after checking


def _check(node: ast.AST, text: str, names: set[str], allowed: set[str] | None) -> None:
    if isinstance(node, ast.Expression):
        _check(node.body, text, names, allowed)
    elif isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise TermError(f"term {text!r}: only numbers are allowed as constants")
    elif isinstance(node, ast.Name):
        if node.id in FUNCTIONS or not _NAME.match(node.id):
            raise TermError(f"term {text!r}: {node.id!r} is not a variable name")
        if allowed is not None and node.id not in allowed:
            raise TermError(f"term {text!r}: unknown variable {node.id!r}")
        names.add(node.id)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        _check(node.operand, text, names, allowed)
    elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, text, names, allowed)
        _check(node.right, text, names, allowed)
    elif isinstance(node, ast.Call):
        if (
            not (isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS)
            or len(node.args) != 1
            or node.keywords
        ):
            raise TermError(f"term {text!r}: only sin, cos, abs, sign of one argument")
        _check(node.args[0], text, names, allowed)
    else:
        raise TermError(f"term {text!r}: {type(node).__name__} is not allowed")


def parse_term(text: str, *, allowed: set[str] | frozenset[str] | None = None) -> Term:
    """Parse ``text`` into a :class:`Term`; raises :class:`TermError` outside the language.

    ``allowed``, when given, is the set of variable names the term may use.
    """
    if not isinstance(text, str) or not text.strip() or len(text) > 500:
        raise TermError(f"term {text!r}: expected a non-empty expression string")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise TermError(f"term {text!r}: not a valid expression") from None
    names: set[str] = set()
    _check(tree, text, names, set(allowed) if allowed is not None else None)
    return Term(text.strip(), frozenset(names), tree)


def hip_at_rest(text: str) -> str:
    """``text`` with the hip's velocities and accelerations set to 0 (a fixed hip).

    Model (3) of the learner has no hip: a term of the hip's frame (the apparent
    gravity ``cos(q)*(9.81 + hip_y_ddot) - sin(q)*hip_x_ddot``) becomes plain gravity.
    """
    term = parse_term(text)
    if not any(_HIP.match(v) for v in term.variables):
        return term.text

    class _Rest(ast.NodeTransformer):
        def visit_Name(self, node: ast.Name) -> ast.AST:
            return ast.Constant(0.0) if _HIP.match(node.id) else node

    return ast.unparse(_Rest().visit(ast.parse(term.text, mode="eval")))


def evaluate_rhs(rhs: list[tuple[str, float]], values: Mapping[str, np.ndarray]) -> np.ndarray:
    """``sum(coef * term)`` of a model's right-hand side."""
    total = 0.0
    for text, coef in rhs:
        total = total + float(coef) * parse_term(text)(values)
    return np.asarray(total, dtype=float)
