"""``markers.csv``: per frame and marker the image position, world position and status."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from .atomic import atomic_paths
from .csvtable import format_rows, read_table

MEASURED, FILLED, MISSING = 1, 0, -1


@dataclass(frozen=True, eq=False)
class MarkerTable:
    """Marker positions of a clip.

    Attributes
    ----------
    names : tuple of str, n_markers
    frame : (n_frames,) int
    time_s : (n_frames,) float, s
    uv_px : (n_frames, n_markers, 2) float, px
        In the source video's pixel frame (pixel centres at integers); NaN if missing.
    xy_m : (n_frames, n_markers, 2) float, m
        In the world frame; NaN if missing.
    status : (n_frames, n_markers) int
        ``MEASURED`` (1), ``FILLED`` (0, gap-filled) or ``MISSING`` (-1).
    """

    names: tuple[str, ...]
    frame: np.ndarray
    time_s: np.ndarray
    uv_px: np.ndarray
    xy_m: np.ndarray
    status: np.ndarray

    def points_m(self) -> dict[str, np.ndarray]:
        """World positions by name, ``(n_frames, 2)`` m each."""
        return {n: self.xy_m[:, i] for i, n in enumerate(self.names)}


def write_markers(path: str | os.PathLike, table: MarkerTable) -> None:
    """Write ``markers.csv`` atomically."""
    header, columns, fmt = (
        ["frame", "time_s"],
        [table.frame.astype(float), table.time_s],
        [".0f", ".6f"],
    )
    for i, name in enumerate(table.names):
        ok = np.where(table.status[:, i] == MISSING, np.nan, table.status[:, i].astype(float))
        header += [f"{name}_u_px", f"{name}_v_px", f"{name}_x_m", f"{name}_y_m", f"{name}_ok"]
        columns += [
            table.uv_px[:, i, 0],
            table.uv_px[:, i, 1],
            table.xy_m[:, i, 0],
            table.xy_m[:, i, 1],
            ok,
        ]
        fmt += [".3f", ".3f", ".6f", ".6f", ".0f"]
    with atomic_paths(path) as (tmp,):
        tmp.write_text(format_rows(header, columns, fmt), encoding="utf-8")


def read_markers(path: str | os.PathLike) -> MarkerTable:
    """Read ``markers.csv``; ``BadInput`` if malformed."""
    table = read_table(path, required=("frame", "time_s"))
    names = tuple(h[: -len("_ok")] for h in table if h.endswith("_ok"))
    if not names:
        raise BadInput(f"{path}:1: no <marker>_ok columns")
    need = [f"{n}_{c}" for n in names for c in ("u_px", "v_px", "x_m", "y_m")]
    missing = [c for c in need if c not in table]
    if missing:
        raise BadInput(f"{path}:1: missing column(s) {', '.join(missing)}")
    uv = np.stack([np.stack([table[f"{n}_u_px"], table[f"{n}_v_px"]], -1) for n in names], 1)
    xy = np.stack([np.stack([table[f"{n}_x_m"], table[f"{n}_y_m"]], -1) for n in names], 1)
    ok = np.stack([table[f"{n}_ok"] for n in names], 1)
    if not np.all(np.isnan(ok) | np.isin(ok, (0, 1))):
        raise BadInput(f"{path}: <marker>_ok must be 1, 0 or empty")
    status = np.where(np.isnan(ok), MISSING, ok).astype(np.int8)
    if np.any(~np.isfinite(table["time_s"])):
        raise BadInput(f"{path}: time_s has an empty cell")
    return MarkerTable(
        names=names,
        frame=table["frame"].astype(int),
        time_s=table["time_s"],
        uv_px=uv,
        xy_m=xy,
        status=status,
    )
