"""Model terms compiled to a small stack bytecode that the numba integrator evaluates.

The bytecode is built from the *checked* syntax tree of :mod:`pipeline.core.terms` (numbers,
variables, ``+ - * / **``, ``sin cos abs sign``): nothing is passed to ``eval``.
Variables are numbered ``q_0..q_{n-1}, qdot_0.., u_0..`` for the DOFs of a system.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass

import numpy as np

from pipeline.core.terms import Term, TermError, parse_term

OP_CONST, OP_VAR, OP_ADD, OP_SUB, OP_MUL, OP_DIV, OP_POW, OP_NEG = range(8)
OP_SIN, OP_COS, OP_ABS, OP_SIGN = range(8, 12)
_BIN = {ast.Add: OP_ADD, ast.Sub: OP_SUB, ast.Mult: OP_MUL, ast.Div: OP_DIV, ast.Pow: OP_POW}
_FUN = {"sin": OP_SIN, "cos": OP_COS, "abs": OP_ABS, "sign": OP_SIGN}


def variable_index(name: str, dofs: tuple[str, ...]) -> int:
    """Index of a variable in the integrator's ``[q, qdot, u]`` vector."""
    n = len(dofs)
    if name.startswith("u_") and name[2:] in dofs:
        return 2 * n + dofs.index(name[2:])
    if name.endswith("_ddot"):
        raise TermError(f"acceleration term {name!r}: the learner's model (3) has f(q, q_dot)")
    if name.endswith("_dot") and name[:-4] in dofs:
        return n + dofs.index(name[:-4])
    if name in dofs:
        return dofs.index(name)
    raise TermError(f"{name!r} is not a DOF of this system ({', '.join(dofs)})")


def _emit(node: ast.AST, dofs, ops: list[int], args: list[float]) -> None:
    if isinstance(node, ast.Expression):
        _emit(node.body, dofs, ops, args)
    elif isinstance(node, ast.Constant):
        ops.append(OP_CONST)
        args.append(float(node.value))
    elif isinstance(node, ast.Name):
        ops.append(OP_VAR)
        args.append(float(variable_index(node.id, dofs)))
    elif isinstance(node, ast.UnaryOp):
        _emit(node.operand, dofs, ops, args)
        if isinstance(node.op, ast.USub):
            ops.append(OP_NEG)
            args.append(0.0)
    elif isinstance(node, ast.BinOp):
        _emit(node.left, dofs, ops, args)
        _emit(node.right, dofs, ops, args)
        ops.append(_BIN[type(node.op)])
        args.append(0.0)
    elif isinstance(node, ast.Call):
        _emit(node.args[0], dofs, ops, args)
        ops.append(_FUN[node.func.id])
        args.append(0.0)
    else:  # unreachable: parse_term checked the tree
        raise TermError(f"unsupported {type(node).__name__}")


@dataclass(frozen=True, eq=False)
class Program:
    """Bytecode of ``n_dof`` right-hand sides, one contiguous slice per DOF.

    ``ops``/``args`` hold the code; ``starts[i]:starts[i + 1]`` is DOF i's sum.
    """

    ops: np.ndarray
    args: np.ndarray
    starts: np.ndarray


def compile_sums(sums: list[list[tuple[Term | str, float]]], dofs: tuple[str, ...]) -> Program:
    """Compile ``sum(coef * term)`` per DOF; an empty sum evaluates to 0."""
    ops: list[int] = []
    args: list[float] = []
    starts = [0]
    for terms in sums:
        ops.append(OP_CONST)
        args.append(0.0)
        for term, coef in terms:
            t = term if isinstance(term, Term) else parse_term(term)
            _emit(t._tree, dofs, ops, args)
            ops += [OP_CONST, OP_MUL, OP_ADD]
            args += [float(coef), 0.0, 0.0]
        starts.append(len(ops))
    return Program(
        np.asarray(ops, np.int64), np.asarray(args, np.float64), np.asarray(starts, np.int64)
    )
