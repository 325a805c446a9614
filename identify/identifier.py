"""``ReducedModelIdentifier``: per DOF and phase, ``q̈_i = Σ ξ_k θ_k(q, q̇) + u_i``.

The estimator (scikit-learn style: ``__init__`` stores options, ``fit`` returns self,
learned state ends in ``_``) runs, for every DOF that moves:

1. velocities and accelerations of all angles (:mod:`identify.derivatives`);
2. the DOF's phases and control intervals (:mod:`identify.segments`);
3. the candidate library (:mod:`identify.library`) and the control: a given control
   column with a free gain per phase (SINDy with control), or else one unknown level
   per control interval (the paper's piecewise-constant test control);
4. weak-form rows inside each phase (:mod:`identify.weak`), all phases of the DOF as
   one block-diagonal system, and the sparse fit (:mod:`identify.sparse`);
5. fit metrics and the re-simulation of every movement (:mod:`identify.resim`).

A given control is taken as held from each frame to the next and integrated exactly
against the test functions; optionally (``filter_control``) it is first passed through
the zero-lag low-pass the tracker recorded in ``motion.json``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pipeline import SEGMENTS, Motion
from pipeline.core.filters import evenly_timed, zero_lag_lowpass
from pipeline.core.phases import runs
from pipeline.core.resample import evenly_resampled

from .acceptance import Acceptance, refusal
from .derivatives import DEFAULT_METHOD, differentiate, method_params
from .errors import IdentifyRefused
from .library import (
    HIP_ATTACHED,
    NEIGHBOURS,
    CandidateLibrary,
    apparent_gravity_term,
    independent_columns,
)
from .phase_fit import STILL_RANGE_RAD, assemble, phase_entries, validate
from .segments import control_intervals, is_gait, phase_labels
from .sparse import THRESHOLDS, sparse_fit
from .weak import place_test_functions, weak_operators

HIP_STILL_MPS2 = 0.1  # a hip accelerating less than this (std, m/s²) is taken as fixed


@dataclass(frozen=True)
class PhaseModel:
    """The identified model of one DOF in one phase (``model.json`` entry)."""

    dof: str
    phase: str
    role: str | None
    intervals_s: list
    terms: list
    coef: list
    coef_std: list
    inclusion: list
    control: dict
    fit: dict
    identified: bool = True
    reason: str | None = None

    def rhs(self) -> list:
        """``[[term, coef], ...]`` with the control term last (for a refused phase: the
        refused fit's, which ``model.json`` keeps apart as ``refused_rhs``)."""
        out = [[t, c] for t, c in zip(self.terms, self.coef, strict=True)]
        gain = self.control.get("gain", 1.0)
        return [*out, [f"u_{self.dof}", gain]]


class ReducedModelIdentifier:
    """Identify the reduced per-DOF models of a motion.

    Parameters
    ----------
    derivative : str
        A method of :data:`identify.derivatives.METHODS`.
    derivative_params : dict, optional
        Its options.
    phases : {"auto", "gait", "whole"}
        One model per gait phase (``gait``), one for the clip (``whole``), or ``gait``
        when both legs stand and swing in the clip (``auto``).
    dofs : tuple of str, optional
        DOFs to identify (default: every segment that moves more than 1°).
    window_s : float
        Width of the weak form's test functions.
    min_movement_s : float
        Control intervals shorter than this are merged into a neighbour.
    thresholds, n_folds, n_models, seed
        Sparse regression (:func:`identify.sparse.sparse_fit`): the threshold is chosen
        by cross-validation, then raised, while a higher one is left, for every phase
        whose model fails ``acceptance``; each phase keeps its first model that passes,
        and one that passes at no threshold is kept as unidentified (``identified``
        false, with its ``reason``), never as a model.
    acceptance : Acceptance
        The bounds a phase model must meet (:class:`Acceptance`).
    keep_gravity : bool
        Keep the DOF's own gravity term in every model (every segment has weight; the
        data give its coefficient and sign) instead of letting the threshold cut it:
        ``cos(q_i)``, or for the trunk and thighs on a moving hip the apparent gravity
        of the hip's frame (:func:`identify.library.apparent_gravity_term`); ``cos(q_i)``
        is then a candidate like the others (a balance stiffness).
    filter_control : bool
        Pass the control columns through the motion's recorded low-pass (``motion.json``
        ``filter``) before the fit (consistent filtering). Off by default: the weak
        form's test functions already low-pass both sides, and on the tracked
        swing_known clip the held, unfiltered control gave the true terms within 2.1 %
        while the filtered one let two spurious terms in.
    """

    def __init__(
        self,
        *,
        derivative: str = DEFAULT_METHOD,
        derivative_params: Mapping[str, float] | None = None,
        phases: str = "auto",
        dofs: tuple[str, ...] | None = None,
        window_s: float = 0.27,
        min_movement_s: float = 0.08,
        thresholds: tuple[float, ...] = THRESHOLDS,
        n_folds: int = 5,
        n_models: int = 20,
        seed: int = 0,
        keep_gravity: bool = True,
        filter_control: bool = False,
        acceptance: Acceptance | None = None,
    ) -> None:
        self.derivative = derivative
        self.derivative_params = method_params(derivative, derivative_params)
        if phases not in ("auto", "gait", "whole"):
            raise IdentifyRefused("phases must be auto, gait or whole")
        self.phases = phases
        if dofs is not None and (not dofs or set(dofs) - set(SEGMENTS)):
            raise IdentifyRefused(f"dofs must be among {', '.join(SEGMENTS)}")
        self.dofs = dofs
        if not (0 < window_s < 5 and 0 < min_movement_s < 5):
            raise IdentifyRefused("window_s and min_movement_s must be in (0, 5) s")
        self.window_s = window_s
        self.min_movement_s = min_movement_s
        self.thresholds = tuple(sorted(thresholds))
        self.n_folds = n_folds
        self.n_models = n_models
        self.seed = seed
        self.keep_gravity = keep_gravity
        self.filter_control = filter_control
        self.acceptance = acceptance or Acceptance()

    # -- public ---------------------------------------------------------------------------
    def fit(self, motion: Motion, control: Mapping[str, np.ndarray] | None = None):
        """Identify every DOF's models; ``control`` maps a DOF to ``(n_frames,)`` values
        held from each frame to the next (a known control, as ``control.csv``)."""
        t0 = time.perf_counter()
        if not np.all(np.isfinite(np.asarray(motion.angles_rad, float))):
            raise IdentifyRefused("the motion's angles contain NaN or infinite values")
        if not evenly_timed(motion.time_s):
            if control:
                raise IdentifyRefused("the motion's frames are not evenly spaced in time")
            # a variable frame rate (a phone's): the model is fitted on an even grid
            motion = evenly_resampled(motion)
        q = np.asarray(motion.angles_rad, float)
        time_s = np.asarray(motion.time_s, float)
        dt_s = float(np.median(np.diff(time_s)))
        control = {k: np.asarray(v, float) for k, v in (control or {}).items()}
        for dof, u in control.items():
            if dof not in SEGMENTS or u.shape != time_s.shape or not np.all(np.isfinite(u)):
                raise IdentifyRefused(f"control u_{dof}: one finite value per motion frame needed")
        q_dot, q_ddot = differentiate(
            q, time_s, method=self.derivative, params=self.derivative_params
        )
        values = {}
        for i, name in enumerate(SEGMENTS):
            values[name], values[f"{name}_dot"], values[f"{name}_ddot"] = (
                q[:, i],
                q_dot[:, i],
                q_ddot[:, i],
            )
        # the hip's path, differentiated alike: the frame the trunk and thighs hang in
        hip = np.asarray(motion.hip_xy_m, float)
        hip_dot, hip_ddot = differentiate(
            hip, time_s, method=self.derivative, params=self.derivative_params
        )
        for i, axis in enumerate("xy"):
            values[f"hip_{axis}"], values[f"hip_{axis}_dot"], values[f"hip_{axis}_ddot"] = (
                hip[:, i],
                hip_dot[:, i],
                hip_ddot[:, i],
            )
        self.hip_moves_ = bool(np.std(hip_ddot, axis=0).max() > HIP_STILL_MPS2)
        gait = is_gait(motion) if self.phases == "auto" else self.phases == "gait"
        if gait and (motion.phase is None or motion.contact is None):
            raise IdentifyRefused("phases='gait' needs a motion with contacts and phases")
        smooth = self._control_filter(motion, 1.0 / dt_s) if self.filter_control else None
        span = dict(zip(SEGMENTS, np.ptp(q, axis=0), strict=True))
        moving = {name for name, r in span.items() if r >= STILL_RANGE_RAD}
        wanted = self.dofs or SEGMENTS
        labels = phase_labels(motion, [d for d in wanted if d in moving], gait=gait)
        self.time_s_ = time_s
        self.values_ = values
        self.gait_ = gait
        self.skipped_ = {}
        self.models_ = {}
        self.resim_ = {}
        for dof in wanted:
            if dof not in moving:
                self.skipped_[dof] = f"still (range {np.degrees(span[dof]):.2f} deg)"
                continue
            # a still neighbour's terms would be constants: only moving neighbours count
            neighbours = tuple(j for j in NEIGHBOURS[dof] if j in moving)
            models, skipped = self._fit_dof(
                dof, neighbours, control.get(dof), labels[dof], dt_s=dt_s, smooth=smooth
            )
            for key, why in skipped.items():
                self.skipped_[f"{dof}/{key}"] = why
            if models:
                self.models_[dof] = models
            else:
                self.skipped_[dof] = "no phase long enough for the weak form"
        if not self.models_:
            raise IdentifyRefused("no DOF could be identified (every angle is still or too short)")
        self.fit_time_s_ = time.perf_counter() - t0
        return self

    # -- private --------------------------------------------------------------------------
    @staticmethod
    def _control_filter(motion: Motion, fps: float):
        spec = dict(motion.extra).get("filter")
        if not spec or spec.get("kind") != "butterworth":
            return None
        cutoff_hz, order = float(spec["cutoff_hz"]), int(spec.get("order", 4))
        return lambda x: zero_lag_lowpass(x, fps=fps, cutoff_hz=cutoff_hz, order=order)

    def _fit_dof(self, dof, neighbours, u_given, labels, *, dt_s, smooth):
        """The DOF's phase models and the reasons phases were skipped."""
        values = self.values_
        n = len(labels)
        min_frames = max(3, round(self.min_movement_s / dt_s))
        movements = control_intervals(
            values[f"{dof}_ddot"], labels, min_frames=min_frames, q=values[dof]
        )
        known = u_given is not None
        hip_frame = self.hip_moves_ and dof in HIP_ATTACHED
        library = CandidateLibrary(dof, neighbours, bias=known, hip_frame=hip_frame)
        terms, theta = library.evaluate(values)
        # the own gravity: the apparent one for a segment hung from a moving hip
        gravity = apparent_gravity_term(dof) if hip_frame else f"cos({dof})"
        # control columns per frame: the given control, or one indicator per movement
        if known:
            u_cols = u_given[:, None]
        else:
            u_cols = np.zeros((n, len(movements)))
            for m, (_, a, b) in enumerate(movements):
                u_cols[a:b, m] = 1.0
        held = smooth is None
        if not held:
            u_cols = smooth(u_cols)
        half = max(3, round(self.window_s / dt_s / 2))
        keys = list(dict.fromkeys(lab for lab in labels if lab))
        blocks, skipped = [], {}
        for key in keys:
            tests = place_test_functions(
                [(a, b) for lab, a, b in runs(labels) if lab == key], half_width_frames=half
            )
            frames = labels == key
            if len(tests) == 0:
                skipped[key] = "every run shorter than the weak form's smallest window"
                continue
            lhs_w, smooth_w, held_w = weak_operators(tests, n, dt_s=dt_s)
            c_w = held_w if held else smooth_w
            if known:
                c_idx = np.array([0]) if np.any(u_cols[frames, 0] != 0) else np.zeros(0, int)
                f_idx = independent_columns(theta[frames])
            else:
                c_idx = np.array([m for m, mv in enumerate(movements) if mv[0] == key], int)
                f_idx = independent_columns(theta[frames], base=u_cols[frames][:, c_idx])
            a_c = c_w @ u_cols[:, c_idx]
            touched = np.abs(a_c).sum(axis=0) > 0
            c_idx, a_c = c_idx[touched], a_c[:, touched]
            a_f = smooth_w @ theta[:, f_idx]
            if len(tests) < len(f_idx) + len(c_idx) + 2:
                skipped[key] = f"{len(tests)} weak-form rows for {len(f_idx) + len(c_idx)} unknowns"
                continue
            blocks.append((key, frames, lhs_w @ values[dof], a_f, a_c, f_idx, c_idx))
        if not blocks:
            return [], skipped
        system = assemble(blocks, terms, (gravity, f"cos({dof})"), keep_gravity=self.keep_gravity)
        models = self._ladder(
            dof,
            system,
            blocks,
            (theta, u_cols, terms, movements, labels),
            known=known,
            dt_s=dt_s,
            held=held,
        )
        return models, skipped

    def _ladder(self, dof, system, blocks, data, *, known, dt_s, held):
        """Fit up the threshold ladder (a sparser model at each step) while a phase's
        model fails :attr:`acceptance`; every phase takes its model of the lowest
        threshold it passed at (the phases of a DOF are separate blocks of one fit, so a
        failing phase does not make the others sparser), or else is kept unidentified. ``data``: ``(theta, u_cols, terms, movements, labels)``."""
        big_a, big_b, exempt, block_of_row, spans = system
        theta, u_cols, terms, movements, labels = data
        ladder = self.thresholds
        passed, refused = {}, {}
        while True:
            fit = sparse_fit(
                big_a,
                big_b,
                exempt=exempt,
                blocks=block_of_row,
                thresholds=ladder,
                n_folds=self.n_folds,
                n_models=self.n_models,
                seed=self.seed,
            )
            fitted = phase_entries(
                dof,
                fit,
                blocks,
                spans,
                theta,
                u_cols,
                terms,
                movements,
                labels,
                known=known,
                values=self.values_,
                time_s=self.time_s_,
            )
            sims = validate(
                dof,
                fitted,
                movements,
                terms,
                u_cols,
                dt_s=dt_s,
                held=held,
                values=self.values_,
                time_s=self.time_s_,
            )
            ladder = tuple(t for t in ladder if t > fit.threshold)
            failing = {}
            for key, (entry, *_) in fitted.items():
                entry["fit"]["refused"] = list(refused.get(key, []))
                why = refusal(entry["fit"], self.acceptance)
                if why is None:  # its densest model that passes is kept
                    passed.setdefault(key, (entry, None, sims.get(key, [])))
                else:
                    refused.setdefault(key, []).append([fit.threshold, why])
                    failing[key] = why
            if not failing or not ladder:
                break
        taken = {}
        for key, (entry, *_) in fitted.items():
            if key in passed:
                taken[key] = passed[key]
            elif key in failing:
                why = _ladder_reason(failing[key], refused[key], top=fit.threshold)
                entry["fit"]["refused"] = refused[key]
                taken[key] = (entry, why, [])
            else:
                taken[key] = (entry, None, sims.get(key, []))
        self.resim_[dof] = sorted((x for v in taken.values() for x in v[2]), key=lambda x: x[0])
        return [
            PhaseModel(**taken[key][0], identified=taken[key][1] is None, reason=taken[key][1])
            for key in (blk[0] for blk in blocks)
        ]


def _ladder_reason(why: str, refused: list, *, top: float) -> str:
    """The reason of a phase refused at the ladder's ``top``: its failure there, and
    how many thresholds it was refused at (``refused``: ``[threshold, reason]`` each)."""
    lo = refused[0][0]
    if lo >= top:
        return f"{why} at threshold {top:g}, the ladder's top"
    return (
        f"{why} at threshold {top:g}, the ladder's top (refused at each of the "
        f"{len(refused)} thresholds from {lo:g}; the reasons in fit.refused)"
    )
