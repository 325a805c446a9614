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
