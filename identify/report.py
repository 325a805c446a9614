"""``model.json``, the equation print and the per-DOF plots of an identification."""

from __future__ import annotations

import ast
import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pipeline.formats.atomic import atomic_paths

from .extent import mark_terms
from .identifier import PhaseModel, ReducedModelIdentifier


def _finite(x):
    """JSON has no infinity: a diverged re-simulation is written as null."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x


def phase_entry(model: PhaseModel) -> dict:
    """One ``phases`` entry of ``model.json`` (DESIGN.md layout, plus the extras).

    An identified phase marks each ``rhs`` term in ``extent`` (:mod:`identify.extent`).
    A refused phase (``identified`` false) keeps its times, its ``reason`` and the fit
    figures of the last model tried, with that model's terms as ``refused_rhs``; its
    ``rhs`` is empty, so no reader can take it for a model.
    """
    std = [*model.coef_std, model.control.get("gain_std", 0.0)]
    head = {
        "phase": model.phase,
        "role": model.role,
        "identified": model.identified,
        "t0_s": model.intervals_s[0][0],
        "t1_s": model.intervals_s[-1][1],
        "intervals_s": model.intervals_s,
    }
    if not model.identified:
        return _finite(
            {
                **head,
                "reason": model.reason,
                "rhs": [],
                "refused_rhs": model.rhs(),
                "fit": model.fit,
            }
        )
    entry = {
        **head,
        "rhs": model.rhs(),
        "coef_std": std,
        "inclusion": [*model.inclusion, 1.0],
        "control": {k: v for k, v in model.control.items() if k != "gain_std"},
        "fit": model.fit,
    }
    # which terms carry to new postures (identify.extent), aligned with rhs
    entry["extent"] = [m.as_json() for m in mark_terms(model.dof, _finite(entry))]
    return _finite(entry)


def refused_phases(doc: dict) -> list[tuple[str, str, str]]:
    """``(dof, phase[:role], reason)`` of every phase ``model.json`` marks unidentified."""
    return [
        (dof, p["phase"] + (f":{p['role']}" if p.get("role") else ""), p.get("reason", ""))
        for dof, table in doc["dofs"].items()
        for p in table["phases"]
        if not p.get("identified", True)
    ]


def model_document(est: ReducedModelIdentifier, *, source: dict | None = None) -> dict:
    """The whole ``model.json`` of a fitted identifier."""
    return {
        "dofs": {
            dof: {"phases": [phase_entry(m) for m in models]} for dof, models in est.models_.items()
        },
        "derivative": {"method": est.derivative, "params": est.derivative_params},
        "regression": {
            "form": f"weak (test functions (1 - s^2)^6, window {est.window_s:.3g} s)",
            "optimizer": f"pysindy STLSQ, threshold by {est.n_folds}-fold CV (one-SE rule), raised "
            "for each phase while its model fails the acceptance bounds",
            "acceptance": asdict(est.acceptance),
            "ensemble": f"pysindy EnsembleOptimizer, bagging, {est.n_models} models",
            "phases": "gait" if est.gait_ else "whole",
        },
        "skipped": est.skipped_,
        "source": source or {},
        "fit_time_s": est.fit_time_s_,
    }


def _fmt(coef: float, term: str, first: bool) -> str:
    # a sum or difference (the hip-frame gravity) is bracketed, so the coefficient
    # visibly multiplies all of it
    body = ast.parse(term, mode="eval").body
    if isinstance(body, ast.BinOp) and isinstance(body.op, ast.Add | ast.Sub):
        term = f"({term})"
    if first:
        return f"{'-' if coef < 0 else ''}{abs(coef):.4g}*{term}"
    return f" {'-' if coef < 0 else '+'} {abs(coef):.4g}*{term}"


def equations_text(doc: dict) -> str:
    """Human-readable ``q̈ = ...`` per DOF and phase, with the fit figures."""
    lines = []
    for dof, table in doc["dofs"].items():
        for entry in table["phases"]:
            where = entry["phase"] + (f" ({entry['role']})" if entry.get("role") else "")
            if not entry.get("identified", True):
                lines.append(f"{dof} [{where}]: unidentified ({entry.get('reason')})")
                continue
            rhs = "".join(_fmt(c, t, i == 0) for i, (t, c) in enumerate(entry["rhs"]))
            fit = entry["fit"]
            resim = fit.get("resim_rms_rad")
            resim_txt = "diverged" if resim is None else f"{np.degrees(resim):.2f} deg"
            lines.append(f"{dof} [{where}]: {dof}_ddot = {rhs}")
            ctrl = entry["control"]
            if ctrl["kind"] == "piecewise_constant":
                ctrl_txt = f"u = {len(ctrl['levels'])} piecewise-constant levels"
            else:
                ctrl_txt = f"u given, gain {ctrl['gain']:.4g}"
            lines.append(
                f"    {ctrl_txt}; R2 {fit['r2']:.3f}, held-out R2 {fit['r2_heldout']:.3f}, "
                f"re-simulation RMS {resim_txt}"
            )
    for what, why in doc.get("skipped", {}).items():
        lines.append(f"{what}: not identified ({why})")
    return "\n".join(lines) + "\n"


def plot_dof(est: ReducedModelIdentifier, dof: str, path: str | Path) -> None:
    """Measured angle and the re-simulated movements of ``dof`` to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = est.time_s_
    fig, ax = plt.subplots(figsize=(9, 3.2), dpi=100)
    ax.plot(t, np.degrees(est.values_[dof]), color="0.3", lw=1.4, label="measured")
    for i, (a, b, sim) in enumerate(est.resim_.get(dof, [])):
        ax.plot(
            t[a:b],
            np.degrees(np.clip(sim, -1e3, 1e3)),
            color="tab:orange",
            lw=1.2,
            label="re-simulated (each movement)" if i == 0 else None,
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{dof} (deg)")
    lo, hi = np.degrees(np.min(est.values_[dof])), np.degrees(np.max(est.values_[dof]))
    pad = 0.15 * max(hi - lo, 1.0)
    ax.set_ylim(lo - pad, hi + pad)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{dof}: identified model re-simulated from each movement's measured start")
    # fixed margins: a tight layout would draw every figure twice (7 plots a model)
    fig.subplots_adjust(left=0.08, right=0.99, bottom=0.15, top=0.89)
    fig.savefig(path, format="png")
    plt.close(fig)


def write_model(
    est: ReducedModelIdentifier, path: str | Path, *, source: dict, plots: bool = True
) -> dict:
    """Write ``model.json`` and, unless ``plots`` is false, ``<stem>_<dof>.png`` beside it;
    all or nothing (temporary files renamed at the end). Returns the document."""
    path = Path(path)
    pngs = [path.with_name(f"{path.stem}_{dof}.png") for dof in est.models_] if plots else []
    doc = model_document(est, source=source)
    with atomic_paths(path, *pngs) as tmps:
        tmps[0].write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        for dof, tmp in zip(est.models_, tmps[1:], strict=False):
            plot_dof(est, dof, tmp)
    return doc
