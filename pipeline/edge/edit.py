"""The edit as the user asks for it, one set of checks for the command line and the studio.

``rotosynth edit`` / ``run`` and the studio's settings build the edit from the same
values through these functions, so a value the command refuses the studio refuses too,
and both write and report the edit alike. Above the stages (it calls ``synth``, inside
the functions), below both applications (:mod:`pipeline.app`, :mod:`studio`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..core.errors import BadInput
from .values import positive_number

if TYPE_CHECKING:
    from ..formats.model_io import ModelFile

__all__ = [
    "at_the_edge",
    "edit_model_of",
    "edit_of",
    "edit_options_for",
    "edit_options_of",
    "positive_number",
    "skeleton_file",
    "source_times",
    "warn_shortfalls",
    "write_edit",
]


def at_the_edge(make, **options):
    """``make(**options)``: a configuration (a frozen dataclass that checks itself),
    built where the command line is read; its ``ValueError`` is the user's input."""
    try:
        return make(**options)
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def edit_options_of(args, *, skeleton=None):
    """The :class:`synth.edit.editing.EditOptions` of the edit arguments."""
    from synth.edit.editing import EditOptions

    return at_the_edge(
        EditOptions,
        clearance_m=args.clearance,
        step_length_scale=args.step_length_scale,
        rate_scale=args.rate_scale,
        skeleton=skeleton,
        du_max_radps2=args.du_max,
        du_rate_max_radps3=args.du_rate_max,
        **(
            {"model_fraction": args.model_fraction}
            if getattr(args, "model_fraction", None) is not None
            else {}
        ),
        plant_feet=args.plant_feet,
        strict=args.strict,
    )


def skeleton_file(path: str, current):
    """A Skeleton from a JSON/TOML file holding ``segment_lengths_m`` (and ``ankle_in_foot_m``)."""
    from ..core.skeleton import SEGMENTS, Skeleton
    from ..formats.tomlio import read_document

    doc = read_document(path, what="segment-length")
    lengths = doc.get("segment_lengths_m") if isinstance(doc, dict) else None
    if not isinstance(lengths, dict):
        raise BadInput(f"{path}: needs a segment_lengths_m table")
    missing = [s for s in SEGMENTS if s not in lengths]
    if missing:
        raise BadInput(f"{path}: segment_lengths_m lacks {', '.join(missing)}")
    try:
        values = {s: float(lengths[s]) for s in SEGMENTS}
        ankle = doc.get("ankle_in_foot_m")
        if ankle is None:
            ratio = (values["foot_l"] + values["foot_r"]) / (
                current.length("foot_l") + current.length("foot_r")
            )
            ankle = [v * ratio for v in current.ankle_in_foot_m]
        return Skeleton(values, (float(ankle[0]), float(ankle[1])))
    except (TypeError, ValueError, IndexError) as exc:
        raise BadInput(f"{path}: bad segment lengths ({exc})") from None


def edit_options_for(motion, args):
    """The edit options of ``rotosynth edit``'s arguments on ``motion`` (a retarget's
    skeleton from ``--segment-lengths`` or ``--height-m``), validated as the command does."""
    skeleton = None
    if getattr(args, "segment_lengths", None):
        skeleton = skeleton_file(args.segment_lengths, motion.skeleton)
    elif args.height_m:
        skeleton = motion.skeleton.scaled(args.height_m / motion.skeleton.height_m)
    return edit_options_of(args, skeleton=skeleton)


def edit_model_of(args) -> ModelFile | None:
    """The checked ``model.json`` of ``--model`` (None without one), parsed here, once."""
    path = getattr(args, "model", None)
    if not path:
        return None
    from ..formats.model_io import read_model

    return read_model(path)


def edit_of(motion, args, *, where, model: ModelFile | None = None):
    """``rotosynth edit``'s result on ``motion`` (``model``: the ``--model`` file,
    read from ``args`` when not given); an infeasible edit is bad input, its one line
    starting with ``where``."""
    from synth.edit.bounds import ModelUnusable
    from synth.edit.displacement import EditInfeasible
    from synth.edit.editing import edit_motion

    options = edit_options_for(motion, args)
    model = model if model is not None else edit_model_of(args)
    try:
        return edit_motion(motion, options, model=model)
    except EditInfeasible as exc:  # anything else is ours: exit 1, "internal error"
        raise BadInput(f"{where}: {exc}") from None
    except ModelUnusable as exc:  # a model.json whose terms model (3) cannot use
        raise BadInput(f"{getattr(args, 'model', None) or 'model.json'}: {exc}") from None


def write_edit(motion, result, out: Path) -> dict:
    """The edited motion (``out`` + sidecar), ``<out>_report.json`` and ``<out>.png``.

    All or nothing; returns the report.
    """
    from synth.edit.report import edit_report, plot_edit

    from ..formats.motion_io import write_motion_outputs

    report = edit_report(motion, result)
    write_motion_outputs(
        out, result.motion, report=report, plot=lambda png: plot_edit(motion, result, png)
    )
    return report


def warn_shortfalls(command: str, lines: list[str]) -> None:
    """One stderr line for the swings an edit could not lift to its clearance."""
    if lines:
        more = (
            f" (and {len(lines) - 1} more swing(s); see the edit report)" if len(lines) > 1 else ""
        )
        print(f"rotosynth {command}: warning: {lines[0]}{more}", file=sys.stderr)


def source_times(edited, captured):
    """For each captured frame, the time of the edited motion that shows it: ``(n,)`` s.

    A re-timed edit plays ``rate_scale`` times faster: source time ``t`` is shown at
    ``t0 + (t − t0) / rate_scale``.
    """
    rate = float(edited.source.get("edited", {}).get("rate_scale", 1.0) or 1.0)
    t0 = captured.time_s[0]
    return t0 + (captured.time_s - t0) / rate
