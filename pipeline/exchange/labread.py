"""Marker files from gait labs read into :class:`pipeline.formats.trc.TrcData`: TRC and C3D."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import BadInput
from ..formats.trc import TrcData, read_trc
from .joint_centres import MARKER_DIAMETER_MM, SubjectMeasures

#: Lab files ``run`` imports instead of tracking a video.
LAB_SUFFIXES = (".trc", ".c3d", ".bvh")

_C3D_UNITS = {"mm": "mm", "m": "m", "cm": "cm"}


def read_c3d(path: str | os.PathLike) -> TrcData:
    """The 3-D points of a C3D file (``c3d`` library); missing samples become NaN."""
    import c3d

    try:
        with open(path, "rb") as handle, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no analog data" and the like
            reader = c3d.Reader(handle)
            if reader.point_used == 0:
                raise BadInput(f"{path}: the C3D file holds no points")
            labels = _point_labels(reader)
            units = str(reader.get("POINT:UNITS").string_value).strip().lower() or "mm"
            rate = float(reader.point_rate)
            declared = int(reader.header.last_frame) - int(reader.header.first_frame) + 1
            frames = [points.copy() for _, points, _ in reader.read_frames()]
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except BadInput:
        raise
    except Exception as exc:  # the library raises many kinds on a bad file
        raise BadInput(f"{path}: not a readable C3D file ({exc})") from None
    if not labels or not frames or frames[0].shape[0] == 0:
        raise BadInput(f"{path}: the C3D file holds no points")
    if len(frames) < declared:  # the reader stops at the end of the bytes
        raise BadInput(
            f"{path}: the C3D file is cut short: its header gives {declared} frames, "
            f"it holds {len(frames)}"
        )
    if units not in _C3D_UNITS:
        raise BadInput(f"{path}: unknown C3D point units {units!r}")
    data = np.stack(frames)  # (n, m, 5): x y z residual cameras
    xyz = data[:, :, :3].astype(float)
    xyz[data[:, :, 3] < 0] = np.nan  # a negative residual marks an invalid sample
    n = len(frames)
    return TrcData(
        names=labels,
        frame=np.arange(1, n + 1),
        time_s=np.arange(n) / rate,
        xyz=xyz,
        units=_C3D_UNITS[units],
        rate_hz=rate,
    )


def _point_labels(reader) -> tuple[str, ...]:
    """A label per point: ``POINT:LABELS``, then ``LABELS2``, ``LABELS3``... (a file of
    more than 255 points, as Vicon writes it); a point still without one is named
    ``POINT<k>`` (from 1)."""
    labels: list[str] = []
    key = "POINT:LABELS"
    while len(labels) < reader.point_used and reader.get(key) is not None:
        labels += [str(s).strip() for s in reader.get(key).string_array]
        key = f"POINT:LABELS{2 if key.endswith('LABELS') else int(key[12:]) + 1}"
    labels = labels[: reader.point_used]
    return tuple(labels) + tuple(f"POINT{k + 1}" for k in range(len(labels), reader.point_used))


def read_c3d_measures(path: str | os.PathLike) -> SubjectMeasures:
    """The subject's measurements, mm, from a C3D's ``PROCESSING`` group (Vicon's
    subject parameters ``LKneeWidth``, ``LAnkleWidth``, ``MarkerDiameter``,
    ``LLegLength``, ``InterAsisDistance``, ``LAsisTrocanterDistance`` ...): a figure the
    file does not give (or gives as 0, Vicon's "not measured") is None, the diameter then
    Vicon's default."""
    import c3d

    try:
        with open(path, "rb") as handle, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            group = c3d.Reader(handle).get("PROCESSING")
            given = (
                {}
                if group is None
                else {k.upper(): p for k, p in group.param_items() if p.bytes_per_element == 4}
            )
            value = {k: float(p.float_value) for k, p in given.items() if p.total_bytes == 4}
    except Exception as exc:  # read_c3d has already accepted the file
        raise BadInput(f"{path}: unreadable C3D PROCESSING group ({exc})") from None

    def pair(name: str) -> tuple[float, float] | None:
        both = value.get("L" + name), value.get("R" + name)
        return None if None in both else (both[0], both[1])

    def positive(pair_or_value):
        given = pair_or_value if isinstance(pair_or_value, tuple) else (pair_or_value,)
        return pair_or_value if None not in given and min(given) > 0 else None

    return SubjectMeasures(
        knee_width_mm=pair("KNEEWIDTH"),
        ankle_width_mm=pair("ANKLEWIDTH"),
        marker_diameter_mm=value.get("MARKERDIAMETER") or MARKER_DIAMETER_MM,
        leg_length_mm=positive(pair("LEGLENGTH")),
        inter_asis_mm=positive(value.get("INTERASISDISTANCE")),
        asis_trochanter_mm=positive(pair("ASISTROCANTERDISTANCE")),
        marker_diameter_given=bool(value.get("MARKERDIAMETER")),
    )


#: C3D event labels (``EVENT:LABELS``) and the gait event each one is.
_C3D_EVENTS = {"foot strike": "heel_strike", "foot off": "toe_off"}


def read_c3d_events(path: str | os.PathLike) -> dict[str, list[float]] | None:
    """A C3D's foot-strike / foot-off events (``EVENT`` group), or None without any.

    Returns ``heel_strike_l`` ... ``toe_off_r`` -> times, s, from the trial's first
    frame (the group's times count from frame 1 of the capture; the trial starts at
    ``first_frame``). Events of other labels or contexts (``General``) are left out.
    """
    import c3d

    try:
        with open(path, "rb") as handle, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader = c3d.Reader(handle)
            used = reader.get("EVENT:USED")
            if used is None or reader.get("EVENT:TIMES") is None:
                return None
            n = int(used.int16_value)
            contexts = [str(c).strip().lower() for c in reader.get("EVENT:CONTEXTS").string_array]
            labels = [str(c).strip().lower() for c in reader.get("EVENT:LABELS").string_array]
            times = np.asarray(reader.get("EVENT:TIMES").float_array, float).reshape(-1, 2)
            start_s = (reader.first_frame - 1) / reader.point_rate
    except Exception as exc:  # read_c3d has already accepted the file
        raise BadInput(f"{path}: unreadable C3D EVENT group ({exc})") from None
    events: dict[str, list[float]] = {}
    for context, label, (minutes, seconds) in zip(
        contexts[:n], labels[:n], times[:n], strict=False
    ):
        kind = _C3D_EVENTS.get(label)
        side = {"left": "l", "right": "r"}.get(context)
        if kind is None or side is None:
            continue
        events.setdefault(f"{kind}_{side}", []).append(60.0 * minutes + seconds - start_s)
    if not events:
        return None
    return {k: sorted(v) for k, v in sorted(events.items())}


def read_marker_file(path: str | os.PathLike) -> TrcData:
    """A TRC or C3D file, by its suffix."""
    suffix = Path(path).suffix.lower()
    if not Path(path).is_file():
        raise BadInput(f"{path}: no such file")
    if suffix == ".trc":
        return read_trc(path)
    if suffix == ".c3d":
        return read_c3d(path)
    raise BadInput(f"{path}: unknown marker file type {suffix!r} (expected .trc, .c3d or .bvh)")
