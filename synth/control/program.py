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
# fused forms (:func:`fuse`): ``top * c``, ``a + top * c``, ``cos x_i``, ``sin x_i``, ``top ** c``
OP_MULC, OP_MULADD, OP_COSV, OP_SINV, OP_POWC = range(12, 17)
_PUSH_ONE = (OP_CONST, OP_VAR, OP_COSV, OP_SINV)  # complete operands: push one value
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


def _fuse_last(out: list[tuple[int, float]]) -> None:
    """Rewrite the end of ``out`` into a fused op where a pattern matches (in place)."""
    ops = [o for o, _ in out[-3:]]
    if ops[-2:] in ([OP_VAR, OP_COS], [OP_VAR, OP_SIN]):
        out[-2:] = [(OP_COSV if ops[-1] == OP_COS else OP_SINV, out[-2][1])]
    elif ops[-2:] in ([OP_CONST, OP_POW], [OP_CONST, OP_MUL]):
        out[-2:] = [(OP_POWC if ops[-1] == OP_POW else OP_MULC, out[-2][1])]
    elif len(ops) == 3 and ops[0] == OP_CONST and ops[1] in _PUSH_ONE and ops[2] == OP_MUL:
        out[-3:] = [out[-2], (OP_MULC, out[-3][1])]  # c * p == p * c exactly
    elif ops[-2:] == [OP_MULC, OP_ADD]:
        out[-2:] = [(OP_MULADD, out[-2][1])]
    else:
        return
    _fuse_last(out)


def fuse(program: Program) -> Program:
    """The same sums with common op sequences fused into one op each (fewer dispatches in
    the integrator's interpreter), each fused op computing exactly what its sequence
    did: ``CONST c, MUL`` -> ``top * c``; ``... MUL(c), ADD`` -> ``a + top * c``; ``VAR i,
    COS`` -> ``cos x_i`` (and ``sin``); ``CONST c, POW`` -> ``top ** c``; ``CONST c, p,
    MUL`` -> ``p, top * c`` for an operand ``p`` (IEEE products commute)."""
    ops: list[int] = []
    args: list[float] = []
    starts = [0]
    for a, b in zip(program.starts[:-1], program.starts[1:], strict=True):
        out: list[tuple[int, float]] = []
        for op, arg in zip(program.ops[a:b], program.args[a:b], strict=True):
            out.append((int(op), float(arg)))
            _fuse_last(out)
        ops += [o for o, _ in out]
        args += [x for _, x in out]
        starts.append(len(ops))
    return Program(
        np.asarray(ops, np.int64), np.asarray(args, np.float64), np.asarray(starts, np.int64)
    )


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
    return fuse(
        Program(
            np.asarray(ops, np.int64), np.asarray(args, np.float64), np.asarray(starts, np.int64)
        )
    )
