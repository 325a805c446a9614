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


def build_parser(*, command: str | None = None) -> argparse.ArgumentParser:
    """The ``rotosynth`` parser. With ``command``, only that command's arguments are
    added (the others are listed by name and help, as ``rotosynth --help`` shows them):
    what :func:`main` needs to parse one command line, at a fraction of the cost."""
    parser = _Parser(
        prog="rotosynth",
        description="Marker video to editable planar biped "
        "animation (track, identify, edit, synthesise, render).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    target = sub if command is None else _OneCommand(sub, command)
    for add in COMMANDS:
        add(target)
    for name, sp in sub.choices.items():
        sp._sub = name
    return parser


class _OneCommand:
    """The subparsers of :func:`build_parser` while it builds one command: every other
    command is added by its name and help alone, its arguments dropped (it is not the
    one being parsed)."""

    def __init__(self, sub, command: str) -> None:
        self._sub, self._command = sub, command

    def add_parser(self, name: str, **kwargs):
        if name == self._command:
            return self._sub.add_parser(name, **kwargs)
        self._sub.add_parser(name, add_help=False, **kwargs)
        return _Dropped()


class _Dropped:
    """Takes the arguments of a command that is not parsed, and drops them."""

    def __getattr__(self, _name: str):
        return lambda *_args, **_kwargs: self


def _command_word(argv: list[str]) -> str:
    """The command named on the line (its first word that is not an option), or ``""``."""
    return next((word for word in argv if not word.startswith("-")), "")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(command=_command_word(argv)).parse_args(argv)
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
