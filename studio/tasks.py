"""The studio's synthesis tasks on the identified model: ``task=synth`` (``rotosynth
synth``) and ``task=stairs`` (``rotosynth stairs``), solved, refused, saved and spelled
as those commands do (through :mod:`pipeline.edge.tasks`, which the commands use)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pipeline.core.errors import BadInput
from pipeline.core.motion import Motion

from .state import Settings, _text

#: ``stairs --height-m``'s default: the figure's height when ``height_m`` is not set.
STAIRS_HEIGHT_M = 1.75


@dataclass(frozen=True, eq=False)
class TaskResult:
    """A synthesis task's result as the studio shows and saves it.

    ``task``: ``"synth"`` or ``"stairs"``; ``motion`` its own length and clock;
    ``report`` what the command writes as ``<out>_report.json``; ``result`` the
    ``SynthResult`` (its plot) for ``synth``, None for ``stairs``; ``model`` the
    ``model.json`` solved on (None: a stairs climb on Winter's gravity).
    """

    task: str
    motion: Motion
    report: dict
    result: object | None
    model: str | None

    swings = ()

    def shortfalls(self) -> list[str]:
        """What the window shows under the solve: the task's figures, one line."""
        r = self.report
        if self.task == "stairs":
            nosing = r.get("min_nosing_clearance_m")
            return [
                f"{self.motion.n_frames} frames, {r['duration_s']:.2f} s; toe over the "
                "nosings >= " + ("-" if nosing is None else f"{nosing:.3f} m")
            ]
        f = r["figures"]
        clear = f["swing_clearance_m"]["min"]
        return [
            f"{r['frames_out']} frames; stride target {f['stride_m']['target']:.3f} m; swing "
            "clearance " + ("-" if clear is None else f"{1e3 * clear:.1f} mm")
        ]


def captured_steps(motion: Motion) -> int:
    """The single-support runs (``synth``'s steps) of ``motion``, at least 1."""
    from synth.gait.task import ss_starts

    return max(1, len(ss_starts(motion)))


def task_model(settings: Settings, model_path: str | None) -> str | None:
    """The ``model.json`` a task is solved on: ``settings.model``, else the source's."""
    return settings.model or model_path


def stairs_height_m(settings: Settings) -> float:
    return settings.height_m if settings.height_m is not None else STAIRS_HEIGHT_M


def _synth(motion: Motion, settings: Settings, *, where: str, model: str | None) -> TaskResult:
    from pipeline.edge.tasks import synth_of
    from pipeline.formats.model_io import read_model
    from synth.gait.report import synth_report

    if model is None:
        raise BadInput(
            "task synth needs a model: open a run folder with its model.json, or "
            "--set model=MODEL.json"
        )
    doc = read_model(model)
    result = synth_of(motion, doc, settings.synth_options(), where=f"{where} on {model}")
    report = synth_report(result)
    report["model"] = str(model)
    return TaskResult("synth", result.motion, report, result, model)


def _stairs(settings: Settings, *, model: str | None) -> TaskResult:
    from pipeline.edge.tasks import climb_of, stairs_model_of

    spec = settings.stairs_spec()
    doc, identified = stairs_model_of(model)
    motion, report, _ = climb_of(
        spec, height_m=stairs_height_m(settings), model=doc, identified=identified
    )
    return TaskResult("stairs", motion, report, None, model)


def solve_task(motion: Motion, settings: Settings, *, where: str, model_path: str | None = None):
    """What the command of ``settings.task`` computes: an ``EditResult`` (``edit``) or a
    :class:`TaskResult`; a refusal raises :class:`BadInput` with the command's line.

    ``where``: the captured motion's name in refusals; ``model_path``: the source's
    ``model.json`` (a run folder's), used when ``settings.model`` is not given.
    """
    if settings.task == "synth":
        return _synth(motion, settings, where=where, model=task_model(settings, model_path))
    if settings.task == "stairs":
        return _stairs(settings, model=task_model(settings, model_path))
    from pipeline.edge.edit import edit_of

    return edit_of(motion, settings.namespace(), where=where)


def save_task(result: TaskResult, path: str | Path) -> dict:
    """The task's motion, report and plot, as ``rotosynth synth`` / ``stairs -o`` write
    them; returns the report."""
    from pipeline.edge.tasks import write_climb, write_synth

    if result.task == "synth":
        return write_synth(result.result, Path(path), model=result.model)
    write_climb(result.motion, result.report, Path(path))
    return result.report


def task_command(
    settings: Settings, *, motion_path: str | None, model_path: str | None
) -> list[str] | None:
    """The ``rotosynth synth`` / ``stairs`` command of ``settings``' task (None: a synth
    without a captured motion file or a model to name)."""
    model = task_model(settings, model_path)
    if settings.task == "stairs":
        out = ["rotosynth", "stairs", "--rise", _text(settings.rise_m)]
        out += ["--going", _text(settings.going_m), "--steps", str(settings.stair_steps)]
        out += ["--down"] if settings.down else []
        if settings.landing_after is not None:
            out += ["--landing-after", str(settings.landing_after)]
        if settings.height_m is not None:
            out += ["--height-m", _text(settings.height_m)]
        return [*out, *(["--model", model] if model else []), "-o", "stairs.csv"]
    if motion_path is None or model is None:
        return None
    out = ["rotosynth", "synth", motion_path, "--model", model]
    for flag, value, default in (
        ("--step-length-scale", settings.step_length_scale, 1.0),
        ("--rate-scale", settings.rate_scale, 1.0),
        ("--steps", settings.steps, None),
    ):
        if value != default:
            out += [flag, _text(value)]
    return [*out, "-o", "synth.csv"]
