"""The argument types and option groups the ``rotosynth`` parser shares between its
commands; validation at the edge (a bad value: argparse's one-line usage error, exit 2)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ...edge.values import SYNTH_CLEARANCE_M, clearance, positive_number, steps


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if w < 64 or h < 64 or w > 7680 or h > 4320 or w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"size must be even, 64x64 to 7680x4320, got {text!r}")
    return w, h


#: ``identify.derivatives.METHODS``' names, spelled out so that building the parser imports
#: no PySINDy (``tests/test_cli.py`` holds them equal).
DERIVATIVE_METHODS = ("finite_difference", "kalman", "savgol", "spline", "trend_filtered")
#: ``exchange.EXPORT_FORMATS``' names, likewise.
EXPORT_NAMES = ("bvh", "c3d", "mot", "trc")


def mp4(text: str) -> Path:
    if not text.lower().endswith(".mp4"):
        raise argparse.ArgumentTypeError(f"output must be an .mp4 file, got {text!r}")
    return Path(text)


def options(text: str) -> dict[str, float]:
    out = {}
    for item in filter(None, (x.strip() for x in text.split(","))):
        key, _, value = item.partition("=")
        try:
            out[key.strip()] = float(value)  # "" (no "=") is not a number either
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"options must look like key=1.5,other=2, got {text!r}"
            ) from None
    return out


def edit_arguments(p, *, clearance: float | None) -> None:
    p.add_argument("--clearance", type=float, default=clearance, help="swing toe/heel clearance, m")
    p.add_argument("--step-length-scale", type=positive_number, default=1.0)
    p.add_argument("--rate-scale", type=positive_number, default=1.0, help=">1 plays faster")
    p.add_argument("--du-max", type=positive_number, default=None, help="bound on |Δu|, rad/s²")
    p.add_argument(
        "--du-rate-max", type=positive_number, default=None, help="bound on |Δu̇|, rad/s³"
    )
    p.add_argument(
        "--model-fraction",
        type=positive_number,
        default=None,
        help="with a model: |Δu|, |Δu̇| of each DOF within this share of the range of its "
        "identified swing control and of that control's rate (0.5)",
    )
    p.add_argument(
        "--plant-feet", action="store_true", help="hold stance feet still (stance-leg IK)"
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) when a swing cannot reach the clearance within the bounds "
        "(default: lift it as far as they allow, write the clip, warn)",
    )


#: ``synth.control.learner.CONTROLS``, spelled out so that building the parser imports no stage.
CONTROL_NAMES = ("bang-bang", "bang-pause-bang", "bang-slope-bang", "extremal", "auto")


def task_arguments(p, *, prefix: str = "") -> None:
    """``synth``'s task (``run`` spells them ``--task-...``)."""
    p.add_argument(
        f"--{prefix}step-length-scale", type=positive_number, default=1.0, help="stride x S (1)"
    )
    p.add_argument(
        f"--{prefix}rate-scale", type=positive_number, default=1.0, help="cadence x R (1)"
    )
    p.add_argument(
        f"--{prefix}steps", type=steps, default=None, help="steps (default: as captured)"
    )
    p.add_argument(
        "--control",
        choices=CONTROL_NAMES,
        default="bang-slope-bang",
        help="the learner's test controls (default bang-slope-bang)",
    )
    p.add_argument(
        f"--{prefix}clearance",
        type=clearance,
        default=SYNTH_CLEARANCE_M,
        help="swing soles lifted to this clearance, m, as the clearance edit lifts them, "
        f"within its Δu bounds ({SYNTH_CLEARANCE_M:g}; 0: only a sole below the ground)",
    )
    p.add_argument(
        "--envelope-margin",
        type=float,
        default=0.5,
        help="controls bounded by each DOF's and phase's envelope widened by this share "
        "of its range on each side (0.5)",
    )


def straight_part_argument(p) -> None:
    p.add_argument(
        "--straight-part",
        action="store_true",
        help="lab-file input that turns: keep its longest straight part (default: refuse it)",
    )


def run_arguments(p) -> None:
    """Options shared by ``run`` and ``batch``: scale, tracking, edits, rendering."""
    p.add_argument("-o", "--output", required=True, help="output folder")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--height-m", type=positive_number, default=None, help="subject's height, m")
    group.add_argument("--calibration", default=None, help="JSON with px_per_m")
    p.add_argument("--config", default=None, help="tracking TOML: marker colours, filter, gaps")
    p.add_argument("--map", default=None, help="lab-file input: MAP.toml of its markers")
    straight_part_argument(p)
    edit_arguments(p, clearance=0.02)
    p.add_argument(
        "--edit-bounds",
        choices=("model", "capture"),
        default="model",
        help="the edit's Δu bounds from the model the run identifies (default) or from "
        "the capture's own |q̈|, |q⃛|",
    )
    task_arguments(p, prefix="task-")
    p.add_argument(
        "--size",
        type=size,
        default=None,
        help="clip WxH (default: the source video's, up to 1920 wide; 1280x720 for lab files)",
    )
    p.add_argument("--no-hud", action="store_true", help="no time/phase/clearance overlay")
    p.add_argument("--no-compare", action="store_true", help="skip compare.mp4")
