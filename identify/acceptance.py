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
    max_resim_to_range : float
        Largest ratio of the phase's re-simulation RMS (pooled over its movements, each
        started from its measured state) to the DOF's own range over those movements
        (peak to peak per movement, RMS-pooled), the range floored at the 1° below which
        the identifier takes a DOF as still. Above 1 the model's error exceeds the whole
        excursion: holding any angle of the movement still would do better. A movement
        whose re-simulation leaves the measured angle by more than half a turn, or is
        not finite, has diverged and always fails.
    max_contribution : float
        Largest contribution of one term, ``|coef| RMS(term)``, against ``RMS(q̈)``,
        both on the phase's weak-form rows (the test-function averages the fit
        minimises, so the noise of a pointwise ``q̈`` counts in neither). A term ten
        times the measured acceleration must be cancelled to 90 % by the others: the
        motion is then the small difference of large terms, and a 10 % error in one
        coefficient changes ``q̈`` by its whole size (an exploded, ill-conditioned fit).
    min_r2_weak : float
        Smallest R² of the phase's weak-form rows, the measure the fit minimises. Below 0
        the model explains the test-function averages of ``q̈`` worse than their mean.
        The pointwise R² of ``q̈`` is reported but not judged: ``q̈`` twice
        differentiated from 100-Hz markers carries noise the fit never sees (the test
        functions average it out; lab phases with pointwise R² of -1 to -38 have weak
        R² of 0.5-1 and re-simulate within a few degrees). Nor is the held-out weak R²
        (``r2_heldout``): with one unknown control level per movement, a fold that holds
        most of a movement's rows leaves its level to a few edge rows, and the figure
        measures that extrapolation (-5e5 on walk_clean's left swing thigh, whose model
        re-simulates within 1.8° over a 20° range), not the dynamics; the re-simulation
        is the out-of-sample test.
    """

    max_resim_to_range: float = 1.0
    max_contribution: float = 10.0
    min_r2_weak: float = 0.0


def refusal(fit: Mapping, acceptance: Acceptance) -> str | None:
    """Why a phase model's ``fit`` figures fail ``acceptance``, or None when they pass."""
    moves = fit.get("movements") or []
    diverged = fit.get("resim_diverged", 0)
    if diverged:
        return f"re-simulation diverged in {diverged} of {len(moves)} movement(s)"
    ratio = fit.get("resim_to_range")
    if ratio is not None and ratio > acceptance.max_resim_to_range:
        return (
            f"re-simulation RMS {np.degrees(fit['resim_rms_rad']):.2f} deg exceeds "
            f"{acceptance.max_resim_to_range:g}x the DOF's range over its movements "
            f"({np.degrees(fit['range_rad']):.2f} deg)"
        )
    contribution = fit.get("contribution_max", 0.0)
    if contribution > acceptance.max_contribution:
        return (
            f"term {fit['contribution_term']} contributes {contribution:.1f}x the measured "
            f"acceleration (bound {acceptance.max_contribution:g}x): exploded coefficients"
        )
    r2_w = fit.get("r2_weak", float("nan"))
    if not r2_w >= acceptance.min_r2_weak:
        return f"weak-form R2 {r2_w:.2f} < {acceptance.min_r2_weak:g}"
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
    rest = a_f
    if a_c.shape[1]:
        rest = a_f - a_c @ np.linalg.lstsq(a_c, a_f, rcond=None)[0]
    scale = max(float(np.sqrt(np.mean(lhs**2))), 1e-300)
    share = np.abs(xi_f) * np.sqrt(np.mean(rest**2, axis=0)) / scale
    top = int(np.argmax(share)) if share.size and np.any(xi_f != 0) else None
    return {
        "r2_weak": float(r2),
        "contribution_max": float(share[top]) if top is not None else 0.0,
        "contribution_term": names[top] if top is not None else None,
    }
