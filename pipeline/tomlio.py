"""TOML files read once at the CLI edge, with one-line errors."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .errors import BadInput

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def read_toml(path: str | os.PathLike, *, what: str) -> dict:
    """The document of the TOML file at ``path``; ``BadInput`` naming ``what`` it is."""
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BadInput(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise BadInput(f"{path}: malformed TOML {what} ({exc})") from None
