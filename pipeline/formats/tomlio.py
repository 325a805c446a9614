"""TOML and JSON documents read once at the edge, with one-line errors."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from ..core.errors import BadInput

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


def _not_json(token: str):
    """``NaN``, ``Infinity``, ``-Infinity``: Python's JSON reads them, JSON has none."""
    raise ValueError(f"{token} is not a JSON number")


def read_json(path: str | os.PathLike, *, what: str, finite: bool = False) -> dict:
    """The document of the JSON file at ``path``; ``BadInput`` naming ``what`` it is.
    ``finite``: ``NaN`` and ``Infinity`` refused too (a document whose values are
    written on into outputs, as a motion's sidecar)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
        return json.loads(text, parse_constant=_not_json) if finite else json.loads(text)
    except FileNotFoundError:
        raise BadInput(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise BadInput(f"{path}: malformed JSON {what} ({exc})") from None


def read_document(path: str | os.PathLike, *, what: str) -> dict:
    """A ``.toml`` file by :func:`read_toml`, any other by :func:`read_json`; the
    document must be a table (``BadInput`` otherwise)."""
    read = read_toml if str(path).lower().endswith(".toml") else read_json
    doc = read(path, what=what)
    if not isinstance(doc, dict):
        raise BadInput(f"{path}: a {what} file holds a table (object), got {type(doc).__name__}")
    return doc
