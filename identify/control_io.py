"""``control.csv`` (``time_s,u_<dof>,...``) read and matched to a motion's frames."""

from __future__ import annotations

import os

import numpy as np

from pipeline import SEGMENTS, BadInput
from pipeline.formats.csvtable import read_table


def read_control(path: str | os.PathLike, time_s: np.ndarray) -> dict[str, np.ndarray]:
    """Per DOF the control at each motion frame; ``BadInput`` if it does not match.

    The file needs a ``time_s`` column and at least one ``u_<dof>`` column of a known
    segment; its times must be the motion's frame times (to a hundredth of a frame).
    A value holds from its row's time until the next row.
    """
    table = read_table(path, required=["time_s"])
    names = [h for h in table if h.startswith("u_")]
    unknown = [h for h in names if h[2:] not in SEGMENTS]
    if unknown:
        raise BadInput(f"{path}: unknown control column(s) {', '.join(unknown)}")
    if not names:
        raise BadInput(f"{path}: no u_<dof> column")
    t = np.asarray(time_s, float)
    tc = table["time_s"]
    dt = float(np.median(np.diff(t)))
    if len(tc) != len(t) or not np.allclose(tc, t, atol=0.01 * dt, rtol=0):
        raise BadInput(
            f"{path}: {len(tc)} rows from {tc[0]:.4f} s to {tc[-1]:.4f} s do not match the "
            f"motion's {len(t)} frames from {t[0]:.4f} s to {t[-1]:.4f} s"
        )
    out = {}
    for h in names:
        u = table[h]
        bad = np.flatnonzero(~np.isfinite(u))
        if bad.size:
            raise BadInput(f"{path}:{bad[0] + 2}: column {h} is empty, NaN or infinite")
        out[h[2:]] = u
    return out
