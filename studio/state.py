"""The studio's state: what is shown and which edit is asked for, as frozen values.

Every change, a slider's or a ``--set`` option's, goes through :func:`apply` with a
``"key=value"`` text; the settings are validated exactly as the command of the task
shown (``task``: ``rotosynth edit``, ``synth`` or ``stairs``) validates its options (the
same argument types, then the same checks of :mod:`pipeline.edge.edit` /
:mod:`pipeline.edge.tasks`), so a value the command refuses is refused here with the
command's own message.
"""

from __future__ import annotations

import argparse
import shlex
from dataclasses import asdict, dataclass, field, fields, replace

from pipeline.core.errors import BadInput
from pipeline.edge.edit import edit_options_of, positive_number
from pipeline.edge.values import steps, whole_number


def _optional(convert):
    def parse(text: str):
        return None if text.strip().lower() in ("", "none", "off") else convert(text)

    return parse


def _flag(text: str) -> bool:
    value = text.strip().lower()
    if value in ("1", "true", "yes", "on"):
        return True
    if value in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def _text(value) -> str:
    """A setting as the command line spells it."""
    return f"{value:g}" if isinstance(value, float) else str(value)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value: {text!r}") from None


#: Edit settings: ``key -> (rotosynth edit's option, its argument type)``. The keys are
#: the attribute names ``rotosynth edit``'s parser gives its options.
EDIT_KEYS = {
    "clearance": ("--clearance", _optional(_number)),
    "step_length_scale": ("--step-length-scale", positive_number),
    "rate_scale": ("--rate-scale", positive_number),
    "du_max": ("--du-max", _optional(positive_number)),
    "du_rate_max": ("--du-rate-max", _optional(positive_number)),
    "height_m": ("--height-m", _optional(positive_number)),
    "plant_feet": ("--plant-feet", _flag),
    "strict": ("--strict", _flag),
    "model": ("--model", _optional(str)),
    "model_fraction": ("--model-fraction", _optional(positive_number)),
}

#: What is solved: the edit (``rotosynth edit``) or a synthesis task on the model.
TASKS = ("edit", "synth", "stairs")


def _task(text: str) -> str:
    if text.strip().lower() not in TASKS:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(TASKS)}, got {text!r}")
    return text.strip().lower()


#: The synthesis tasks' settings: ``key -> (their command's option, its argument type)``.
#: ``synth`` takes ``step_length_scale`` and ``rate_scale`` of :data:`EDIT_KEYS` and
#: ``steps``; ``stairs`` its staircase (``stair_steps`` is its ``--steps``) and, from
#: :data:`EDIT_KEYS`, ``height_m`` (the figure's height; default ``stairs``' own, 1.75 m)
#: and ``model``.
TASK_KEYS = {
    "task": ("task", _task),
    "steps": ("--steps", _optional(steps)),
    "rise_m": ("--rise", positive_number),
    "going_m": ("--going", positive_number),
    "stair_steps": ("--steps", whole_number),
    "down": ("--down", _flag),
    "landing_after": ("--landing-after", _optional(whole_number)),
}

#: What is shown: ``key -> argument type``.
VIEW_KEYS = {
    "frame": int,
    "ghost": _flag,
    "hud": _flag,
    "loop": _flag,
    "playing": _flag,
    "speed": positive_number,
}


@dataclass(frozen=True)
class Settings:
    """The edit asked for, in ``rotosynth edit``'s terms (None / 1.0: as captured).

    ``clearance`` m, ``du_max`` rad/s², ``du_rate_max`` rad/s³, ``height_m`` m (a
    retarget); the scales are factors; ``model``: a ``model.json`` whose identified
    controls bound ``Δu`` (``model_fraction`` of their range; a run folder's own model
    when its edit was so bounded).
    """

    clearance: float | None = None
    step_length_scale: float = 1.0
    rate_scale: float = 1.0
    du_max: float | None = None
    du_rate_max: float | None = None
    height_m: float | None = None
    plant_feet: bool = False
    strict: bool = False
    model: str | None = None
    model_fraction: float | None = None
    #: the synthesis tasks (:data:`TASK_KEYS`); a staircase of a dwelling's proportions
    task: str = "edit"
    steps: int | None = None
    rise_m: float = 0.17
    going_m: float = 0.28
    stair_steps: int = 4
    down: bool = False
    landing_after: int | None = None

    def namespace(self) -> argparse.Namespace:
        """As ``rotosynth edit``'s parsed arguments (no ``--segment-lengths``)."""
        return argparse.Namespace(**asdict(self), segment_lengths=None)

    def synth_options(self):
        """``synth``'s task (``SynthOptions``), checked as the command checks it."""
        from pipeline.edge.tasks import synth_options_for

        return synth_options_for(
            step_length_scale=self.step_length_scale, rate_scale=self.rate_scale, steps=self.steps
        )

    def stairs_spec(self):
        """``stairs``' staircase (``StairSpec``), checked as the command checks it."""
        from pipeline.edge.tasks import stairs_spec_of

        return stairs_spec_of(
            rise_m=self.rise_m,
            going_m=self.going_m,
            steps=self.stair_steps,
            down=self.down,
            landing_after=self.landing_after,
        )

    def edit_arguments(self) -> list[str]:
        """The ``rotosynth edit`` options that ask for this edit."""
        out = []
        for f in (f for f in fields(self) if f.name in EDIT_KEYS):
            value, flag = getattr(self, f.name), EDIT_KEYS[f.name][0]
            if isinstance(value, bool):
                out += [flag] if value else []
            elif value is not None and value != f.default:
                out += [flag, _text(value)]
        return out

    def assignments(self) -> list[str]:
        """``key=value`` texts that set this edit from the defaults."""
        out = []
        for f in fields(self):
            value = getattr(self, f.name)
            if value != f.default:
                text = str(value).lower() if isinstance(value, bool) else _text(value)
                out.append(f"{f.name}={text}")
        return out


@dataclass(frozen=True)
class StudioState:
    """One moment of the studio: the source, the frame shown, the view and the edit.

    ``frame`` counts the captured motion's (the source video's) frames, ``0 ..
    n_frames - 1``; ``speed`` is the playback rate (1: real time).
    """

    source: str
    n_frames: int
    frame: int = 0
    settings: Settings = field(default_factory=Settings)
    ghost: bool = True
    hud: bool = True
    loop: bool = True
    playing: bool = False
    speed: float = 1.0

    def __post_init__(self) -> None:
        if self.n_frames < 1:
            raise ValueError("a studio source needs at least one frame")


def _split(assignment: str) -> tuple[str, str]:
    key, sep, value = assignment.partition("=")
    key = key.strip().replace("-", "_")
    if not sep or not key:
        raise BadInput(f"--set takes KEY=VALUE, got {assignment!r}")
    return key, value.strip()


def check(settings: Settings) -> None:
    """Refuse ``settings`` as the command of its task refuses its options (BadInput)."""
    if settings.task == "synth":
        settings.synth_options()
    elif settings.task == "stairs":
        settings.stairs_spec()
    else:
        edit_options_of(settings.namespace())


def apply(state: StudioState, assignment: str) -> StudioState:
    """``state`` with one ``"key=value"`` applied (a slider's change or a ``--set``).

    Keys: the edit settings of :data:`EDIT_KEYS` (``clearance=0.03``,
    ``rate_scale=1.1``, ``du_max=none``, ``plant_feet=true``, …), the tasks' of
    :data:`TASK_KEYS` (``task=synth``, ``steps=6``, ``task=stairs``, ``rise_m=0.17``, …)
    and the view's of :data:`VIEW_KEYS` (``frame=120``, ``ghost=false``, ``speed=0.5``, …).

    Raises
    ------
    BadInput
        An unknown key, or a value ``rotosynth edit`` (or the view) refuses: its one line.
    """
    key, text = _split(assignment)
    if key in EDIT_KEYS or key in TASK_KEYS:
        flag, convert = (EDIT_KEYS | TASK_KEYS)[key]
        try:
            value = convert(text)
        except argparse.ArgumentTypeError as exc:
            raise BadInput(f"argument {flag}: {exc}") from None
        settings = replace(state.settings, **{key: value})
        check(settings)  # the command's own checks (BadInput)
        return replace(state, settings=settings)
    if key in VIEW_KEYS:
        try:
            value = VIEW_KEYS[key](text)
        except (argparse.ArgumentTypeError, ValueError) as exc:
            raise BadInput(f"{key}: {exc}") from None
        if key == "frame" and not 0 <= value < state.n_frames:
            raise BadInput(f"frame must be 0 to {state.n_frames - 1}, got {value}")
        return replace(state, **{key: value})
    known = ", ".join([*EDIT_KEYS, *TASK_KEYS, *VIEW_KEYS])
    raise BadInput(f"--set {key}: unknown setting (one of {known})")


def apply_all(state: StudioState, assignments) -> StudioState:
    """``state`` with every ``"key=value"`` of ``assignments`` applied in turn."""
    for assignment in assignments:
        state = apply(state, assignment)
    return state


def command_line(
    state: StudioState, *, motion_path: str | None = None, model_path: str | None = None
) -> str:
    """The ``rotosynth studio`` command that reproduces ``state``, and after ``;`` the
    command of its task: ``rotosynth edit`` when the captured motion is a file,
    ``motion_path``; ``synth`` / ``stairs`` on the model (``model_path``: the source's,
    when ``settings.model`` is not given)."""
    parts = ["rotosynth", "studio", state.source]
    for item in state.settings.assignments():
        parts += ["--set", item]
    if state.frame:
        parts += ["--frame", str(state.frame)]
    line = shlex.join(parts)
    if state.settings.task != "edit":
        from .tasks import task_command

        task = task_command(state.settings, motion_path=motion_path, model_path=model_path)
        return line + (" ; " + shlex.join(task) if task else "")
    if motion_path is not None:
        edit = ["rotosynth", "edit", motion_path, *state.settings.edit_arguments()]
        line += " ; " + shlex.join([*edit, "-o", "edited.csv"])
    return line
