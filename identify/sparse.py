"""Sparse regression of the weak-form rows: STLSQ, a cross-validated threshold, bagging.

The rows of each phase block are scaled by that block's RMS of ``b``. Control columns
(a given control, fitted levels) are exempt from thresholding: they are projected out
of ``b`` and of the candidate columns first (Frisch–Waugh–Lovell, so STLSQ on the
rest equals STLSQ with the control always in the model), and every residual candidate
column is scaled to unit RMS. The threshold is therefore relative and counts only what
a term adds beyond the control: a term whose contribution is below ``threshold`` × the
block's ``q̈`` scale is cut (a nearly constant ``sin`` of a still trunk adds nothing).

The threshold is the largest of ``THRESHOLDS`` whose K-fold cross-validated error (folds
of contiguous rows) is within one standard error of the best (the one-SE rule, so the
sparsest model the data support). pysindy's ``EnsembleOptimizer`` bags rows at that
threshold for each coefficient's spread and inclusion probability.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pysindy as ps

THRESHOLDS = (0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32, 0.64)
RIDGE = 0.01


@dataclass(frozen=True)
class SparseFit:
    """Result of :func:`sparse_fit` in the caller's units.

    ``coef``, ``coef_std``, ``inclusion`` : (n_terms,); ``threshold`` (the chosen one);
    ``heldout`` : (n_rows,) each row's prediction by the model fitted without its fold
    (NaN where that fold held every row of one of its control levels).
    """

    coef: np.ndarray
    coef_std: np.ndarray
    inclusion: np.ndarray
    threshold: float
    heldout: np.ndarray


def _stlsq(threshold: float, n_rows: int) -> ps.STLSQ:
    # ridge weight per unit-RMS column: shrinks cancelling pairs of near-collinear
    # terms below the threshold; the support is then refitted without it (unbias)
    return ps.STLSQ(threshold=threshold, alpha=RIDGE * n_rows, max_iter=20, unbias=True)


def _fit(a: np.ndarray, b: np.ndarray, threshold: float) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return np.asarray(_stlsq(threshold, len(b)).fit(a, b).coef_)[0]


def _folds(n_rows: int, n_folds: int, chunk_rows: int) -> np.ndarray:
    return (np.arange(n_rows) // chunk_rows) % n_folds


def _residualise(a_f, a_c, b):
    """``a_f`` and ``b`` with the span of the exempt columns ``a_c`` projected out."""
    if a_c.shape[1] == 0:
        return a_f, b
    proj, *_ = np.linalg.lstsq(a_c, np.column_stack([a_f, b]), rcond=None)
    rest = np.column_stack([a_f, b]) - a_c @ proj
    return rest[:, :-1], rest[:, -1]


def _scale(r_f):
    s = np.sqrt(np.mean(r_f**2, axis=0))
    return np.where(s > 1e-12 * max(float(s.max(initial=0.0)), 1e-300), s, np.inf)


def _exempt_coef(a_f, a_c, b, xi_f):
    if a_c.shape[1] == 0:
        return np.zeros(0)
    xi_c, *_ = np.linalg.lstsq(a_c, b - a_f @ xi_f, rcond=None)
    return xi_c


def _reduce(a_f, a_c, b):
    """The candidate system with the exempt columns projected out, and its column scales."""
    r_f, r_b = _residualise(a_f, a_c, b)
    return r_f, r_b, _scale(r_f)


def _solve(a_f, a_c, b, threshold, reduced=None):
    """STLSQ on the candidate columns with the exempt ones always in the model.

    ``reduced``: ``_reduce(a_f, a_c, b)`` when already computed.
    """
    r_f, r_b, scale = reduced or _reduce(a_f, a_c, b)
    xi_f = _fit(r_f / scale, r_b, threshold) / scale
    return xi_f, _exempt_coef(a_f, a_c, b, xi_f)


def _bagged(a: np.ndarray, b: np.ndarray, threshold: float, n_subset: int, *, n_models, seed):
    """Bagging at the chosen threshold (the spread and inclusion of every coefficient):
    ``(n_models, n_terms)`` STLSQ coefficients of ``b ≈ a ξ``, each on ``n_subset`` rows
    drawn from ``seed``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # EnsembleOptimizer draws its bags from numpy's legacy global state
        saved = np.random.get_state()  # noqa: NPY002
        np.random.seed(seed)  # noqa: NPY002
        ens = ps.EnsembleOptimizer(
            _stlsq(threshold, n_subset), bagging=True, n_models=n_models, n_subset=n_subset
        ).fit(a, b)
        np.random.set_state(saved)  # noqa: NPY002
    return np.array([np.asarray(c)[0] for c in ens.coef_list])


def sparse_fit(
    a: np.ndarray,
    b: np.ndarray,
    *,
    exempt: np.ndarray,
    blocks: np.ndarray,
    thresholds: tuple[float, ...] = THRESHOLDS,
    n_folds: int = 5,
    chunk_rows: int = 4,
    n_models: int = 20,
    seed: int = 0,
) -> SparseFit:
    """Sparse coefficients of ``b ≈ a ξ``.

    Parameters
    ----------
    a : (n_rows, n_terms) float
    b : (n_rows,) float
    exempt : (n_terms,) bool
        Columns never thresholded (the control).
    blocks : (n_rows,) int
        Phase block of each row (for the row normalisation).
    """
    row_scale = np.ones(len(b))
    for k in np.unique(blocks):
        sel = blocks == k
        row_scale[sel] = 1.0 / max(np.sqrt(np.mean(b[sel] ** 2)), 1e-12)
    an = a * row_scale[:, None]
    bn = b * row_scale
    a_f, a_c = an[:, ~exempt], an[:, exempt]
    # K-fold CV over contiguous chunks of rows: each row predicted without its fold
    fold = _folds(len(bn), n_folds, chunk_rows)
    errors = np.zeros((len(thresholds), n_folds))
    predicted = np.zeros((len(thresholds), len(bn)))
    valid = np.zeros(len(bn), bool)
    for f in range(n_folds):
        train, test = fold != f, fold == f
        if not test.any() or train.sum() <= a.shape[1]:
            continue
        # rows needing an exempt column (a level) the training rows never see cannot
        # be predicted: they are left out of the fold's error
        unseen = np.abs(a_c[train]).sum(axis=0) == 0
        scored = test & ~(np.abs(a_c[:, unseen]).sum(axis=1) > 0)
        for i, thr in enumerate(thresholds):
            xi_f, xi_c = _solve(a_f[train], a_c[train], bn[train], thr)
            predicted[i, test] = a_f[test] @ xi_f + a_c[test] @ xi_c
            if scored.any():
                errors[i, f] = np.mean((bn[scored] - predicted[i, scored]) ** 2)
        valid[test] = scored[test]
    mean = errors.mean(axis=1)
    se = errors.std(axis=1, ddof=1) / np.sqrt(n_folds) if n_folds > 1 else np.zeros_like(mean)
    best = int(np.argmin(mean))
    pick = max(i for i in range(len(thresholds)) if mean[i] <= mean[best] + se[best])
    threshold = thresholds[pick]
    r_f, r_b, scale = reduced = _reduce(a_f, a_c, bn)
    xi_f, xi_c = _solve(a_f, a_c, bn, threshold, reduced)
    n_subset = max(int(0.7 * len(bn)), a.shape[1] + 1)
    bags_f = _bagged(r_f / scale, r_b, threshold, n_subset, n_models=n_models, seed=seed) / scale
    bags_c = np.array([_exempt_coef(a_f, a_c, bn, x) for x in bags_f])
    coef = np.zeros(a.shape[1])
    coef[~exempt], coef[exempt] = xi_f, xi_c
    std = np.zeros(a.shape[1])
    std[~exempt] = bags_f.std(axis=0)
    std[exempt] = bags_c.std(axis=0) if bags_c.size else 0.0
    inclusion = np.ones(a.shape[1])
    inclusion[~exempt] = (bags_f != 0).mean(axis=0)
    return SparseFit(
        coef=coef,
        coef_std=std,
        inclusion=inclusion,
        threshold=float(threshold),
        heldout=np.where(valid, predicted[pick] / row_scale, np.nan),
    )
