"""OpenSim TRC marker files (PathFileType 4, X/Y/Z)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from .atomic import atomic_paths

_UNIT_TO_M = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}


@dataclass(frozen=True, eq=False)
class TrcData:
    """Marker trajectories of a TRC file.

    Attributes
    ----------
    names : tuple of str
    frame : (n_frames,) int
    time_s : (n_frames,) float, s
    xyz : (n_frames, n_markers, 3) float, in ``units``; NaN where a marker is missing
    units : str
    rate_hz : float
    """

    names: tuple[str, ...]
    frame: np.ndarray
    time_s: np.ndarray
    xyz: np.ndarray
    units: str
    rate_hz: float

    def in_metres(self) -> np.ndarray:
        """``xyz`` converted to metres, ``(n_frames, n_markers, 3)``."""
        return self.xyz * _UNIT_TO_M[self.units]

    def marker(self, name: str) -> np.ndarray:
        return self.xyz[:, self.names.index(name)]


def read_trc(path: str | os.PathLike) -> TrcData:
    """Read a TRC file; empty cells become NaN. Raises ``BadInput`` when malformed."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise BadInput(f"{path}: cannot read TRC file ({exc.strerror})") from None
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise BadInput(f"{path}: not a TRC file (no PathFileType header)")
    header = _header(lines[1], lines[2])
    try:
        rate = float(header["DataRate"])
        n_markers = int(header["NumMarkers"])
        units = header["Units"].lower()
    except (KeyError, ValueError):
        raise BadInput(f"{path}:3: TRC header lacks DataRate/NumMarkers/Units") from None
    if units not in _UNIT_TO_M:
        raise BadInput(f"{path}:3: unknown TRC units {units!r}")
    cells = lines[3].split("\t")
    names = tuple(c.strip() for c in cells[2:] if c.strip())
    if len(names) != n_markers:
        raise BadInput(f"{path}:4: {len(names)} marker names for NumMarkers={n_markers}")
    rows = []
    for lineno, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        parts = line.split("\t")
        if len(parts) < 2 or not (parts[0].strip() or parts[1].strip()):
            continue  # trailer rows without frame number and time (seen in OpenSim files)
        parts += [""] * (2 + 3 * n_markers - len(parts))
        try:
            rows.append([float(p) if p.strip() else np.nan for p in parts[: 2 + 3 * n_markers]])
        except ValueError:
            raise BadInput(f"{path}:{lineno}: a cell is not a number") from None
    if not rows:
        raise BadInput(f"{path}: TRC file holds no frames")
    data = np.asarray(rows)
    if np.any(~np.isfinite(data[:, :2])):
        raise BadInput(f"{path}: a frame number or time is missing")
    if np.any(np.diff(data[:, 1]) <= 0):
        raise BadInput(f"{path}: times are not strictly increasing")
    xyz = data[:, 2:].reshape(len(rows), n_markers, 3)
    # a marker written as 0 0 0 is a gap (how several tools write one), not a position
    xyz[np.all(xyz == 0.0, axis=-1)] = np.nan
    return TrcData(
        names=names,
        frame=data[:, 0].astype(int),
        time_s=data[:, 1],
        xyz=xyz,
        units=units,
        rate_hz=rate,
    )


def _header(keys_line: str, values_line: str) -> dict[str, str]:
    """The header's keys and values: by whitespace when both lines hold as many words
    (OpenSim writes its values line with double tabs), else tab by tab."""
    keys, values = keys_line.split(), values_line.split()
    if len(keys) == len(values):
        return dict(zip(keys, values, strict=True))
    pairs = zip(keys_line.split("\t"), values_line.split("\t"), strict=False)
    return {k.strip(): v.strip() for k, v in pairs}


def write_trc(
    path: str | os.PathLike,
    *,
    names: list[str] | tuple[str, ...],
    time_s: np.ndarray,
    xyz_m: np.ndarray,
    rate_hz: float | None = None,
) -> None:
    """Write marker trajectories in metres as an OpenSim TRC file (PathFileType 4).

    Parameters
    ----------
    names : n_markers names
    time_s : (n_frames,) float, s
    xyz_m : (n_frames, n_markers, 3) or (n_frames, n_markers, 2) float, m
        A 2-D (sagittal) input gets z = 0. NaN cells are written empty.
    """
    xyz = np.asarray(xyz_m, dtype=float)
    if xyz.shape[-1] == 2:
        xyz = np.concatenate([xyz, np.zeros((*xyz.shape[:-1], 1))], axis=-1)
    n, m, _ = xyz.shape
    t = np.asarray(time_s, dtype=float)
    rate = float(rate_hz or 1.0 / np.median(np.diff(t)))
    out = [
        f"PathFileType\t4\t(X/Y/Z)\t{os.path.basename(path)}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate"
        "\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate:g}\t{rate:g}\t{n}\t{m}\tm\t{rate:g}\t1\t{n}",
        "Frame#\tTime\t" + "\t".join(f"{nm}\t\t" for nm in names),
        "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, m + 1)),
        "",
    ]
    for i, row in enumerate(xyz.reshape(n, -1).tolist()):
        cells = [f"{v:.6f}" if math.isfinite(v) else "" for v in row]
        out.append(f"{i + 1}\t{t[i]:.6f}\t" + "\t".join(cells))
    with atomic_paths(path) as (tmp,):
        tmp.write_text("\n".join(out) + "\n", encoding="utf-8")
