"""The stages of ``rotosynth run`` (:func:`pipeline.app.run.run_pipeline`): capture, identify,
edit, synthesise and render, each writing its files into the run folder."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core.errors import BadInput
from ..edge.edit import source_times, write_edit
from ..formats.model_io import ModelFile
from ..render.clip import RenderOptions
from .run import RunOptions, clip_size, with_progress


def identify_summary(doc: dict, est) -> dict:
    """Per DOF: phases identified and refused, mean R² on q̈ and worst re-simulation RMS
    (deg) of the identified ones."""
    dofs = {}
    for dof, entry in doc["dofs"].items():
        fits = [p["fit"] for p in entry["phases"] if p.get("identified", True)]
        r2 = [f["r2"] for f in fits if f.get("r2") is not None]
        rms = [f["resim_rms_rad"] for f in fits if f.get("resim_rms_rad") is not None]
        dofs[dof] = {
            "phases": len(fits),
            "phases_refused": len(entry["phases"]) - len(fits),
            "r2_mean": float(np.mean(r2)) if r2 else None,
            "resim_rms_deg_max": float(np.degrees(max(rms))) if rms else None,
        }
    return {"fit_time_s": est.fit_time_s_, "dofs": dofs}


def _same_frames(edited, captured, render: RenderOptions, source: dict) -> bool:
    """Whether one rendering pass serves both clips: same frame times, same aspect."""
    same_times = edited.n_frames == captured.n_frames and np.allclose(
        edited.time_s, captured.time_s
    )
    aspect = render.width / render.height
    return (
        render.fps is None
        and same_times
        and abs(source["width"] / source["height"] / aspect - 1) < 0.01
    )


def capture(video, out: Path, meta, options: RunOptions, progress):
    """Stage 1: ``(the captured motion, the stage's report)``; the stage's
    files in ``out / stage``."""
    if meta is None:  # a lab file
        from ..exchange.importing import import_lab, write_import

        t = time.perf_counter()
        imported = import_lab(video, map_path=options.marker_map, options=options.lab)
        return imported.motion, write_import(imported, out / "import", t_start=t)
    from ..formats.video import expected_frames
    from ..track import track, write_track

    t = time.perf_counter()
    tracked = with_progress(
        progress,
        "track",
        expected_frames(meta),
        track,
        video,
        config=options.track_config,
        height_m=options.height_m,
        px_per_m=options.px_per_m,
        lens=options.lens,
    )
    report = write_track(tracked, video, out / "track", overlay=True, t_start=t)
    return tracked.motion, report


def identify(video, captured, out: Path, stage: str) -> tuple:
    """Stage 2: the fitted identifier, the ``model.json`` it wrote (a
    :class:`~pipeline.formats.model_io.ModelFile`, as the later stages take it) and its
    summary (:func:`identify_summary`)."""
    from identify import ReducedModelIdentifier, write_model
    from identify.errors import IdentifyRefused

    from ..formats.model_io import parse_model

    try:
        est = ReducedModelIdentifier().fit(captured)
    except IdentifyRefused as exc:  # the identifier's checks; any other error is ours
        raise BadInput(f"{video}: identification failed: {exc}") from None
    doc = write_model(est, out / "model.json", source={"motion": str(out / stage / "motion.csv")})
    return est, parse_model(doc, where=str(out / "model.json")), identify_summary(doc, est)


def edit(video, captured, out: Path, options: RunOptions, *, model: ModelFile | None):
    """Stage 3: the edit's result and report (``edited.csv`` and its files); ``model``:
    the identified ``model.json`` that bounds ``Δu`` (None: the capture)."""
    from synth.edit.bounds import ModelUnusable
    from synth.edit.displacement import EditInfeasible
    from synth.edit.editing import EditOptions, edit_motion

    edit_options = options.edit if options.edit is not None else EditOptions(clearance_m=0.02)
    try:
        edited = edit_motion(captured, edit_options, model=model)
    except (EditInfeasible, ModelUnusable) as exc:
        raise BadInput(f"{video}: edit: {exc}") from None
    return edited, write_edit(captured, edited, out / "edited.csv")


def edit_model_record(bounds: dict, with_model: bool) -> dict | None:
    """``run_report.json``'s ``models.edit``: which model bounded the edit's ``Δu``, per
    DOF where the bounds came from (None: the capture bounded it, as asked)."""
    if not with_model:
        return None
    per_dof = {d: b["from"] for d, b in bounds.get("per_dof", {}).items()}
    return {
        "model": "model.json",
        "bounds_from": bounds.get("source"),
        "dofs_from_model": [d for d, src in per_dof.items() if src.startswith("model")],
        "per_dof": per_dof,
    }


def synth(video, captured, model: ModelFile, out: Path, options: RunOptions) -> dict:
    """Stage 3b: the task of ``options.synth`` on the identified model (``synth.csv`` and
    its files, as ``rotosynth synth`` writes them); returns the figures of its report."""
    from ..edge.tasks import synth_of, write_synth

    result = synth_of(captured, model, options.synth, where=f"{video}: synth")
    report = write_synth(result, out / "synth.csv", model="model.json")
    return {k: report[k] for k in ("task", "figures", "models_from", "timings_s")}


def render(captured, edited, out: Path, meta, options: RunOptions, progress):
    """Stages 4 and 5: ``clip.mp4`` (the edited biped, the capture as a ghost) and
    ``compare.mp4`` (the source overlay beside it: from the same drawn frames when
    they match; a lab file's captured motion beside it); their reports (None where
    not drawn)."""
    from ..formats.video import probe_video
    from ..render.clip import output_times, render_motion
    from ..render.compare import render_motion_pair, render_side_by_side, render_with_comparison

    render = options.render.facing(captured)
    if meta is not None and options.source_size:
        w, h = clip_size(meta)
        render = replace(render, width=w, height=h)
    overlay = out / "track" / "overlay.mp4"
    same = options.compare and meta is not None
    if same and _same_frames(edited, captured, render, probe_video(overlay)):
        return with_progress(
            progress,
            "render",
            captured.n_frames,
            render_with_comparison,
            edited,
            out / "clip.mp4",
            overlay,
            out / "compare.mp4",
            options=render,
            ghost=captured,
        )
    clip = with_progress(
        progress,
        "render",
        len(output_times(edited, render.fps)),
        render_motion,
        edited,
        out / "clip.mp4",
        options=render,
        ghost=captured,
    )
    if not options.compare:
        return clip, None
    if meta is None:  # no source video: the captured motion | the corrected
        compare = with_progress(
            progress,
            "compare",
            captured.n_frames,
            render_motion_pair,
            captured,
            edited,
            out / "compare.mp4",
            right_time_s=source_times(edited, captured),
            options=render,
        )
    else:
        compare = with_progress(
            progress,
            "compare",
            captured.n_frames,
            render_side_by_side,
            overlay,
            edited,
            out / "compare.mp4",
            time_s=source_times(edited, captured),
            options=render,
            ghost=captured,
            ghost_time_s=captured.time_s,
        )
    return clip, compare
