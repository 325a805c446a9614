"""The block-diagonal fit of one DOF's phases and what it gives per phase
(:class:`identify.identifier.ReducedModelIdentifier`'s steps 4 and 5): the system of all
phases, each phase's ``model.json`` entry and its re-simulated movements."""

from __future__ import annotations

import numpy as np

from pipeline.core.phases import runs

from .acceptance import pointwise_contribution, weak_figures
from .resim import resimulate, start_velocity

#: a DOF whose range is under this holds still (not identified)
STILL_RANGE_RAD = np.radians(1.0)
#: the spread (RMS about its mean) of an angle moving steadily through STILL_RANGE_RAD:
#: the least spread :func:`validate`'s R² of a re-simulated angle is measured against
STILL_SPREAD_RAD = STILL_RANGE_RAD / np.sqrt(12.0)
# a re-simulated angle more than half a turn from the measured one has diverged: the
# segment points the other way, and no RMS of that error describes a fit
DIVERGED_RAD = np.pi


def assemble(blocks, terms, gravity, *, keep_gravity: bool):
    """All phase blocks as one block-diagonal system ``(a, b, exempt, rows, spans)``;
    ``gravity``: the DOF's own gravity term and the one taken in a block that lacks
    it, exempt from the threshold with ``keep_gravity``.

    ``blocks``: per phase ``(key, frames, lhs, a_f, a_c, f_idx, c_idx)``, the weak-form
    rows of its free terms and of its control columns.
    """
    n_rows = sum(len(blk[2]) for blk in blocks)
    n_cols = sum(blk[3].shape[1] + blk[4].shape[1] for blk in blocks)
    big_a = np.zeros((n_rows, n_cols))
    big_b = np.zeros(n_rows)
    exempt = np.zeros(n_cols, bool)
    block_of_row = np.zeros(n_rows, int)
    r = c = 0
    spans = []
    for k, (_, _, lhs, a_f, a_c, f_idx, _) in enumerate(blocks):
        nr, nf, nc = len(lhs), a_f.shape[1], a_c.shape[1]
        big_a[r : r + nr, c : c + nf] = a_f
        big_a[r : r + nr, c + nf : c + nf + nc] = a_c
        exempt[c + nf : c + nf + nc] = True
        if keep_gravity:
            own = gravity[0] if any(terms[j] == gravity[0] for j in f_idx) else gravity[1]
            exempt[c : c + nf] = [terms[j] == own for j in f_idx]
        big_b[r : r + nr] = lhs
        block_of_row[r : r + nr] = k
        spans.append((r, r + nr, c, c + nf, c + nf + nc))
        r, c = r + nr, c + nf + nc
    return big_a, big_b, exempt, block_of_row, spans


def phase_entries(
    dof, fit, blocks, spans, theta, u_cols, terms, movements, labels, *, known, values, time_s
):
    """Per phase key ``(entry, f_idx, xi_f, c_idx, xi_c)`` of a sparse fit; ``values``: the
    angles and their derivatives by column name ((n,) rad, rad/s, rad/s²), ``time_s`` (n,)."""
    fitted = {}
    for (key, frames, lhs, a_f, a_c, f_idx, c_idx), (r0, r1, c0, c1, c2) in zip(
        blocks, spans, strict=True
    ):
        xi_f, xi_c = fit.coef[c0:c1], fit.coef[c1:c2]
        pred = theta[frames][:, f_idx] @ xi_f + u_cols[frames][:, c_idx] @ xi_c
        meas = values[f"{dof}_ddot"][frames]
        r2 = 1.0 - np.sum((meas - pred) ** 2) / max(np.sum((meas - meas.mean()) ** 2), 1e-300)
        seen = np.isfinite(fit.heldout[r0:r1])
        bn, heldout = lhs[seen], fit.heldout[r0:r1][seen]
        r2_h = (
            1.0 - np.sum((bn - heldout) ** 2) / max(np.sum((bn - bn.mean()) ** 2), 1e-300)
            if seen.sum() > 2
            else float("nan")
        )
        keep = xi_f != 0
        names = [terms[j] for j in f_idx]
        weak = weak_figures(lhs, a_f, a_c, xi_f, xi_c, names)
        weak |= pointwise_contribution(
            meas, theta[frames][:, f_idx], u_cols[frames][:, c_idx], xi_f, names
        )
        phase, _, role = key.partition(":")
        entry = {
            "dof": dof,
            "phase": phase,
            "role": role or None,
            "intervals_s": [
                [float(time_s[a]), float(end_time(time_s, b))]
                for lab, a, b in runs(labels)
                if lab == key
            ],
            "terms": [terms[j] for j in f_idx[keep]],
            "coef": [float(x) for x in xi_f[keep]],
            "coef_std": [float(x) for x in fit.coef_std[c0:c1][keep]],
            "inclusion": [float(x) for x in fit.inclusion[c0:c1][keep]],
            "fit": {
                "r2": float(r2),
                "r2_heldout": float(r2_h),
                **weak,
                "threshold": fit.threshold,
                "weak_rows": int(r1 - r0),
                "candidates": [terms[j] for j in f_idx],
            },
        }
        if known:
            gain = float(xi_c[0]) if len(xi_c) else 1.0
            entry["control"] = {
                "kind": "given",
                "gain": gain,
                "gain_std": float(fit.coef_std[c1:c2][0]) if len(xi_c) else 0.0,
            }
        else:
            levels = [
                [
                    float(time_s[movements[m][1]]),
                    float(end_time(time_s, movements[m][2])),
                    float(u),
                ]
                for m, u in zip(c_idx, xi_c, strict=True)
            ]
            entry["control"] = {"kind": "piecewise_constant", "gain": 1.0, "levels": levels}
        fitted[key] = (entry, f_idx, xi_f, c_idx, xi_c)
    return fitted


def end_time(time_s: np.ndarray, b: int) -> float:
    """The time frame ``b`` starts (one frame past the last: the next frame's), s."""
    t = time_s
    return t[b] if b < len(t) else t[-1] + (t[-1] - t[-2])


def validate(dof, fitted, movements, terms, u_cols, *, dt_s, held, values, time_s):
    """Re-simulate every movement of a fitted phase; RMS per movement into ``fit``,
    with the RMS of holding still at each movement's start (``still_rms_rad``), the
    DOF's range over the movements (``range_rad``, RMS-pooled) and the in-sample R² of
    the re-simulated angle (``resim_r2``: against each movement's own mean, the spread
    floored at a 1° ramp's, :data:`STILL_SPREAD_RAD`).

    ``fitted`` maps a phase key to ``(entry, f_idx, xi_f, c_idx, xi_c)``. Returns per
    key the ``(a, b, simulated angle)`` of its movements; ``values`` and ``time_s`` as
    :func:`phase_entries`'.
    """
    chosen = [(key, a, b) for key, a, b in movements if key in fitted]
    if not chosen:
        return {}
    coef = np.zeros((len(chosen), len(terms)))
    drive = np.zeros((len(chosen), len(values[dof])))
    for row, (key, _, _) in enumerate(chosen):
        _, f_idx, xi_f, c_idx, xi_c = fitted[key]
        coef[row, f_idx] = xi_f
        drive[row] = u_cols[:, c_idx] @ xi_c
    sims = resimulate(
        dof,
        [(a, b) for _, a, b in chosen],
        terms,
        coef,
        drive,
        values,
        dt_s=dt_s,
        held=held,
        v0=[start_velocity(values[dof], a, b, dt_s=dt_s) for _, a, b in chosen],
    )
    for entry, *_ in fitted.values():
        entry["fit"]["movements"] = []
    out, sq, still, span, spread = {}, {}, {}, {}, {}
    for (key, a, b), sim in zip(chosen, sims, strict=True):
        out.setdefault(key, []).append((a, b, sim))
        err = sim - values[dof][a:b]
        with np.errstate(invalid="ignore"):
            if not np.all(np.abs(err) <= DIVERGED_RAD):  # flipped over, or not finite
                err = np.full_like(err, np.inf)
        still.setdefault(key, []).append((values[dof][a:b] - values[dof][a]) ** 2)
        span.setdefault(key, []).append(np.full(b - a, np.ptp(values[dof][a:b]) ** 2))
        spread.setdefault(key, []).append((values[dof][a:b] - np.mean(values[dof][a:b])) ** 2)
        with np.errstate(all="ignore"):
            rms = float(np.sqrt(np.mean(err**2)))
            if not np.isfinite(rms):  # an unstable model diverged: reported, not hidden
                rms = float("inf")
            sq.setdefault(key, []).append(err**2)
        fitted[key][0]["fit"]["movements"].append(
            [float(time_s[a]), float(end_time(time_s, b)), rms]
        )
    for key, parts in sq.items():
        fit = fitted[key][0]["fit"]
        with np.errstate(all="ignore"):
            total = float(np.sqrt(np.mean(np.concatenate(parts))))
        fit["resim_rms_rad"] = total if np.isfinite(total) else float("inf")
        fit["resim_max_movement_rms_rad"] = max(x[2] for x in fit["movements"])
        fit["resim_diverged"] = sum(not np.isfinite(x[2]) for x in fit["movements"])
        fit["still_rms_rad"] = float(np.sqrt(np.mean(np.concatenate(still[key]))))
        fit["range_rad"] = float(np.sqrt(np.mean(np.concatenate(span[key]))))
        fit["resim_to_range"] = fit["resim_rms_rad"] / max(fit["range_rad"], STILL_RANGE_RAD)
        fit["spread_rad"] = float(np.sqrt(np.mean(np.concatenate(spread[key]))))
        fit["resim_r2"] = (
            1.0 - (fit["resim_rms_rad"] / max(fit["spread_rad"], STILL_SPREAD_RAD)) ** 2
        )
    return out
