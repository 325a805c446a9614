"""What several ``rotosynth`` commands share: the progress bar, the scale and edit
options read from their arguments, the run's printed summary."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ...core.errors import BadInput
from ...edge.edit import edit_options_of

if TYPE_CHECKING:
    from ...formats.calibration_io import Lens


def synth_options_of(args, *, prefix: str = ""):
    """``synth``'s task from its arguments (``run`` spells them ``--task-...``)."""
    from ...edge.tasks import synth_options_for

    return synth_options_for(
        step_length_scale=getattr(args, f"{prefix}step_length_scale"),
        rate_scale=getattr(args, f"{prefix}rate_scale"),
        steps=getattr(args, f"{prefix}steps"),
        control=args.control,
        envelope_margin=args.envelope_margin,
        clearance_m=getattr(args, f"{prefix}clearance"),
    )


def csv_output(path, what: str) -> None:
    """A motion is written as a ``.csv`` beside its ``.json``: else refused, naming ``what``."""
    if not str(path).lower().endswith(".csv"):
        raise BadInput(f"{path}: {what} is written as a .csv (with its .json)")


def progress_bar(desc: str, total: int):
    """A tqdm progress bar on a terminal, nothing otherwise; returns (update, close)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="frame", disable=not sys.stderr.isatty(), leave=False)
    return bar.update, bar.close


def print_run(report: dict, out: Path, prefix: str) -> None:
    """Where a run put everything, one line per stage."""
    st, t = report["stages"], report["timings_s"]
    stage = "track" if "track" in st else "import"
    tr, ident, ed = st[stage], st["identify"], st["edit"]["clip"]
    c = ed["min_swing_clearance_m"]
    fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    lines = [
        f"{stage}ed {Path(report['input']).name} ({tr['frames']} frames) in "
        f"{t[stage + '_s']:.1f} s -> {out / stage}/ (markers.csv, markers.trc, motion.csv/json, "
        + ("overlay.mp4, " if stage == "track" else "")
        + f"{stage}_report.json)",
        f"identified {len(ident['dofs'])} DOFs in {ident['fit_time_s']:.2f} s -> "
        f"{out / 'model.json'} (+ model_<dof>.png)",
        f"edited: lowest swing sole {fmt(c['before'])} -> {fmt(c['after'])} m, angle change "
        f"max {ed['angle_change_deg']['max']:.1f} deg, Δu bounds from "
        f"{st['edit']['bounds'].get('source', 'the capture')}"
        + (
            f", {len(st['edit']['not_reached'])} swing(s) short"
            if st["edit"]["not_reached"]
            else ""
        )
        + f" -> {out / 'edited.csv'} (+ edited.json, edited_report.json, edited.png)",
        f"rendered the corrected gait with the captured one as a ghost -> {out / 'clip.mp4'} "
        f"({st['render']['frames']} frames, {st['render']['fps']:.0f} fps)",
    ]
    if st["compare"] is not None:
        left = "source overlay" if stage == "track" else "captured"
        lines.append(f"{left} | corrected render, in sync -> {out / 'compare.mp4'}")
    lines.append(f"whole run {t['total_s']:.1f} s; report {out / 'run_report.json'}")
    for line in lines:
        print(f"{prefix}: {line}")


def parallax_of(args) -> tuple[float, float] | None:
    """``(camera_distance_m, leg_separation_m)``, both or neither given."""
    d, sep = args.camera_distance_m, args.leg_separation_m
    if (d is None) != (sep is None):
        raise BadInput("give both --camera-distance-m and --leg-separation-m, or neither")
    return None if d is None else (d, sep)


def scale_of(args) -> tuple[float | None, float | None, Lens | None]:
    """``(height_m, px_per_m, lens)`` from ``--height-m`` / ``--calibration`` (the
    calibration read and checked here, once: :func:`~pipeline.formats.calibration_io.read_calibration`)."""
    from ...formats.calibration_io import read_calibration

    if args.calibration:
        cal = read_calibration(args.calibration)
        return None, cal.px_per_m, cal.lens
    return args.height_m, None, None


def run_options_of(args, *, overwrite: bool):
    """The :class:`RunOptions` of ``run`` / ``batch`` arguments (validated here, once)."""

    from ...track import read_track_config

    # the files a run reads checked before its stages are loaded
    track_config = read_track_config(args.config)
    height_m, px_per_m, lens = scale_of(args)
    from ...exchange.lab_motion import LabOptions
    from ...render.clip import RenderOptions
    from ..run import RunOptions

    w, h = args.size or (1280, 720)
    edit = edit_options_of(args)
    synth = None
    if (
        args.task_step_length_scale != 1.0
        or args.task_rate_scale != 1.0
        or args.task_steps is not None
    ):
        synth = synth_options_of(args, prefix="task_")
    return RunOptions(
        height_m=height_m,
        px_per_m=px_per_m,
        lens=lens,
        marker_map=args.map,
        lab=LabOptions(straight_part=args.straight_part),
        track_config=track_config,
        edit=edit,
        edit_bounds=args.edit_bounds,
        synth=synth,
        render=RenderOptions(width=w, height=h, hud=not args.no_hud),
        compare=not args.no_compare,
        overwrite=overwrite,
        source_size=args.size is None,
    )
