"""Candidate terms of ``f_i`` for one DOF, evaluated with pysindy's feature libraries.

For DOF ``i`` with chain neighbours ``j`` (trunk–thighs, thigh–shank, shank–foot) the
candidates, in order (simpler and own-DOF terms first, so of two nearly collinear
columns the simpler one stays):

* ``1`` (dropped when the control is fitted as levels: the levels span it);
* gravity: ``cos``/``sin`` of ``q_i`` and of every ``q_j`` (``cos q`` is the torque of a
  segment's weight, so it comes first); for a segment hinged at a moving hip (trunk,
  thighs) also its weight in the hip's accelerating frame, the apparent gravity
  ``cos(q_i)*(9.81 + hip_y_ddot) - sin(q_i)*hip_x_ddot`` (one coefficient, ``-m l / I``,
  for gravity and the hip's push: the hip's acceleration tells gravity's sign apart
  from a balance stiffness, which ``cos q_i`` alone cannot);
* damping ``q̇_i`` and drag ``q̇_i·|q̇_i|``;
* coupling of the two-link Lagrangian: ``sin(q_i − q_j)·q̇_j²`` and ``cos(q_i − q_j)·q̈_j``.

Each group is a pysindy ``CustomLibrary`` and a ``GeneralizedLibrary`` feeds each its
inputs; the feature names are terms of the model-term language (DESIGN.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pysindy as ps

from pipeline.core.skeleton import GRAVITY_MPS2

#: Segments hinged at the hip: their apparent gravity reads the hip's acceleration.
HIP_ATTACHED = ("trunk", "thigh_l", "thigh_r")

NEIGHBOURS = {
    "trunk": ("thigh_l", "thigh_r"),
    **{f"thigh_{s}": ("trunk", f"shank_{s}") for s in "lr"},
    **{f"shank_{s}": (f"thigh_{s}", f"foot_{s}") for s in "lr"},
    **{f"foot_{s}": (f"shank_{s}",) for s in "lr"},
}


def _gravity_library() -> ps.CustomLibrary:
    return ps.CustomLibrary(
        [lambda a: np.cos(a), lambda a: np.sin(a)],
        [lambda a: f"cos({a})", lambda a: f"sin({a})"],
    )


def apparent_gravity_term(dof: str) -> str:
    """The weight of ``dof``, hinged at the moving hip, in the hip's frame (a term)."""
    return f"cos({dof})*({GRAVITY_MPS2:g} + hip_y_ddot) - sin({dof})*hip_x_ddot"


def _apparent_gravity_library() -> ps.CustomLibrary:
    return ps.CustomLibrary(
        [lambda a, x, y: np.cos(a) * (GRAVITY_MPS2 + y) - np.sin(a) * x],
        [lambda a, x, y: apparent_gravity_term(a)],  # x, y: hip_x_ddot, hip_y_ddot
    )


def _friction_library(*, drag: bool) -> ps.CustomLibrary:
    funcs, names = [lambda a: a], [lambda a: a]
    if drag:
        funcs.append(lambda a: a * np.abs(a))
        names.append(lambda a: f"{a}*abs({a})")
    return ps.CustomLibrary(funcs, names)


def _coupling_library(kind: str) -> ps.CustomLibrary:
    if kind == "velocity":
        return ps.CustomLibrary(
            [lambda a, b, c: np.sin(a - b) * c**2], [lambda a, b, c: f"sin({a} - {b})*{c}**2"]
        )
    return ps.CustomLibrary(
        [lambda a, b, c: np.cos(a - b) * c], [lambda a, b, c: f"cos({a} - {b})*{c}"]
    )


@dataclass(frozen=True)
class CandidateLibrary:
    """The candidate terms of one DOF's ``f`` and how to evaluate them.

    Parameters
    ----------
    dof : str
    neighbours : tuple of str
        Chain neighbours present in the motion.
    bias, drag, coupling : bool
        Include the constant, the drag term, the coupling terms.
    hip_frame : bool
        Include the apparent gravity (a segment hinged at a hip that moves).
    """

    dof: str
    neighbours: tuple[str, ...]
    bias: bool = True
    drag: bool = True
    coupling: bool = True
    hip_frame: bool = False

    @property
    def inputs(self) -> list[str]:
        """Names of the input columns ``evaluate`` reads, in order."""
        nb = self.neighbours
        return [
            self.dof,
            *nb,
            f"{self.dof}_dot",
            *(f"{j}_dot" for j in nb),
            *(f"{j}_ddot" for j in nb),
            *(("hip_x_ddot", "hip_y_ddot") if self.hip_frame else ()),
        ]

    def _generalized(self) -> ps.GeneralizedLibrary:
        k = len(self.neighbours)
        libs, inputs = [], []
        if self.hip_frame:  # the apparent gravity first: cos(q_i) then adds a stiffness
            libs.append(_apparent_gravity_library())
            inputs.append([0, 3 * k + 2, 3 * k + 3])
        libs.append(_gravity_library())
        inputs.append([0])
        libs.append(_friction_library(drag=self.drag))
        inputs.append([k + 1])
        if k:
            libs.append(_gravity_library())
            inputs.append(list(range(1, k + 1)))
        if self.coupling:
            for m in range(k):
                libs.append(_coupling_library("velocity"))
                inputs.append([0, 1 + m, k + 2 + m])
                libs.append(_coupling_library("acceleration"))
                inputs.append([0, 1 + m, 2 * k + 2 + m])
        return ps.GeneralizedLibrary(libs, inputs_per_library=inputs)

    def evaluate(self, values: dict[str, np.ndarray]) -> tuple[list[str], np.ndarray]:
        """Candidate columns over the frames of ``values``.

        Parameters
        ----------
        values : dict name -> (n_frames,) float
            Angles, ``_dot`` and ``_ddot`` of the DOF and its neighbours.

        Returns
        -------
        terms : list of str
        theta : (n_frames, n_terms) float
        """
        names = self.inputs
        x = np.column_stack([np.asarray(values[v], dtype=float) for v in names])
        lib = self._generalized().fit(x)
        theta = np.asarray(lib.transform(x), dtype=float)
        terms = lib.get_feature_names(names)
        # the inputs are fed in a fixed order, so the pairs of a coupling term name
        # come out as (dof, neighbour, rate)
        if self.bias:
            terms = ["1", *terms]
            theta = np.column_stack([np.ones(len(x)), theta])
        return terms, theta


def independent_columns(
    theta: np.ndarray,
    *,
    base: np.ndarray | None = None,
    max_r2: float = 0.95,
    min_change: float = 0.02,
) -> np.ndarray:
    """Indices of the candidate columns worth fitting, in order.

    A column is dropped when it is (nearly) zero, or when the ``base`` columns (default
    a constant; the control levels' indicators when levels are fitted) and the columns
    already kept explain it with R² above ``max_r2`` (a still neighbour's ``sin``, a
    duplicate such as ``sin(foot)`` = ``cos(shank)`` of a rigid ankle, a near-linear
    trig pair over a small range). A constant column itself is kept once.

    ``theta`` : (n_rows, n_terms) float; ``base`` : (n_rows, n_base) float.
    """
    n_rows, n_terms = theta.shape
    scale = np.sqrt(np.mean(theta**2, axis=0))
    tiny = 1e-6 * max(float(scale.max()), 1e-300)
    chosen: list[int] = []
    ones = np.ones((n_rows, 1)) if base is None or base.shape[1] == 0 else base
    has_constant = False
    for j in range(n_terms):
        col = theta[:, j]
        if scale[j] <= tiny:
            continue
        spread = np.std(col)
        if spread <= 1e-9 * scale[j]:
            if not has_constant:
                chosen.append(j)
                has_constant = True
            continue
        basis = np.column_stack([ones, theta[:, chosen]]) if chosen else ones
        fit, *_ = np.linalg.lstsq(basis, col, rcond=None)
        resid = col - basis @ fit
        r2 = 1.0 - np.mean(resid**2) / spread**2
        # kept when the base and the kept columns do not explain it and it changes by
        # more than ``min_change`` of its size where they do not (a still trunk's sin)
        if r2 <= max_r2 and np.sqrt(np.mean(resid**2)) > min_change * scale[j]:
            chosen.append(j)
    return np.array(chosen, dtype=int)
