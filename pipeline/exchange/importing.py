"""``rotosynth import FILE -o DIR [--map MAP.toml] [--straight-part]``: lab files to the
tracker's outputs.

Marker files (TRC, C3D) go through :mod:`.lab_motion` (the built-in OpenSim gait,
Plug-in Gait and Rajagopal sets, or a map), BVH through :mod:`.bvhread`. A C3D's own
foot-strike / foot-off events (its ``EVENT`` group) set the phases when present; the
events the feet give are reported beside them. Gaps are filled by a spline and flagged
``ok = 0`` in ``markers.csv``.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.cycles import contact_with_events, double_support_fraction, events_double_support
from ..core.errors import BadInput
from ..core.motion import Motion
from ..core.phases import LAB_RULE, gait_events, label_phases, sole_contacts
from ..core.skeleton import MARKERS, SIDES
from ..formats.atomic import write_text_atomic
from ..formats.markers_io import FILLED, MEASURED, MarkerTable, write_markers
from ..formats.motion_io import write_motion
from ..formats.trc import TrcData, write_trc
from .event_check import agreement, zeni_events
from .joint_centres import SubjectMeasures
from .lab_motion import (
    LabOptions,
    is_opensim_gait_set,
    landmark_points,
    mapped_points,
    opensim_sources,
    sagittal_biped,
    sagittal_plane,
    source_gaps,
    trim_unseen_ends,
)
from .labread import read_c3d_events, read_c3d_measures, read_marker_file
from .marker_map import read_marker_map
from .marker_sets import landmark_set_of
from .reference import reference_motion, reference_points
from .straight import straight_frames


def lab_motion(
    trc: TrcData,
    *,
    map_path,
    options: LabOptions,
    where: str,
    measures: SubjectMeasures | None = None,
) -> tuple[Motion, dict, slice]:
    """The biped of a marker file: its motion, the markers each point is drawn from, and
    the file's frames it covers. ``measures``: the subject's (a C3D's), for the knee
    and ankle centres of an anatomical set (:mod:`.marker_sets`)."""
    source = {"kind": Path(where).suffix[1:].lower(), "path": where, "mirrored": False}
    opensim = map_path is None and is_opensim_gait_set(trc.names)
    mapping = None
    if map_path is not None:
        mapping, up = read_marker_map(map_path)
        sources = {name: tuple(labels) for name, labels in mapping.items()}
    elif set(MARKERS) <= set(trc.names):  # the biped's own markers (`export --to trc`)
        mapping, up = {name: [name] for name in MARKERS}, None
        sources = {name: (name,) for name in MARKERS}
    elif opensim:
        up, sources = None, opensim_sources()
    elif (markers := landmark_set_of(trc.names)) is not None:
        centres = markers.centres(trc.names, measures, file_centres=options.file_centres)
        up, sources = None, markers.sources(trc.names, centres)
    else:
        shown = ", ".join(trc.names[:5]) + ("…" if len(trc.names) > 5 else "")
        raise BadInput(
            f"{where}: unknown markers ({shown}) and no --map MAP.toml (built in: the "
            "OpenSim gait set, Vicon Plug-in Gait, OpenSim's Rajagopal walking set, "
            "the biped's own)"
        )
    used = {lb for labels in sources.values() for lb in labels}
    trc, trimmed = trim_unseen_ends(trc, used, where=where)
    first = trimmed["start_frames"]
    if opensim:
        _, _, points3, _ = reference_points(trc)
        _, up_v = sagittal_plane(points3, up=None)
        keep, heading = straight_frames(
            points3,
            up_v,
            fps=trc.rate_hz,
            max_turn_deg=options.max_turn_deg,
            cut=options.straight_part,
            where=where,
        )
        part = TrcData(
            trc.names, trc.frame[keep], trc.time_s[keep], trc.xyz[keep], trc.units, trc.rate_hz
        )
        motion = reference_motion(part, source_path=where, rule=LAB_RULE)
        t0 = motion.time_s[0]  # the clip starts at 0, as a tracked one does
        motion = motion.with_(
            time_s=motion.time_s - t0,
            events={k: [x - t0 for x in v] for k, v in motion.events.items()},
            source={**motion.source, **source},
            extra={"import": {**motion.extra["reference"], "heading": heading}},
        )
    else:
        if mapping is not None:
            points3, filled = mapped_points(trc, mapping, where=where)
            extra, upright = {"filled": filled}, False
        else:
            points3, measured, extra = landmark_points(
                trc, markers, where=where, measures=measures, file_centres=options.file_centres
            )
            upright = not measured
        motion = sagittal_biped(
            points3,
            trc.time_s,
            up=up,
            source=source,
            extra=extra,
            options=options,
            upright_trunk=upright,
        )
    kept = motion.extra["import"]["heading"]["kept_frames"]
    motion.extra["import"]["trimmed_unseen"] = trimmed
    frames = slice(first + kept[0], first + kept[1] + 1)
    return motion, sources, frames


#: How far a detected event may lie from the file's event it stands for: a quarter of
#: a stride (strikes of one foot are a stride, about a second, apart).
MATCH_S = 0.25


def with_file_events(motion: Motion, events: dict[str, list[float]]) -> tuple[Motion, dict]:
    """The motion's phases with its feet's events moved to the file's own (times from
    the motion's first frame), and how far they were.

    Returns the motion and the report's ``events_source``: per given event the file's
    time, the detected one and their difference, ms, and the largest difference; the
    double-support share with the feet's events alone and with the file's alone
    (:func:`pipeline.core.cycles.events_double_support`: None unless its events bound a
    whole cycle).
    """
    t = motion.time_s
    span = {
        k: [x for x in v if t[0] - 0.5 / motion.fps <= x <= t[-1] + 0.5 / motion.fps]
        for k, v in events.items()
    }
    detected = motion.events
    contact, unmatched = contact_with_events(motion.contact, span, t, max_shift_s=MATCH_S)
    points = motion.points()
    soles = sole_contacts(points, t, rule=LAB_RULE)
    for i, side in enumerate(SIDES):  # a foot down touches with its heel, its toe or both
        heel, toe = soles[f"heel_{side}"] & contact[:, i], soles[f"toe_{side}"] & contact[:, i]
        neither = (contact[:, i] == 1) & ((heel | toe) == 0)
        soles[f"heel_{side}"], soles[f"toe_{side}"] = heel | neither, toe | neither
    per_event = []
    for kind, times in sorted(span.items()):
        ours = np.asarray(detected.get(kind, []))
        for x in times:
            near = float(ours[np.argmin(np.abs(ours - x))]) if ours.size else None
            ok = near is not None and abs(near - x) <= MATCH_S
            per_event.append(
                {
                    "event": kind,
                    "file_s": x,
                    "detected_s": near if ok else None,
                    "difference_ms": 1000.0 * (near - x) if ok else None,
                }
            )
    diffs = [abs(r["difference_ms"]) for r in per_event if r["difference_ms"] is not None]
    summary = {
        "phases_from": "the feet, events moved to the file's EVENT group",
        "double_support_fraction_detected": double_support_fraction(motion.contact, detected, t),
        "double_support_fraction_file": events_double_support(span),
        "per_event": per_event,
        "max_abs_difference_ms": max(diffs) if diffs else None,
        "not_detected": [k for k, _ in unmatched],
        "detected_events": detected,
    }
    motion = motion.with_(
        contact=contact,
        phase=label_phases(points, contact, soles),
        events=gait_events(t, contact),
    )
    return motion, summary


def events_check(motion: Motion, events_report: dict, file_events: dict | None) -> dict:
    """The report's ``events_check``: Zeni et al.'s detector (:mod:`.event_check`) on the
    motion, and its agreement with the events the feet give and with the file's."""
    zeni = zeni_events(motion.points(), motion.time_s)
    feet = events_report.get("detected_events", motion.events)
    t = motion.time_s
    given = (
        None
        if file_events is None
        else {k: [x for x in v if t[0] <= x <= t[-1]] for k, v in file_events.items()}
    )
    return {
        "detector": "Zeni et al. 2008: heel strike where the heel is furthest ahead of "
        "the pelvis, toe off where the toe is furthest behind it",
        "events": zeni,
        "feet_vs_zeni": agreement(feet, zeni, within_s=MATCH_S),
        "zeni_vs_file": None if given is None else agreement(zeni, given, within_s=MATCH_S),
        "feet_vs_file": None if given is None else agreement(feet, given, within_s=MATCH_S),
    }


@dataclass(frozen=True)
class ImportResult:
    """A lab file read into the tracker's outputs, in memory (:func:`import_lab`)."""

    motion: Motion
    markers: MarkerTable
    report: dict  # ``import_report.json`` but its ``seconds``


def import_lab(
    path: str | os.PathLike,
    *,
    map_path: str | os.PathLike | None = None,
    options: LabOptions | None = None,
) -> ImportResult:
    """A TRC / C3D (or BVH) file's motion, marker table and report; writes nothing."""
    options = options or LabOptions()
    events_report = {"phases_from": "the feet (no events in the file)"}
    file_events = None
    if Path(path).suffix.lower() == ".bvh":
        from .bvhread import bvh_motion

        motion, gaps = bvh_motion(path, options=options), None
    else:
        trc = read_marker_file(path)
        c3d = Path(path).suffix.lower() == ".c3d"
        motion, sources, frames = lab_motion(
            trc,
            map_path=map_path,
            options=options,
            where=str(path),
            measures=read_c3d_measures(path) if c3d else None,
        )
        gaps = source_gaps(trc, sources, frames)
        if c3d:
            events = read_c3d_events(path)
            if events is not None:
                start_s = frames.start / trc.rate_hz
                events = {k: [x - start_s for x in v] for k, v in events.items()}
                motion, events_report = with_file_events(motion, events)
                file_events = events
    table = _marker_table(motion, gaps)
    report = {
        "input": str(path),
        "frames": motion.n_frames,
        "time_span_s": [float(motion.time_s[0]), float(motion.time_s[-1])],
        "fps": motion.fps,
        "map": "file " + str(map_path) if map_path else "built-in",
        "frames_with_filled_markers": int(gaps.any(axis=1).sum()) if gaps is not None else 0,
        "segment_lengths_m": dict(motion.skeleton.segment_lengths_m),
        "events": motion.events,
        "events_source": events_report,
        "events_check": events_check(motion, events_report, file_events),
        "double_support_fraction": double_support_fraction(
            motion.contact, motion.events, motion.time_s
        ),
        "details": motion.extra.get("import") or {},
    }
    return ImportResult(motion=motion, markers=table, report=report)


def _marker_table(motion: Motion, gaps: np.ndarray | None) -> MarkerTable:
    """The motion's markers as the tracker's table (no pixels; ``gaps`` filled)."""
    pts = motion.points()
    n = motion.n_frames
    xy = np.stack([pts[m] for m in MARKERS], axis=1)
    status = np.full((n, len(MARKERS)), MEASURED, np.int8)
    if gaps is not None:
        status[gaps] = FILLED
    return MarkerTable(
        names=MARKERS,
        frame=np.arange(n),
        time_s=motion.time_s,
        uv_px=np.full((n, len(MARKERS), 2), np.nan),
        xy_m=xy,
        status=status,
    )


def write_import(result: ImportResult, out_dir: str | os.PathLike, *, t_start: float) -> dict:
    """``markers.csv``, ``markers.trc``, ``motion.csv`` + ``motion.json`` and
    ``import_report.json`` of ``result`` into ``out_dir``; returns the report, its
    ``seconds`` counted from ``t_start`` (``time.perf_counter``)."""
    out = Path(out_dir)
    motion, table = result.motion, result.markers
    out.mkdir(parents=True, exist_ok=True)
    write_markers(out / "markers.csv", table)
    write_trc(
        out / "markers.trc",
        names=MARKERS,
        time_s=motion.time_s,
        xyz_m=table.xy_m,
        rate_hz=motion.fps,
    )
    write_motion(out / "motion.csv", motion)
    report = {**result.report, "seconds": time.perf_counter() - t_start}
    write_text_atomic(out / "import_report.json", json.dumps(report, indent=2, default=dict) + "\n")
    return report


def import_markers(
    path: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    map_path: str | os.PathLike | None = None,
    options: LabOptions | None = None,
) -> dict:
    """Import a TRC / C3D (or BVH) file into ``out_dir``; returns ``import_report.json``.

    Writes ``markers.csv``, ``markers.trc``, ``motion.csv`` + ``motion.json`` and the report.
    """
    t0 = time.perf_counter()
    result = import_lab(path, map_path=map_path, options=options)
    return write_import(result, out_dir, t_start=t0)
