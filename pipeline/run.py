"""``rotosynth run``: track → identify → edit → render, every stage's outputs in one folder."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .atomic import write_text_atomic
from .errors import BadInput
from .exchange.lab_motion import LabOptions
from .render.clip import RenderOptions

#: Lab files ``run`` imports instead of tracking a video.
LAB_SUFFIXES = (".trc", ".c3d", ".bvh")

#: What a finished run leaves in its folder (``track/`` or, for a lab file, ``import/``
#: holds the capture stage's files).
RUN_OUTPUTS = (
    "track",
    "import",
    "model.json",
    "edited.csv",
    "edited.json",
    "edited_report.json",
    "edited.png",
    "synth.csv",
    "synth.json",
    "synth_report.json",
    "synth.png",
    "clip.mp4",
    "compare.mp4",
    "run_report.json",
)

Progress = Callable[[str, int], tuple[Callable[[int], None], Callable[[], None]]]


@dataclass(frozen=True)
class RunOptions:
    """How ``rotosynth run`` processes one video.

    Scale of a video: ``px_per_m`` (from a calibration, with its ``lens``) or the
    subject's ``height_m``. ``marker_map``: the mapping TOML of a lab file's markers,
    ``lab`` how a lab file is read (:class:`.exchange.lab_motion.LabOptions`).
    ``edit`` holds the edits (a ``synth.editing.EditOptions``; default: 2 cm swing
    clearance); ``edit_bounds``: its ``Δu`` bounds from the identified model
    (``"model"``, as ``edit --model``) or from the capture (``"capture"``). ``synth``: a gait task (a ``synth.resynth.SynthOptions``) synthesised on
    the identified model into ``synth.csv`` (None: none). ``compare``: also write ``compare.mp4``. ``source_size``: draw
    ``clip.mp4`` at the source video's size (at most :data:`MAX_CLIP_SIDE_PX` on its
    longer side), pixel for pixel with the footage, instead of ``render``'s size (which
    lab-file inputs always use).
    """

    height_m: float | None = None
    px_per_m: float | None = None
    lens: dict | None = None
    marker_map: str | None = None
    lab: LabOptions = field(default_factory=LabOptions)
    track_config: object | None = None
    edit: object | None = None
    edit_bounds: str = "model"
    synth: object | None = None
    render: RenderOptions = field(default_factory=lambda: RenderOptions(hud=True))
    compare: bool = True
    overwrite: bool = False
    source_size: bool = True


#: the longest side of a clip drawn at its source's size
MAX_CLIP_SIDE_PX = 1920


def clip_size(source: dict) -> tuple[int, int]:
    """Even width and height of a clip at ``source``'s size (a :func:`probe_video` result),
    scaled down to :data:`MAX_CLIP_SIDE_PX` on its longer side."""
    w, h = int(source["width"]), int(source["height"])
    k = min(1.0, MAX_CLIP_SIDE_PX / max(w, h))
    return max(16, int(w * k) // 2 * 2), max(16, int(h * k) // 2 * 2)


def existing_outputs(out_dir: str | os.PathLike) -> list[str]:
    """The names of :data:`RUN_OUTPUTS` already present in ``out_dir``."""
    out = Path(out_dir)
    return [name for name in RUN_OUTPUTS if (out / name).exists()]


def write_edit(motion, result, out: Path) -> dict:
    """The edited motion (``out`` + sidecar), ``<out>_report.json`` and ``<out>.png``.

    All or nothing; returns the report.
    """
    from synth.edit_report import edit_report, plot_edit

    from .motion_io import write_motion_outputs

    report = edit_report(motion, result)
    write_motion_outputs(
        out, result.motion, report=report, plot=lambda png: plot_edit(motion, result, png)
    )
    return report


def _no_progress(desc: str, total: int):
    return (lambda k: None), (lambda: None)


def with_progress(progress: Progress, desc: str, total: int, stage, *args, **kwargs):
    """``stage(*args, progress=..., **kwargs)`` under ``progress(desc, total)``'s bar."""
    update, close = progress(desc, total)
    try:
        return stage(*args, progress=update, **kwargs)
    finally:
        close()


def _identify_summary(doc: dict, est) -> dict:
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


def source_times(edited, captured) -> np.ndarray:
    """For each captured frame, the time of the edited motion that shows it.

    A re-timed edit plays ``rate_scale`` times faster: source time ``t`` is shown at
    ``t0 + (t − t0) / rate_scale``.
    """
    rate = float(edited.source.get("edited", {}).get("rate_scale", 1.0) or 1.0)
    t0 = captured.time_s[0]
    return t0 + (captured.time_s - t0) / rate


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


def run_pipeline(
    video: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    options: RunOptions,
    progress: Progress | None = None,
) -> dict:
    """Track ``video``, identify its reduced models, edit it and render it into ``out_dir``.

    Returns the run report (also written as ``run_report.json``, last, so a folder
    holding it holds a finished run).

    Raises
    ------
    BadInput
        When the video is unusable, ``out_dir`` already holds results (unless
        ``options.overwrite``), or an edit cannot be met.
    """
    from .video import probe_video

    progress = progress or _no_progress
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BadInput(f"{out}: exists and is not a folder")
    present = existing_outputs(out)
    if present and not options.overwrite:
        raise BadInput(
            f"{out}: already holds results ({', '.join(present[:3])}); pass --overwrite "
            "to replace them"
        )
    lab = Path(video).suffix.lower() in LAB_SUFFIXES
    if not lab and options.height_m is None and options.px_per_m is None:
        raise BadInput("give the subject's height (--height-m H) or --calibration FILE")
    # the input is looked at before anything is written
    if lab and not Path(video).is_file():
        raise BadInput(f"{video}: no such file")
    meta = None if lab else probe_video(video)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    t_run = time.perf_counter()

    # 1. markers, angles and phases: tracked from the video, or imported from a lab file
    t = time.perf_counter()
    stage, captured, capture_report = _capture(video, out, meta, options, progress)
    timings[f"{stage}_s"] = time.perf_counter() - t

    # 2. per-DOF reduced models
    t = time.perf_counter()
    est, model_doc = _identify(video, captured, out, stage)
    timings["identify_s"] = time.perf_counter() - t

    # 3. the edits (default: 2 cm swing clearance)
    t = time.perf_counter()
    model_for_edit = model_doc if options.edit_bounds == "model" else None
    edited, edit_report = _edit(video, captured, out, options, model=model_for_edit)
    timings["edit_s"] = time.perf_counter() - t

    # 3b. a new gait task on the identified model (--task-* options)
    synth_info = None
    if options.synth is not None:
        t = time.perf_counter()
        synth_info = _synth(video, captured, model_doc, out, options)
        timings["synth_s"] = time.perf_counter() - t

    # 4. the corrected biped with the captured motion as a ghost, and 5. the source
    # overlay | that render, frame for frame
    t = time.perf_counter()
    clip_info, compare_info = _render(captured, edited.motion, out, meta, options, progress)
    timings["render_s"] = time.perf_counter() - t
    timings["total_s"] = time.perf_counter() - t_run

    report = _run_report(
        video,
        stage,
        est=est,
        stages={
            stage: capture_report,
            "identify": _identify_summary(model_doc, est),
            "edit": {
                k: edit_report[k] for k in ("edits", "bounds", "clip", "not_reached", "timings_s")
            },
            **({"synth": synth_info} if synth_info is not None else {}),
            "render": clip_info,
            "compare": compare_info,
        },
        timings=timings,
    )
    # which model drove which stage
    report["models"] = {
        "identify": "model.json (written)",
        # the edit's Δu bounds: the model's where it identifies a DOF's swing
        "edit": _edit_model_record(edit_report["bounds"], model_for_edit is not None),
        "synth": "model.json" if synth_info is not None else None,
    }
    write_text_atomic(out / "run_report.json", json.dumps(report, indent=2, default=dict) + "\n")
    return report


def _run_report(video, stage: str, *, est, stages: dict, timings: dict) -> dict:
    """``run_report.json``: the input, every output file, each stage's report, timings."""
    outputs = {
        "markers": f"{stage}/markers.csv",
        "markers_trc": f"{stage}/markers.trc",
        "motion": f"{stage}/motion.csv",
        f"{stage}_report": f"{stage}/{stage}_report.json",
        "model": "model.json",
        "model_plots": [f"model_{dof}.png" for dof in est.models_],
        "edited": "edited.csv",
        "edit_report": "edited_report.json",
        "edit_plot": "edited.png",
        "clip": "clip.mp4",
    }
    if stage == "track":
        outputs["overlay"] = "track/overlay.mp4"
    if stages["compare"] is not None:
        outputs["compare"] = "compare.mp4"
    if "synth" in stages:
        outputs.update(synth="synth.csv", synth_report="synth_report.json", synth_plot="synth.png")
    return {"input": str(video), "outputs": outputs, "stages": stages, "timings_s": timings}


def _capture(video, out: Path, meta, options: RunOptions, progress):
    """Stage 1: ``(stage name, the captured motion, the stage's report)``; the stage's
    files in ``out / stage``."""
    if meta is None:  # a lab file: imported, and read back from the files written
        from .exchange.importing import import_markers
        from .motion_io import read_motion

        report = import_markers(
            video, out / "import", map_path=options.marker_map, options=options.lab
        )
        return "import", read_motion(out / "import" / "motion.csv"), report
    from .track import track, write_track
    from .video import expected_frames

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
    return "track", tracked.motion, report


def _identify(video, captured, out: Path, stage: str):
    """Stage 2: the fitted identifier and the ``model.json`` it wrote."""
    from identify import ReducedModelIdentifier, write_model

    try:
        est = ReducedModelIdentifier().fit(captured)
    except ValueError as exc:
        raise BadInput(f"{video}: identification failed: {exc}") from None
    doc = write_model(est, out / "model.json", source={"motion": str(out / stage / "motion.csv")})
    return est, doc


def _edit(video, captured, out: Path, options: RunOptions, *, model: dict | None):
    """Stage 3: the edit's result and report (``edited.csv`` and its files); ``model``:
    the identified ``model.json`` document that bounds ``Δu`` (None: the capture)."""
    from synth.displacement import EditInfeasible
    from synth.edit_bounds import ModelUnusable
    from synth.editing import EditOptions, edit_motion

    edit_options = options.edit if options.edit is not None else EditOptions(clearance_m=0.02)
    try:
        edited = edit_motion(captured, edit_options, model=model)
    except (EditInfeasible, ModelUnusable) as exc:
        raise BadInput(f"{video}: edit: {exc}") from None
    return edited, write_edit(captured, edited, out / "edited.csv")


def _edit_model_record(bounds: dict, with_model: bool) -> dict | None:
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


def _synth(video, captured, model_doc: dict, out: Path, options: RunOptions) -> dict:
    """Stage 3b: the task of ``options.synth`` on the identified model (``synth.csv`` and
    its files); returns the figures of its report."""
    from synth.resynth import SynthInfeasible, synthesise_gait
    from synth.synth_report import plot_synth, synth_report

    from .motion_io import write_motion_outputs

    try:
        result = synthesise_gait(captured, model_doc, options.synth)
    except SynthInfeasible as exc:
        raise BadInput(f"{video}: synth: {exc}") from None
    report = synth_report(result)
    report["model"] = "model.json"
    write_motion_outputs(
        out / "synth.csv", result.motion, report=report, plot=lambda png: plot_synth(result, png)
    )
    return {k: report[k] for k in ("task", "figures", "models_from", "timings_s")}


def _render(captured, edited, out: Path, meta, options: RunOptions, progress):
    """Stages 4 and 5: ``clip.mp4`` (the edited biped, the capture as a ghost) and
    ``compare.mp4`` (the source overlay beside it: from the same drawn frames when
    they match; a lab file's captured motion beside it); their reports (None where
    not drawn)."""
    from .render.clip import output_times, render_motion
    from .render.compare import render_motion_pair, render_side_by_side, render_with_comparison
    from .video import probe_video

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
