"""The marker map of a lab file (``import --map``): which source labels make each biped
marker, and the lab's up axis; read at the command's edge, before the lab reader loads."""

from __future__ import annotations

import os

from ..core.errors import BadInput
from ..core.skeleton import MARKERS
from ..formats.tomlio import read_toml

#: a lab's axes by name
AXES = {"x": 0, "y": 1, "z": 2}


def read_marker_map(path: str | os.PathLike) -> tuple[dict[str, tuple[str, ...]], str | None]:
    """``(biped marker -> source labels, up axis or None)`` from a mapping TOML."""
    doc = read_toml(path, what="map")
    table = doc.get("markers")
    if not isinstance(table, dict):
        raise BadInput(f"{path}: needs a [markers] table")
    missing = [m for m in MARKERS if m not in table]
    if missing:
        raise BadInput(f"{path}: [markers] lacks {', '.join(missing)}")
    mapping = {}
    for name in MARKERS:
        labels = table[name]
        labels = (labels,) if isinstance(labels, str) else labels
        if (
            not isinstance(labels, tuple | list)
            or not labels
            or not all(isinstance(x, str) and x for x in labels)
        ):
            raise BadInput(f"{path}: [markers] {name} must be a label or a list of labels")
        mapping[name] = tuple(labels)
    plane = doc.get("plane", {})
    if not isinstance(plane, dict):
        raise BadInput(f"{path}: [plane] must be a table")
    up = plane.get("up")
    if up is not None and up not in AXES:
        raise BadInput(f"{path}: [plane] up must be x, y or z, got {up!r}")
    return mapping, up
