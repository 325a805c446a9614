"""``motion.csv`` + ``motion.json`` (DESIGN.md, Files)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..core.errors import BadInput
from ..core.motion import Motion
from ..core.skeleton import SEGMENTS, Skeleton
from .atomic import atomic_paths
from .csvtable import format_rows, read_table
from .tomlio import read_json

MOTION_COLUMNS = (
    "time_s",
    "hip_x_m",
    "hip_y_m",
    *(f"{s}_rad" for s in SEGMENTS),
    "contact_l",
    "contact_r",
    "phase",
)
_KNOWN_KEYS = {
    "fps",
    "units",
    "segment_lengths_m",
    "ankle_in_foot_m",
    "ground",
    "events",
    "source",
    "stairs",
}


def sidecar_path(csv_path: str | os.PathLike) -> Path:
    """``X.csv`` -> ``X.json``."""
    return Path(csv_path).with_suffix(".json")


def motion_sidecar(motion: Motion) -> dict:
    """The ``motion.json`` content of a motion."""
    doc = {
        "fps": round(motion.fps, 6),
        "units": {"length": "m", "angle": "rad", "time": "s"},
        "segment_lengths_m": dict(motion.skeleton.segment_lengths_m),
        "ankle_in_foot_m": list(motion.skeleton.ankle_in_foot_m),
        "ground": {"height_m": motion.ground_height_m},
        "events": {k: list(v) for k, v in motion.events.items()},
        "source": dict(motion.source),
    }
    if motion.stairs:
        doc["stairs"] = [dict(s) for s in motion.stairs]
    doc.update({k: v for k, v in motion.extra.items() if k not in doc})
    return doc


def write_motion(path: str | os.PathLike, motion: Motion, *, blank_times_s=()) -> None:
    """Write ``path`` (CSV) and its sidecar JSON together, atomically.

    ``blank_times_s``: times before the motion's first frame or after its last, written
    as rows of time alone (a video's frames without the whole body in view)."""
    blank = np.asarray(blank_times_s, dtype=float).reshape(-1)
    if blank.size and np.any((blank >= motion.time_s[0]) & (blank <= motion.time_s[-1])):
        raise ValueError("blank rows only before or after the motion's frames")
    before, after = blank[blank < motion.time_s[0]], blank[blank > motion.time_s[-1]]

    def padded(values, fill):
        return np.concatenate([np.full(before.size, fill), values, np.full(after.size, fill)])

    columns = [
        np.concatenate([np.sort(before), motion.time_s, np.sort(after)]),
        padded(motion.hip_xy_m[:, 0], np.nan),
        padded(motion.hip_xy_m[:, 1], np.nan),
        *(padded(a, np.nan) for a in motion.angles_rad.T),
        padded(motion.contact[:, 0].astype(float), np.nan),
        padded(motion.contact[:, 1].astype(float), np.nan),
        padded(motion.phase.astype(object), ""),
    ]
    fmt = [".9f", ".6f", ".6f", *[".9f"] * len(SEGMENTS), ".0f", ".0f", ""]
    text = format_rows(list(MOTION_COLUMNS), columns, fmt)
    with atomic_paths(path, sidecar_path(path)) as (tmp_csv, tmp_json):
        tmp_csv.write_text(text, encoding="utf-8")
        tmp_json.write_text(json.dumps(motion_sidecar(motion), indent=2) + "\n", encoding="utf-8")


def report_paths(path: str | os.PathLike) -> tuple[Path, Path]:
    """``OUT_report.json`` and ``OUT.png`` beside a result motion ``OUT.csv``."""
    out = Path(path)
    return out.with_name(out.stem + "_report.json"), out.with_suffix(".png")


def write_motion_outputs(path: str | os.PathLike, motion: Motion, *, report: dict, plot) -> None:
    """A command's result: ``OUT.csv`` + ``.json``, ``OUT_report.json`` and ``OUT.png``
    (drawn by ``plot(png_path)``), all or nothing."""
    with atomic_paths(*report_paths(path)) as (tmp_report, tmp_plot):
        text = json.dumps(report, indent=2, default=dict) + "\n"
        tmp_report.write_text(text, encoding="utf-8")
        plot(tmp_plot)
        write_motion(path, motion)


def read_sidecar(path: str | os.PathLike) -> dict:
    """The JSON sidecar of a motion CSV (or a JSON path given directly)."""
    json_path = sidecar_path(path)
    if not json_path.exists():
        raise BadInput(f"{json_path}: sidecar of {path} not found")
    doc = read_json(json_path, what="motion sidecar", finite=True)
    if not isinstance(doc, dict):
        raise BadInput(f"{json_path}: expected a JSON object")
    return doc


def _without_blank_ends(table: dict, values: list[str]) -> tuple[dict, int]:
    """The table less its leading and trailing rows of time alone (a tracked video's
    frames before the whole body is in view, and after); rows inside stay as read.
    Also returns how many rows were dropped at the start."""
    n = len(table["time_s"])
    blank = np.ones(n, dtype=bool)
    for name in values:
        blank &= np.isnan(table[name])
    kept = np.flatnonzero(~blank)
    if kept.size == 0 or (kept[0] == 0 and kept[-1] == n - 1):
        return table, 0
    a, b = int(kept[0]), int(kept[-1]) + 1
    return {k: v[a:b] for k, v in table.items()}, a


#: the largest magnitude a motion's column may hold, by unit: a week of seconds, a
#: hundred kilometres, ten thousand radians (1600 turns, unwrapped)
_MAGNITUDE_LIMITS = {"s": 7 * 86400.0, "m": 1e5, "rad": 1e4}


def _events(events, json_path) -> dict[str, list[float]]:
    """The sidecar's ``events``: each name a list of finite times, s."""
    out = {k: [float(x) for x in v] for k, v in dict(events).items()}
    for name, times in out.items():
        if not all(math.isfinite(t) for t in times):
            raise BadInput(f"{json_path}: events.{name} holds a time that is not a finite number")
    return out


def read_motion(path: str | os.PathLike) -> Motion:
    """Read ``motion.csv`` and its sidecar into a ``Motion``; ``BadInput`` if malformed."""
    table = read_table(path, required=MOTION_COLUMNS, text_columns=("phase",))
    doc = read_sidecar(path)
    json_path = sidecar_path(path)
    try:
        skeleton = Skeleton(
            doc["segment_lengths_m"], tuple(doc.get("ankle_in_foot_m", (0.065, 0.07)))
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise BadInput(f"{json_path}: bad segment_lengths_m / ankle_in_foot_m ({exc})") from None
    numeric = ["time_s", "hip_x_m", "hip_y_m", *(f"{s}_rad" for s in SEGMENTS)]
    table, first = _without_blank_ends(table, numeric[1:])
    for name in numeric:
        bad = np.flatnonzero(~np.isfinite(table[name]))
        if bad.size:
            raise BadInput(f"{path}:{bad[0] + first + 2}: column {name} is empty, NaN or infinite")
        limit = _MAGNITUDE_LIMITS[name.rsplit("_", 1)[-1]]
        bad = np.flatnonzero(np.abs(table[name]) > limit)
        if bad.size:
            raise BadInput(
                f"{path}:{bad[0] + first + 2}: column {name} holds {table[name][bad[0]]:g}, beyond "
                f"any motion (at most {limit:g} in magnitude)"
            )
    contact = np.stack([table["contact_l"], table["contact_r"]], axis=-1)
    contact = np.nan_to_num(contact, nan=0.0)
    if not np.all(np.isin(contact, (0, 1))):
        raise BadInput(f"{path}: contact_l / contact_r must be 0 or 1")
    try:
        ground = float(doc.get("ground", {}).get("height_m", 0.0))
        return Motion(
            time_s=table["time_s"],
            hip_xy_m=np.stack([table["hip_x_m"], table["hip_y_m"]], axis=-1),
            angles_rad=np.stack([table[f"{s}_rad"] for s in SEGMENTS], axis=-1),
            skeleton=skeleton,
            contact=contact.astype(np.int8),
            phase=table["phase"],
            ground_height_m=ground,
            events=_events(doc.get("events", {}), json_path),
            source=dict(doc.get("source", {})),
            stairs=tuple(doc.get("stairs", ())),
            extra={k: v for k, v in doc.items() if k not in _KNOWN_KEYS},
        )
    except (TypeError, ValueError, AttributeError) as exc:
        raise BadInput(f"{path}: {exc}") from None
