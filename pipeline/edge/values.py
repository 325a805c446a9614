"""Values typed by the user, checked where they are read (the parser's argument types,
the studio's settings): a bad one is argparse's one-line usage error."""

from __future__ import annotations

import argparse
import math


def positive_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return value


def steps(text: str) -> int:
    """A gait's number of steps (``synth --steps``): a whole number, 1 to 200."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 200:
        raise argparse.ArgumentTypeError(f"steps must be 1 to 200, got {value}")
    return value


def whole_number(text: str) -> int:
    """An ``int`` as argparse's ``type=int`` reads it (its message, as ``stairs --steps``)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None


#: ``synth.gait.task.CLEARANCE_M``: the clearance edit's default (``run --clearance``),
#: spelled out likewise (``tests/test_synth_gait.py`` holds them equal).
SYNTH_CLEARANCE_M = 0.02


def clearance(text: str) -> float:
    """A swing sole's lift (``synth --clearance``), m: at least 0, under 0.5."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 <= value < 0.5:
        raise argparse.ArgumentTypeError(
            f"clearance must be at least 0 and under 0.5 m, got {text!r}"
        )
    return value
