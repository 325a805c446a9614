"""The learner's data: per-DOF goals, movements and learned solutions."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .costate import extremal_path
from .integrate import KIND_EXTREMAL, KIND_PULSE
from .model import ReducedModel
from .simulate import Simulator, control_values

FAMILIES = ("bang-bang", "bang-pause-bang", "bang-slope-bang")
CONTROLS = (*FAMILIES, "extremal", "auto")  # what fixed_time / solve_energy_optimal take
MIN_MOVEMENT_S = 0.01  # the time scale of the shortest movement searched for
COSTS = ("u2", "work")  # sum of int u^2 dt, or of int |u q_dot| dt


class Infeasible(ValueError):
    """A target out of reach within the bounds and time; names the DOF."""

    def __init__(self, dof: str, message: str, *, reachable: tuple[float, float] | None = None):
        self.dof = dof
        self.reachable = reachable
        extra = f" (reachable: {reachable[0]:.6g} .. {reachable[1]:.6g})" if reachable else ""
        super().__init__(f"DOF {dof}: {message}{extra}")


@dataclass(frozen=True)
class DofGoal:
    """Boundary states and bounds of one DOF (``du_max``: bound on ``|du/dt|``)."""

    q0: float
    qf: float
    v0: float = 0.0
    vf: float = 0.0
    u_max: float = 1.0
    du_max: float | None = None

    def __post_init__(self) -> None:
        values = [self.q0, self.qf, self.v0, self.vf, self.u_max]
        if not all(math.isfinite(v) for v in values):
            raise ValueError("boundary states and bounds must be finite")
        if self.u_max <= 0 or (self.du_max is not None and not self.du_max > 0):
            raise ValueError("u_max and du_max must be positive")


@dataclass(frozen=True, eq=False)
class Movement:
    """A point-to-point movement of every DOF of ``model``."""

    model: ReducedModel
    goals: tuple[DofGoal, ...]
    n_steps: int = 200
    _columns: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if len(self.goals) != self.model.n_dof:
            raise ValueError("one goal per DOF of the model")

    def column(self, name: str) -> np.ndarray:
        if name not in self._columns:  # the goals are immutable: each column made once
            self._columns[name] = np.array([getattr(g, name) for g in self.goals], dtype=float)
        return self._columns[name].copy()


@dataclass(frozen=True, eq=False)
class Solution:
    """A learned movement: controls ``(n_dof, 5)`` rows (see :mod:`synth.control.integrate`)."""

    movement: Movement
    family: str
    objective: str
    T_s: float
    controls: np.ndarray
    energy: float
    work: float
    final_state_error: float
    solve_time_s: float
    evaluations: int
    T_min_s: float | None = None
    extra: dict = field(default_factory=dict)

    def sample(self, n: int = 201) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``t (n,)``, ``q (n, n_dof)``, ``q_dot (n, n_dof)``, ``u (n, n_dof)``."""
        mv = self.movement
        if np.any(self.controls[:, 0] == KIND_EXTREMAL):
            return self._sample_groups(n)
        sim = Simulator(mv.model, mv.column("q0"), mv.column("v0"), n_steps=mv.n_steps)
        t = np.linspace(0.0, self.T_s, n)
        states = sim.path(self.controls, self.T_s, t)
        k = mv.model.n_dof
        u = np.array([control_values(self.controls, ti) for ti in t])
        return t, states[:, :k], states[:, k : 2 * k], u

    def _sample_groups(self, n: int):
        """Each coupling group with its own integrator (extremal rows: the costates')."""
        mv = self.movement
        k = mv.model.n_dof
        t = np.linspace(0.0, self.T_s, n)
        q, v, u = np.zeros((n, k)), np.zeros((n, k)), np.zeros((n, k))
        groups = mv.model.coupling_groups()
        for index in groups:
            idx = list(index)
            model = mv.model if len(groups) == 1 else mv.model.subset(index)
            q0, v0, rows = mv.column("q0")[idx], mv.column("v0")[idx], self.controls[idx]
            if rows[0, 0] == KIND_EXTREMAL:
                q[:, idx], v[:, idx], u[:, idx] = extremal_path(
                    model, q0, v0, rows, self.T_s, n, n_steps=mv.n_steps
                )
                continue
            states = Simulator(model, q0, v0, n_steps=mv.n_steps).path(rows, self.T_s, t)
            q[:, idx], v[:, idx] = states[:, : len(idx)], states[:, len(idx) : 2 * len(idx)]
            u[:, idx] = np.array([control_values(rows, ti) for ti in t])
        return t, q, v, u

    def params(self) -> dict[str, dict]:
        """The learned parameters per DOF, in words."""
        out = {}
        families = self.extra.get("families", {})
        model = self.movement.model
        for name, row, gain in zip(model.dofs, self.controls, model.gains, strict=True):
            if row[0] == KIND_EXTREMAL:
                p = {
                    "u_max": float(row[1]),
                    "costate_q0": float(row[2]),
                    "costate_v0": float(row[3]),
                    "u_start": float(np.clip(-0.5 * gain * row[3], -row[1], row[1])),
                }
            elif row[0] == KIND_PULSE:
                a, b = row[3], row[3] + row[4]
                p = {
                    "magnitude": float(row[1]),
                    "switch_times_s": [float(a), float(b)],
                    "pause_s": float(row[4]),
                }
            else:
                T = self.T_s
                ends = [float(np.clip(row[3] + row[2] * t, -row[1], row[1])) for t in (0.0, T)]
                clip_times = (
                    []
                    if row[2] == 0
                    else sorted(
                        float(t)
                        for t in ((-row[1] - row[3]) / row[2], (row[1] - row[3]) / row[2])
                        if 0.0 < t < T
                    )
                )
                p = {
                    "level": float(row[1]),
                    "slope": float(row[2]),
                    "u_start": ends[0],
                    "u_end": ends[1],
                    "switch_times_s": clip_times,
                }
            out[name] = {"family": families.get(name, self.family), **p}
        return out


def final_error(mv: Movement, final: np.ndarray) -> float:
    n = mv.model.n_dof
    return float(
        max(
            np.max(np.abs(final[:n] - mv.column("qf"))),
            np.max(np.abs(final[n : 2 * n] - mv.column("vf"))),
        )
    )
