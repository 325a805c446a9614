"""Model (3) for a set of DOFs: ``q_ddot_i = g_i u_i - f_i(q, q_dot)``.

A :class:`ReducedModel` holds the DOF names, the control gains ``g_i`` and ``f``:
either terms of the model-term language (compiled, fast) or a Python callable
``f(q, q_dot) -> (n_dof,)`` (integrated with numpy, slower).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from pipeline.core.terms import TermError, hip_at_rest, parse_term
from pipeline.formats.model_io import has_phase, pick_phase, read_model

from .program import Program, compile_sums


@dataclass(frozen=True, eq=False)
class ReducedModel:
    """The reduced, control-decoupled dynamics of ``dofs``.

    Parameters
    ----------
    dofs : tuple of str
    f_terms : per DOF a list of ``(term, coef)``; ``f_i = sum(coef * term)``
        (ignored when ``f_callable`` is given).
    gains : (n_dof,) float
        Control gains ``g_i`` (non-dimensional model: 1).
    f_callable : callable, optional
        ``f(q, q_dot)`` with ``q, q_dot : (n_dof,)`` returning ``(n_dof,)``.
    """

    dofs: tuple[str, ...]
    f_terms: tuple = ()
    gains: np.ndarray = field(default_factory=lambda: np.ones(0))
    f_callable: Callable | None = None
    program: Program | None = None
    #: the subsets, coupling groups and derivative programs made so far (a model is immutable)
    _subsets: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        dofs = tuple(self.dofs)
        if not dofs or len(set(dofs)) != len(dofs):
            raise ValueError("a model needs distinct DOF names")
        object.__setattr__(self, "dofs", dofs)
        gains = np.ones(len(dofs)) if len(self.gains) == 0 else np.asarray(self.gains, float)
        if gains.shape != (len(dofs),) or np.any(gains == 0) or not np.all(np.isfinite(gains)):
            raise ValueError("one finite, non-zero control gain per DOF")
        object.__setattr__(self, "gains", gains)
        if self.f_callable is None:
            terms = tuple(tuple(t) for t in self.f_terms) or tuple(() for _ in dofs)
            if len(terms) != len(dofs):
                raise ValueError("one list of f terms per DOF")
            # q_ddot = g u - f: the integrator evaluates the sum of -coef * term
            program = compile_sums([[(t, -float(c)) for t, c in dof] for dof in terms], dofs)
            object.__setattr__(self, "f_terms", terms)
            object.__setattr__(self, "program", program)

    def with_f_scaled(self, factor: float) -> ReducedModel:
        """The same DOFs and gains with ``f`` multiplied by ``factor`` (for continuation)."""
        if self.f_callable is not None:
            f = self.f_callable
            return ReducedModel(
                dofs=self.dofs,
                gains=self.gains,
                f_callable=lambda q, qd: factor * np.asarray(f(q, qd)),
            )
        terms = tuple(tuple((t, factor * float(c)) for t, c in dof) for dof in self.f_terms)
        return ReducedModel(dofs=self.dofs, f_terms=terms, gains=self.gains)

    def coupling_groups(self) -> list[tuple[int, ...]]:
        """DOFs whose ``f`` terms link them (connected components); a callable is one group."""
        if "groups" not in self._subsets:
            self._subsets["groups"] = self._coupling_groups()
        return list(self._subsets["groups"])

    def _coupling_groups(self) -> list[tuple[int, ...]]:
        n = len(self.dofs)
        if self.f_callable is not None:
            return [tuple(range(n))]
        parent = list(range(n))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for i, terms in enumerate(self.f_terms):
            for text, _ in terms:
                for name in parse_term(text).variables:
                    base = name[:-4] if name.endswith("_dot") else name
                    if base in self.dofs:
                        parent[root(self.dofs.index(base))] = root(i)
        groups: dict[int, list[int]] = {}
        for i in range(n):
            groups.setdefault(root(i), []).append(i)
        return [tuple(g) for g in groups.values()]

    def subset(self, index: tuple[int, ...]) -> ReducedModel:
        """The model of the DOFs ``index`` (their terms may only use those DOFs; made once
        per ``index``: a model is immutable)."""
        if self.f_callable is not None:
            raise ValueError("a callable model cannot be split")
        index = tuple(int(i) for i in index)
        if index not in self._subsets:
            self._subsets[index] = ReducedModel(
                dofs=tuple(self.dofs[i] for i in index),
                f_terms=tuple(self.f_terms[i] for i in index),
                gains=self.gains[list(index)],
            )
        return self._subsets[index]

    @property
    def n_dof(self) -> int:
        return len(self.dofs)

    @property
    def compiled(self) -> bool:
        return self.program is not None

    def f(self, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
        """``f(q, q_dot)``, ``(n_dof,)``, evaluated in Python (for checks and plots)."""
        if self.f_callable is not None:
            return np.asarray(self.f_callable(np.asarray(q), np.asarray(q_dot)), dtype=float)
        values = {d: q[i] for i, d in enumerate(self.dofs)}
        values.update({f"{d}_dot": q_dot[i] for i, d in enumerate(self.dofs)})
        if "terms" not in self._subsets:  # parsed once (a model is immutable)
            self._subsets["terms"] = [
                [(parse_term(t), float(c)) for t, c in dof] for dof in self.f_terms
            ]
        return np.array(
            [sum(c * float(t(values)) for t, c in dof) for dof in self._subsets["terms"]]
        )

    @classmethod
    def from_terms(
        cls,
        f: Mapping[str, str | list[tuple[str, float]]],
        *,
        gains: Mapping[str, float] | None = None,
    ) -> ReducedModel:
        """From ``{dof: "expression"}`` or ``{dof: [(term, coef), ...]}``."""
        dofs = tuple(f)
        terms = []
        for dof in dofs:
            spec = f[dof]
            terms.append([(spec, 1.0)] if isinstance(spec, str) else list(spec))
        for dof_terms in terms:
            for t, _ in dof_terms:
                for name in parse_term(t).variables:
                    if name.startswith("u_"):
                        raise TermError(f"f must not contain controls, got {t!r}")
        g = np.array([(gains or {}).get(d, 1.0) for d in dofs])
        return cls(dofs=dofs, f_terms=tuple(tuple(x) for x in terms), gains=g)


def model_from_json(
    path: str | os.PathLike, *, phase: str | None = None, dofs: tuple[str, ...] | None = None
) -> ReducedModel:
    """Model (3) from an identification ``model.json``.

    For each DOF the phase ``phase`` (default: the first identified one listed) gives
    ``q_ddot = sum(coef * term)``; the ``u_<dof>`` term's coefficient is the gain and
    the rest, negated, is ``f``; model (3) has no hip, so terms of the hip's frame are
    taken with the hip at rest (:func:`pipeline.core.terms.hip_at_rest`). A phase the
    identification refused (``"identified": false``) is skipped: where a DOF has no
    identified model of the phase, it takes the default of model (3), ``f = 0`` with
    gain 1, and a warning says so. Raises ``ValueError`` for a malformed file.
    """
    model = read_model(path)
    try:
        table = dict(model.dofs)
        names = tuple(dofs or table)
        f, gains, defaulted = {}, {}, []
        for dof in names:
            phases = table[dof]
            if not has_phase(phases, phase):
                raise ValueError(f"DOF {dof} has no phase {phase!r}")
            entry = pick_phase(phases, phase=phase)
            if entry is None:
                f[dof], gains[dof] = [], 1.0
                defaulted.append(dof)
                continue
            rest = []
            gains[dof] = 0.0
            for term, coef in entry.rhs:
                if term.strip() == f"u_{dof}":
                    gains[dof] += float(coef)
                else:
                    rest.append((hip_at_rest(term), -float(coef)))
            if gains[dof] == 0.0:
                raise ValueError(f"DOF {dof}: the rhs has no u_{dof} term")
            f[dof] = rest
    except (KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a model.json ({exc})") from None
    if defaulted:
        warnings.warn(
            f"{path}: no identified model{f' of phase {phase}' if phase else ''} for "
            f"{', '.join(defaulted)}; the default f = 0, gain 1 is used there",
            stacklevel=2,
        )
    return ReducedModel.from_terms(f, gains=gains)
