"""When a phase model is written as identified: the figures it must meet
(:class:`Acceptance`), why a fit fails them (:func:`refusal`), and the weak-form
figures they judge (:func:`weak_figures`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Acceptance:
    """What a phase model must meet to be written as identified (issue 22).

    Parameters
    ----------
    min_resim_r2 : float
        Smallest in-sample R² of the re-simulated angle (``resim_r2``): each movement
        integrated from its measured state, its error pooled over the phase's movements
        against the angle's spread about each movement's own mean (floored at a 1°
        ramp's, below which the identifier takes a DOF as still). Below 0 the model
        re-simulates the angle worse than holding it at its mean would: an error
        comparable to the movement's own excursion (the spread is a third of the range
        for a ramp or a sine), so the model stands behind none of it. The angle is the
        measured quantity itself, not twice differentiated, and the bound is the one
        R²'s definition gives, not a tuned figure. A movement whose re-simulation leaves
        the measured angle by more than half a turn, or is not finite, has diverged and
        always fails. (The ratio of the re-simulation RMS to the range,
        ``resim_to_range``, is reported; its earlier bound of 1 kept swings whose error
        was the whole swing.)
    max_contribution : float
        Largest contribution of one term, ``|coef| RMS(term)``, against ``RMS(q̈)``,
        both on the phase's weak-form rows (the test-function averages the fit
        minimises, so the noise of a pointwise ``q̈`` counts in neither). A term ten
        times the measured acceleration must be cancelled to 90 % by the others: the
        motion is then the small difference of large terms, and a 10 % error in one
        coefficient changes ``q̈`` by its whole size (an exploded, ill-conditioned fit).
        The same bound holds frame by frame (``contribution_pointwise_max``, both
        sides with the control's part taken out): terms that nearly cancel on the weak
        rows of a short phase may still swing many times the measured ``q̈`` between
        them (the Moco trial's left shank in L: ``-864 cos(shank_l)`` alone 17× its
        ``q̈``, against 3.2× on the weak rows).
    min_r2_weak : float
        Smallest R² of the phase's weak-form rows, the measure the fit minimises. Below 0
        the model explains the test-function averages of ``q̈`` worse than their mean.
    min_r2_pointwise : float
        Smallest in-sample R² of ``q̈`` frame by frame (``r2``, the figure the report
        prints as "R2"): the model's ``q̈`` (its terms and its control levels) on the
        phase's frames against the measured one, about its mean. Below 0 the model
        explains the accelerations it was fitted to worse than their mean (issue 22
        item 7). The pointwise ``q̈`` is the derivative filter's twice-differentiated
        estimate and the control's levels are constant over each movement, so a model
        can fail this and still re-simulate its angle well (walk_clean's right thigh in
        stance: its levels alone give -1.26, the model -2.13, its re-simulated angle
        R² 0.92); such a phase is refitted sparser and else written unidentified, and
        the later stages take their defaults there (``benchmarks/lab_files.py`` and
        RESULTS measure what it refuses).
        Not judged: the held-out weak R²
        (``r2_heldout``): with one unknown control level per movement, a fold that holds
        most of a movement's rows leaves its level to a few edge rows, and the figure
        measures that extrapolation (-5e5 on walk_clean's left swing thigh, whose model
        re-simulates within 1.8° over a 20° range), not the dynamics; the re-simulation
        is the out-of-sample test.
    """

    min_resim_r2: float = 0.0
    max_contribution: float = 10.0
    min_r2_weak: float = 0.0
    min_r2_pointwise: float = 0.0


def refusal(fit: Mapping, acceptance: Acceptance) -> str | None:
    """Why a phase model's ``fit`` figures fail ``acceptance``, or None when they pass."""
    moves = fit.get("movements") or []
    diverged = fit.get("resim_diverged", 0)
    if diverged:
        return f"re-simulation diverged in {diverged} of {len(moves)} movement(s)"
    r2_sim = fit.get("resim_r2")
    if r2_sim is not None and not r2_sim >= acceptance.min_resim_r2:
        return (
            f"re-simulated angle R2 {r2_sim:.2f} < {acceptance.min_resim_r2:g}: RMS "
            f"{np.degrees(fit['resim_rms_rad']):.2f} deg against its spread of "
            f"{np.degrees(fit['spread_rad']):.2f} deg about each movement's mean "
            f"(range {np.degrees(fit['range_rad']):.2f} deg)"
        )
    contribution = fit.get("contribution_max", 0.0)
    if contribution > acceptance.max_contribution:
        return (
            f"term {fit['contribution_term']} contributes {contribution:.1f}x the measured "
            f"acceleration (bound {acceptance.max_contribution:g}x): exploded coefficients"
        )
    pointwise = fit.get("contribution_pointwise_max", 0.0)
    if pointwise > acceptance.max_contribution:
        return (
            f"term {fit['contribution_pointwise_term']} contributes {pointwise:.1f}x the "
            f"measured acceleration frame by frame (bound {acceptance.max_contribution:g}x): "
            "exploded coefficients"
        )
    r2_w = fit.get("r2_weak", float("nan"))
    if not r2_w >= acceptance.min_r2_weak:
        return f"weak-form R2 {r2_w:.2f} < {acceptance.min_r2_weak:g}"
    r2_p = fit.get("r2", float("nan"))
    if not r2_p >= acceptance.min_r2_pointwise:
        return (
            f"in-sample R2 of the accelerations {r2_p:.2f} < {acceptance.min_r2_pointwise:g} "
            "(frame by frame, the model's q_ddot against the measured)"
        )
    return None


def weak_figures(lhs, a_f, a_c, xi_f, xi_c, names) -> dict:
    """In-sample R² of a phase's weak-form rows and its largest term contribution.

    The contribution of a term is ``|coef| RMS(its weak column)`` over ``RMS(lhs)``, the
    weak rows of the measured ``q̈``, with the column's part that the control columns
    span taken out: the fit cannot tell that part from the control (the ground and the
    muscles hold the stance segments' gravity), so only what the term adds beyond the
    control counts, as in the threshold (:mod:`identify.sparse`).
    """
    pred = a_f @ xi_f + a_c @ xi_c
    r2 = 1.0 - np.sum((lhs - pred) ** 2) / max(np.sum((lhs - lhs.mean()) ** 2), 1e-300)
    share, term = _largest_share(a_f, a_c, xi_f, names, scale=np.sqrt(np.mean(lhs**2)))
    return {"r2_weak": float(r2), "contribution_max": share, "contribution_term": term}


def pointwise_contribution(meas, cols_f, cols_c, xi_f, names) -> dict:
    """The largest contribution of one term frame by frame: ``|coef| RMS(term)`` over
    ``RMS(q̈)``, both with their parts that the control columns span taken out (the
    control holds each movement's level of both).

    Parameters
    ----------
    meas : (n,) float, rad/s²
        The measured ``q̈`` on the phase's frames.
    cols_f : (n, n_free) float
        The free terms on those frames; ``cols_c`` (n, n_control) the control columns.
    xi_f : (n_free,) float
        The terms' coefficients; ``names`` their terms.
    """
    scale = np.sqrt(np.mean(_beyond_control(meas, cols_c) ** 2))
    share, term = _largest_share(cols_f, cols_c, xi_f, names, scale=scale)
    return {"contribution_pointwise_max": share, "contribution_pointwise_term": term}


def _beyond_control(x: np.ndarray, control: np.ndarray) -> np.ndarray:
    """``x`` (rows by columns, or one column) less its part the ``control`` columns span."""
    if not control.shape[1]:
        return x
    return x - control @ np.linalg.lstsq(control, x, rcond=None)[0]


def _largest_share(columns, control, xi_f, names, *, scale: float) -> tuple[float, str | None]:
    """The largest ``|coef| RMS(column beyond the control)`` over ``scale``, and its term
    (0 and None when every coefficient is zero)."""
    rest = _beyond_control(columns, control)
    share = np.abs(xi_f) * np.sqrt(np.mean(rest**2, axis=0)) / max(float(scale), 1e-300)
    if not share.size or not np.any(xi_f != 0):
        return 0.0, None
    top = int(np.argmax(share))
    return float(share[top]), names[top]
