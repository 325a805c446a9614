"""The declared bounds of an edit's control change ``Δu`` and ``Δu̇``, per DOF.

An edit adds ``Δq`` with ``Δq̈ = Δu`` (eq. 4-6); how large ``Δu`` may be says how far
the edited motion may leave what the subject did. Three sources, per DOF of the legs:

* **the identified model** (``edit --model``, and ``run``): ``|Δu| ≤ F × R_u`` and
  ``|Δu̇| ≤ F × R_u̇``, where ``R_u`` is the range of the control the DOF's identified
  swing-phase models need to follow the capture (``g u = q̈ + f(q, q̇)`` over the frames
  of that phase, which holds the identified ``control.levels`` times the gain; see
  :func:`synth.control.gait_models.capture_envelope`) and ``R_u̇`` the range of its rate over
  the same frames. ``F`` (:data:`MODEL_FRACTION`, 0.5) is the share the re-synthesis
  widens each envelope by on each side (``synth.gait.resynth.ENVELOPE_MARGIN``): any
  ``ū`` inside the envelope plus a ``Δu`` within ``F R_u`` stays inside the envelope the
  synthesis holds the subject's controls to. A DOF with no identified swing phase takes
  the capture's bounds (below), and says so;
* **the capture** (no model): the DOF's own peak ``|q̈|`` and ``|q⃛|`` over the clip
  (no floor: a smooth capture gets small bounds);
* **declared** (``--du-max``, ``--du-rate-max``): one value for every DOF, over either
  of the above.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline import SEGMENTS, Motion
from pipeline.core.phases import swing_side
from pipeline.core.terms import TermError
from pipeline.formats.model_io import ModelFile

#: ``|Δu| ≤ MODEL_FRACTION × R_u`` (and its rate) with a model: the re-synthesis's
#: envelope margin (``synth.gait.resynth.ENVELOPE_MARGIN``; a test holds them equal).
MODEL_FRACTION = 0.5
#: The phases a swing edit displaces the leg in (the leg has the swing role there).
SWING_PHASES = ("TO", "SS", "L")
LEG_DOFS = tuple(s for s in SEGMENTS if s != "trunk")


class ModelUnusable(ValueError):
    """A ``model.json`` whose swing terms model (3) cannot read (one line: DOF, phase)."""


@dataclass(frozen=True)
class DisplacementBounds:
    """Declared bounds of the control change: ``|Δu| ≤ du_max``, ``|Δu̇| ≤ du_rate_max``.

    ``per_dof``: ``((dof, du_max_radps2, du_rate_max_radps3, source), ...)``; a DOF not
    listed takes the two scalars, which otherwise hold the largest listed (for a
    summary). ``source``: ``"declared"``, ``"capture"`` or ``"model"`` (where any DOF's
    bounds came from the model).
    """

    du_max_radps2: float = 400.0
    du_rate_max_radps3: float = 40000.0
    max_change_rad: float = 0.2
    per_dof: tuple = ()
    source: str = "declared"

    def of(self, dof: str) -> tuple[float, float]:
        """``(|Δu| bound rad/s², |Δu̇| bound rad/s³)`` of ``dof``."""
        for name, du, rate, _ in self.per_dof:
            if name == dof:
                return du, rate
        return self.du_max_radps2, self.du_rate_max_radps3

    def scaled(self, factor: float) -> DisplacementBounds:
        """Every bound times ``factor``."""
        return replace(
            self,
            du_max_radps2=factor * self.du_max_radps2,
            du_rate_max_radps3=factor * self.du_rate_max_radps3,
            per_dof=tuple((d, factor * u, factor * r, s) for d, u, r, s in self.per_dof),
        )

    def describe(self) -> dict:
        """The report's ``bounds`` block."""
        return {
            "du_max_radps2": self.du_max_radps2,
            "du_rate_max_radps3": self.du_rate_max_radps3,
            "max_change_rad": self.max_change_rad,
            "source": self.source,
            "per_dof": {
                d: {"du_max_radps2": u, "du_rate_max_radps3": r, "from": s}
                for d, u, r, s in self.per_dof
            },
        }


def _derivatives(motion: Motion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    a = np.gradient(v, motion.time_s, axis=0)
    return v, a, np.gradient(a, motion.time_s, axis=0)


def capture_peaks(motion: Motion) -> dict[str, tuple[float, float]]:
    """Per leg DOF its own peak ``(|q̈| rad/s², |q⃛| rad/s³)`` over the clip."""
    _, acc, jerk = _derivatives(motion)
    out = {}
    for dof in LEG_DOFS:
        j = SEGMENTS.index(dof)
        out[dof] = (float(np.abs(acc[:, j]).max()), float(np.abs(jerk[:, j]).max()))
    return out


def model_ranges(motion: Motion, doc: ModelFile) -> dict[str, tuple[float, float, list[str]]]:
    """Per leg DOF with an identified swing-phase model: ``(R_u rad/s², R_u̇ rad/s³,
    phases)``, the ranges of ``g u = q̈ + f`` and of its rate over the frames of those
    phases (unioned with the identified levels times the gain); see the module doc."""
    from ..control.gait_models import model_f, phase_dynamics

    v, acc, _ = _derivatives(motion)
    phase, side = np.asarray(motion.phase), swing_side(motion)
    spans: dict[str, list] = {}
    for sw in ("l", "r"):
        for ph in SWING_PHASES:
            frames = np.flatnonzero((phase == ph) & (side == sw))
            if not frames.size:
                continue
            try:
                dyns = phase_dynamics(doc, motion.skeleton, phase=ph, swing=sw)
            except TermError as exc:  # the file's terms, not ours
                raise ModelUnusable(f"not a usable model ({exc})") from None
            for dof in (f"{k}_{sw}" for k in ("thigh", "shank", "foot")):
                dyn = dyns[dof]
                if dyn.source != "identified":
                    continue
                gu = acc[:, SEGMENTS.index(dof)] + model_f(dyn, motion.angles_rad, v)
                rate = np.gradient(gu, motion.time_s)[frames]
                lo, hi = float(gu[frames].min()), float(gu[frames].max())
                if dyn.envelope is not None:  # the levels (means of u) lie inside
                    lo = min(lo, dyn.gain * dyn.envelope[0], dyn.gain * dyn.envelope[1])
                    hi = max(hi, dyn.gain * dyn.envelope[0], dyn.gain * dyn.envelope[1])
                spans.setdefault(dof, []).append((lo, hi, float(rate.min()), float(rate.max()), ph))
    out = {}
    for dof, rows in spans.items():
        lo, hi = min(r[0] for r in rows), max(r[1] for r in rows)
        rlo, rhi = min(r[2] for r in rows), max(r[3] for r in rows)
        out[dof] = (hi - lo, rhi - rlo, [r[4] for r in rows])
    return out


def edit_bounds(
    motion: Motion,
    *,
    model: ModelFile | None = None,
    fraction: float = MODEL_FRACTION,
    du_max_radps2: float | None = None,
    du_rate_max_radps3: float | None = None,
    max_change_rad: float = 0.2,
) -> DisplacementBounds:
    """The per-DOF bounds of an edit of ``motion`` (module doc): from ``model`` (a checked
    ``model.json``) where it identifies the DOF's swing, else the capture's own
    peaks; a given ``du_max_radps2`` / ``du_rate_max_radps3`` replaces that bound for
    every DOF."""
    peaks = capture_peaks(motion)
    ranges = model_ranges(motion, model) if model is not None else {}
    rows = []
    for dof in LEG_DOFS:
        if dof in ranges:
            du, rate = fraction * ranges[dof][0], fraction * ranges[dof][1]
            src = f"model ({fraction:g} x the range of {'/'.join(ranges[dof][2])} swing)"
        else:
            du, rate = peaks[dof]
            src = "capture" + (" (no identified swing model)" if model is not None else "")
        if du_max_radps2 is not None:
            du = du_max_radps2
        if du_rate_max_radps3 is not None:
            rate = du_rate_max_radps3
        if du_max_radps2 is not None and du_rate_max_radps3 is not None:
            src = "declared"
        rows.append((dof, float(du), float(rate), src))
    sources = {r[3].split(" ")[0] for r in rows}
    return DisplacementBounds(
        du_max_radps2=max(r[1] for r in rows),
        du_rate_max_radps3=max(r[2] for r in rows),
        max_change_rad=max_change_rad,
        per_dof=tuple(rows),
        source="model" if "model" in sources else sources.pop() if len(sources) == 1 else "mixed",
    )
