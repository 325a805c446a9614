"""The ``rotosynth`` command line: parse and validate at the edge, then call the stages."""

from __future__ import annotations

import argparse
import os
import sys

from ..core.errors import BadInput
from .commands.arguments import CONTROL_NAMES, DERIVATIVE_METHODS, EXPORT_NAMES
from .commands.parsers import COMMANDS

__all__ = ["CONTROL_NAMES", "DERIVATIVE_METHODS", "EXPORT_NAMES", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line with exit status 2."""

    def error(self, message: str):
        sys.stderr.write(
            f"rotosynth: error: {message} (see `rotosynth {self._sub} --help`)\n"
            if getattr(self, "_sub", "")
            else f"rotosynth: error: {message}\n"
        )
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rotosynth",
        description="Marker video to editable planar biped "
        "animation (track, identify, edit, synthesise, render).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in COMMANDS:
        add(sub)
    for name, sp in sub.choices.items():
        sp._sub = name
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BadInput as exc:
        sys.stderr.write(f"rotosynth {args.command}: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("rotosynth: interrupted\n")
        return 130
    except Exception as exc:  # an internal error: one line unless debugging
        if os.environ.get("ROTOSYNTH_DEBUG"):
            raise
        sys.stderr.write(f"rotosynth {args.command}: internal error: {type(exc).__name__}: {exc}\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
