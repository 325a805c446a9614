"""Exact partial derivatives of model terms, compiled to the integrator's bytecode.

The right-hand side ``a_i(q, q_dot) = -f_i`` of model (3) is differentiated
symbolically on the checked syntax tree of :mod:`pipeline.core.terms`, one rule per operator
of the language (``d sin a = cos a da``, ``d abs a = sign a da``, ``d sign a = 0``
almost everywhere, the product and quotient rules, ``d a**c = c a**(c - 1) da`` for a
constant exponent ``c``). The result is a :class:`JacobianProgram`: the non-zero
entries ``da_i / dx_j`` (``x = [q, q_dot]``) as bytecode sums that the compiled costate
integrator (:mod:`synth.control.costate`) evaluates.
"""

from __future__ import annotations

import ast
import functools
from dataclasses import dataclass

import numpy as np

from pipeline.core.terms import parse_term

from .program import OP_ADD, OP_CONST, OP_MUL, OP_VAR, Program, _emit, fuse, variable_index

STACK_DEPTH = 64  # the integrator's bytecode stack (synth.control.integrate)


def _const(value: float) -> ast.Constant:
    return ast.Constant(value=float(value))


def _is_const(node: ast.AST, value: float | None = None) -> bool:
    return isinstance(node, ast.Constant) and (value is None or float(node.value) == value)


def _add(a, b):
    if _is_const(a, 0.0):
        return b
    if _is_const(b, 0.0):
        return a
    if _is_const(a) and _is_const(b):
        return _const(a.value + b.value)
    return ast.BinOp(left=a, op=ast.Add(), right=b)


def _neg(a):
    if _is_const(a):
        return _const(-a.value)
    return ast.UnaryOp(op=ast.USub(), operand=a)


def _sub(a, b):
    if _is_const(b, 0.0):
        return a
    if _is_const(a, 0.0):
        return _neg(b)
    if _is_const(a) and _is_const(b):
        return _const(a.value - b.value)
    return ast.BinOp(left=a, op=ast.Sub(), right=b)


def _mul(a, b):
    if _is_const(a, 0.0) or _is_const(b, 0.0):
        return _const(0.0)
    if _is_const(a, 1.0):
        return b
    if _is_const(b, 1.0):
        return a
    if _is_const(a) and _is_const(b):
        return _const(a.value * b.value)
    return ast.BinOp(left=a, op=ast.Mult(), right=b)


def _div(a, b):
    if _is_const(a, 0.0):
        return _const(0.0)
    if _is_const(b, 1.0):
        return a
    return ast.BinOp(left=a, op=ast.Div(), right=b)


def _call(name: str, a):
    return ast.Call(func=ast.Name(id=name, ctx=ast.Load()), args=[a], keywords=[])


def _has_variable(node: ast.AST) -> bool:
    functions = {id(c.func) for c in ast.walk(node) if isinstance(c, ast.Call)}
    return any(isinstance(n, ast.Name) and id(n) not in functions for n in ast.walk(node))


def differentiate(node: ast.AST, j: int, dofs: tuple[str, ...]) -> ast.AST:
    """``d node / d x_j`` as a syntax tree (``x``: the integrator's ``[q, q_dot, u]``)."""
    if isinstance(node, ast.Expression):
        return differentiate(node.body, j, dofs)
    if isinstance(node, ast.Constant):
        return _const(0.0)
    if isinstance(node, ast.Name):
        return _const(1.0 if variable_index(node.id, dofs) == j else 0.0)
    if isinstance(node, ast.UnaryOp):
        d = differentiate(node.operand, j, dofs)
        return _neg(d) if isinstance(node.op, ast.USub) else d
    if isinstance(node, ast.Call):
        a = node.args[0]
        da = differentiate(a, j, dofs)
        if _is_const(da, 0.0):
            return da
        fn = node.func.id
        if fn == "sin":
            return _mul(_call("cos", a), da)
        if fn == "cos":
            return _neg(_mul(_call("sin", a), da))
        if fn == "abs":
            return _mul(_call("sign", a), da)
        return _const(0.0)  # sign: piecewise constant
    if isinstance(node, ast.BinOp):
        a, b = node.left, node.right
        da, db = differentiate(a, j, dofs), differentiate(b, j, dofs)
        if isinstance(node.op, ast.Add):
            return _add(da, db)
        if isinstance(node.op, ast.Sub):
            return _sub(da, db)
        if isinstance(node.op, ast.Mult):
            return _add(_mul(da, b), _mul(a, db))
        if isinstance(node.op, ast.Div):
            return _sub(_div(da, b), _div(_mul(a, db), _mul(b, b)))
        # a ** c: the language has no logarithm, so the exponent must be constant
        if _has_variable(b):
            raise ValueError("a term with a variable exponent has no derivative in the language")
        if _is_const(da, 0.0):
            return da
        power = ast.BinOp(left=a, op=ast.Pow(), right=_sub(b, _const(1.0)))
        return _mul(_mul(b, power), da)
    raise ValueError(f"unsupported {type(node).__name__}")  # parse_term checked the tree


def _stack_depth(ops: np.ndarray) -> int:
    depth = top = 0
    for op in ops:
        if op in (OP_CONST, OP_VAR):
            top += 1
        elif op >= 7:  # unary: neg and the functions
            pass
        else:
            top -= 1
        depth = max(depth, top)
    return depth


@dataclass(frozen=True, eq=False)
class JacobianProgram:
    """The non-zero ``da_i / dx_j`` of a system, ``x = [q (n), q_dot (n)]``.

    ``program`` holds one bytecode sum per entry; ``pairs : (n_entries, 2) int`` the
    ``(i, j)`` of each (``j < n``: a position, ``j >= n``: a velocity).
    """

    program: Program
    pairs: np.ndarray


def jacobian_program(f_terms: tuple, dofs: tuple[str, ...]) -> JacobianProgram:
    """Compile the exact Jacobian of ``a = -f`` (``f_i = sum(coef * term)``).

    Programs are kept per ``(f_terms, dofs)``: a movement's groups are compiled once
    across solves.
    """
    return _compiled(*_key(f_terms, dofs))


def hessian_program(f_terms: tuple, dofs: tuple[str, ...]) -> JacobianProgram:
    """The non-zero second derivatives ``d^2 a_i / dx_j dx_l`` of ``a = -f``: entry ``h``
    of ``program`` differentiates entry ``pairs[h, 0]`` of :func:`jacobian_program`'s by
    ``x_l``, ``l = pairs[h, 1]`` (the forward sensitivities of the costates need them)."""
    return _hessian(*_key(f_terms, dofs))


def model_derivatives(model, order: int) -> JacobianProgram:
    """:func:`jacobian_program` (``order`` 1) or :func:`hessian_program` (2) of a compiled
    model, kept on the model (immutable) so that a solve does not rebuild their key."""
    key = ("derivatives", order)
    if key not in model._subsets:
        make = jacobian_program if order == 1 else hessian_program
        model._subsets[key] = make(model.f_terms, model.dofs)
    return model._subsets[key]


def _key(f_terms: tuple, dofs: tuple[str, ...]) -> tuple:
    return tuple(tuple((str(t), float(c)) for t, c in dof) for dof in f_terms), tuple(dofs)


def _derivatives(entries: list, dofs: tuple[str, ...]) -> tuple[list, list]:
    """The non-zero ``d entry / d x_j`` of sums ``[(tree, coef), ...]``: their sums and
    ``(entry, j)``."""
    out, pairs = [], []
    for e, parts in enumerate(entries):
        for j in range(2 * len(dofs)):
            diff = [(differentiate(tree, j, dofs), c) for tree, c in parts]
            diff = [(d, c) for d, c in diff if not _is_const(d, 0.0) and c != 0.0]
            if diff:
                out.append(diff)
                pairs.append((e, j))
    return out, pairs


def _program(entries: list, pairs: list, dofs: tuple[str, ...]) -> JacobianProgram:
    ops: list[int] = []
    args: list[float] = []
    starts = [0]
    for parts in entries:
        ops.append(OP_CONST)
        args.append(0.0)
        for d, c in parts:
            _emit(d, dofs, ops, args)
            ops += [OP_CONST, OP_MUL, OP_ADD]
            args += [c, 0.0, 0.0]
        starts.append(len(ops))
    program = Program(
        np.asarray(ops, np.int64), np.asarray(args, np.float64), np.asarray(starts, np.int64)
    )
    if len(ops) and _stack_depth(program.ops) > STACK_DEPTH - 2:
        raise ValueError("a term's derivative is too deeply nested for the integrator")
    return JacobianProgram(fuse(program), np.asarray(pairs, np.int64).reshape(-1, 2))


@functools.lru_cache(maxsize=256)
def _first(f_terms: tuple, dofs: tuple[str, ...]) -> tuple[list, list]:
    base = [[(parse_term(t)._tree, -float(c)) for t, c in terms] for terms in f_terms]
    return _derivatives(base, dofs)


@functools.lru_cache(maxsize=256)
def _compiled(f_terms: tuple, dofs: tuple[str, ...]) -> JacobianProgram:
    return _program(*_first(f_terms, dofs), dofs)


@functools.lru_cache(maxsize=256)
def _hessian(f_terms: tuple, dofs: tuple[str, ...]) -> JacobianProgram:
    return _program(*_derivatives(_first(f_terms, dofs)[0], dofs), dofs)
