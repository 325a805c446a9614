"""The synthesis tasks as the user asks for them: ``rotosynth synth`` (a gait re-synthesised
on the identified model) and ``rotosynth stairs``, one set of checks, solves, refusals
and writes for the command line and the studio (as :mod:`pipeline.edge.edit` is for the
edit). Above the stages (``synth`` is imported inside the functions), below both
applications.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import BadInput
from .edit import at_the_edge
from .values import SYNTH_CLEARANCE_M

__all__ = [
    "climb_of",
    "stairs_model_of",
    "stairs_spec_of",
    "synth_of",
    "synth_options_for",
    "write_climb",
    "write_synth",
]


def synth_options_for(
    *,
    step_length_scale,
    rate_scale,
    steps,
    control="bang-slope-bang",
    envelope_margin=0.5,
    clearance_m=SYNTH_CLEARANCE_M,
):
    """``synth``'s task (a :class:`synth.gait.resynth.SynthOptions`), checked as the
    command checks it (its ``ValueError``: :class:`BadInput`); ``clearance_m``: the swing
    soles' lift, the command's default unless given."""
    from synth.gait.resynth import SynthOptions

    return at_the_edge(
        SynthOptions,
        step_length_scale=step_length_scale,
        rate_scale=rate_scale,
        steps=steps,
        control=control,
        envelope_margin=envelope_margin,
        clearance_m=clearance_m,
    )


def synth_of(motion, doc, options, *, where: str):
    """``rotosynth synth``'s result (a ``SynthResult``) on ``motion`` and the model ``doc``
    (a ``ModelFile``); a task the model cannot do is bad input, its line starting with
    ``where`` (``"MOTION on MODEL"``)."""
    from synth.gait.resynth import SynthInfeasible, synthesise_gait

    try:
        return synthesise_gait(motion, doc, options)
    except SynthInfeasible as exc:
        raise BadInput(f"{where}: {exc}") from None


def write_synth(result, out: Path, *, model: str) -> dict:
    """The synthesised motion (``out`` + sidecar), its report (naming ``model``) and plot,
    all or nothing; returns the report."""
    from synth.gait.report import plot_synth, synth_report

    from ..formats.motion_io import write_motion_outputs

    report = synth_report(result)
    report["model"] = str(model)
    write_motion_outputs(
        out, result.motion, report=report, plot=lambda png: plot_synth(result, png)
    )
    return report


def stairs_spec_of(*, rise_m, going_m, steps, down=False, landing_after=None):
    """``stairs``' staircase (a :class:`synth.stairs.climb.StairSpec`), checked as the
    command checks it."""
    from synth.stairs.climb import StairSpec

    return at_the_edge(
        StairSpec,
        rise_m=rise_m,
        going_m=going_m,
        steps=steps,
        down=down,
        landing_after=landing_after,
    )


def stairs_model_of(path) -> tuple:
    """``(document, whether it holds identified swing terms)`` of ``stairs --model``
    (``(None, False)`` without one); a model with none usable is bad input."""
    if not path:
        return None, False
    from synth.stairs.climb import identified_swing_terms

    from ..formats.model_io import read_model

    doc = read_model(path)
    try:
        return doc, bool(identified_swing_terms(doc))
    except ValueError as exc:
        raise BadInput(f"{path}: not a usable model.json ({exc})") from None


def climb_of(spec, *, height_m: float, model, identified: bool):
    """``rotosynth stairs``' climb: ``(motion, report, stats)``. A climb the figure cannot
    do, or one through the stairs, is bad input (``stairs RISE x GOING m: …``)."""
    from synth.stairs.climb import StairsInfeasible, climb_stairs
    from synth.stairs.report import climb_fault, stairs_report

    from ..core.skeleton import Skeleton

    where = f"stairs {spec.rise_m:g} x {spec.going_m:g} m"
    try:
        motion, stats = climb_stairs(spec, skeleton=Skeleton.from_height(height_m), model=model)
    except StairsInfeasible as exc:
        raise BadInput(f"{where}: {exc}") from None
    report = stairs_report(motion, stats)
    fault = climb_fault(report, down=spec.down, identified=identified)
    if fault is not None:  # a climb that goes through the stairs is no climb
        raise BadInput(f"{where}: {fault}")
    return motion, report, stats


def write_climb(motion, report: dict, out: Path) -> None:
    """The climb (``out`` + sidecar), its report and plot, all or nothing."""
    from synth.stairs.report import plot_climb

    from ..formats.motion_io import write_motion_outputs

    write_motion_outputs(out, motion, report=report, plot=lambda png: plot_climb(motion, png))
