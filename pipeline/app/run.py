"""``rotosynth run``: track → identify → edit → render, every stage's outputs in one folder."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import BadInput
from ..exchange.lab_motion import LabOptions
from ..exchange.labread import LAB_SUFFIXES
from ..formats.atomic import write_text_atomic
from ..formats.calibration_io import Lens
from ..render.clip import RenderOptions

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
    ``edit`` holds the edits (a ``synth.edit.editing.EditOptions``; default: 2 cm swing
    clearance); ``edit_bounds``: its ``Δu`` bounds from the identified model
    (``"model"``, as ``edit --model``) or from the capture (``"capture"``). ``synth``: a gait task (a ``synth.gait.resynth.SynthOptions``) synthesised on
    the identified model into ``synth.csv`` (None: none). ``compare``: also write ``compare.mp4``. ``source_size``: draw
    ``clip.mp4`` at the source video's size (at most :data:`MAX_CLIP_SIDE_PX` on its
    longer side), pixel for pixel with the footage, instead of ``render``'s size (which
    lab-file inputs always use).
    """

    height_m: float | None = None
    px_per_m: float | None = None
    lens: Lens | None = None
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


def _no_progress(desc: str, total: int):
    return (lambda k: None), (lambda: None)


def with_progress(progress: Progress, desc: str, total: int, stage, *args, **kwargs):
    """``stage(*args, progress=..., **kwargs)`` under ``progress(desc, total)``'s bar."""
    update, close = progress(desc, total)
    try:
        return stage(*args, progress=update, **kwargs)
    finally:
        close()


def _check_inputs(video, out: Path, options: RunOptions) -> dict | None:
    """Refuse an unusable input or a folder holding results before anything is written;
    the video's :func:`probe_video` metadata (None for a lab file)."""
    from ..formats.video import probe_video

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
    if lab and not Path(video).is_file():
        raise BadInput(f"{video}: no such file")
    return None if lab else probe_video(video)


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
    from . import run_stages as stages

    progress = progress or _no_progress
    out = Path(out_dir)
    meta = _check_inputs(video, out, options)  # the input is looked at before anything is written
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}

    def timed(name: str, stage, *args, **kwargs):
        t = time.perf_counter()
        value = stage(*args, **kwargs)
        timings[f"{name}_s"] = time.perf_counter() - t
        return value

    t_run = time.perf_counter()
    # 1. markers, angles and phases: tracked from the video, or imported from a lab file
    stage = "import" if meta is None else "track"
    captured, capture_report = timed(stage, stages.capture, video, out, meta, options, progress)
    # 2. per-DOF reduced models
    est, model, identify_summary = timed("identify", stages.identify, video, captured, out, stage)
    # 3. the edits (default: 2 cm swing clearance), Δu bounded by the model or the capture
    model_for_edit = model if options.edit_bounds == "model" else None
    edited, edit_report = timed(
        "edit", stages.edit, video, captured, out, options, model=model_for_edit
    )
    # 3b. a new gait task on the identified model (--task-* options)
    synth_info = None
    if options.synth is not None:
        synth_info = timed("synth", stages.synth, video, captured, model, out, options)
    # 4. the corrected biped with the captured motion as a ghost, and 5. the source
    # overlay | that render, frame for frame
    clip_info, compare_info = timed(
        "render", stages.render, captured, edited.motion, out, meta, options, progress
    )
    timings["total_s"] = time.perf_counter() - t_run

    report = _run_report(
        video,
        stage,
        est=est,
        stages={
            stage: capture_report,
            "identify": identify_summary,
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
        "edit": stages.edit_model_record(edit_report["bounds"], model_for_edit is not None),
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
