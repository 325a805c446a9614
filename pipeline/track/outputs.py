"""What ``rotosynth track`` writes: the marker table, label confidences, TRC, motion,
the overlay and ``track_report.json`` (:func:`write_track`), and the report itself
(:func:`track_report`)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from ..core.motion import Motion, clinical_angles_deg
from ..core.skeleton import MARKERS
from ..formats.atomic import write_text_atomic
from ..formats.csvtable import format_rows
from ..formats.markers_io import FILLED, MEASURED, MISSING, MarkerTable, write_markers
from ..formats.motion_io import write_motion
from ..formats.trc import write_trc
from .overlay import write_overlay
from .parallax import leg_length_ratio


def write_track(
    result, video: str | os.PathLike, out_dir: str | os.PathLike, *, overlay: bool, t_start
) -> dict:
    """Write a :class:`~.run.TrackResult` of ``video`` into ``out_dir``:
    ``markers.csv``, ``track_quality.csv``, ``markers.trc``, ``motion.csv/.json``,
    (``overlay``) ``overlay.mp4`` and, last, ``track_report.json``; returns the report
    with the overlay's and the whole command's times."""
    out = Path(out_dir)
    table, motion = result.markers, result.motion
    n = len(table.frame)
    write_markers(out / "markers.csv", table)
    write_text_atomic(
        out / "track_quality.csv",
        format_rows(
            ["frame", "time_s", *(f"{m}_conf" for m in MARKERS)],
            [np.arange(n), table.time_s, *result.confidence.T],
            [".0f", ".6f", *([".3f"] * len(MARKERS))],
        ),
    )
    write_trc(out / "markers.trc", names=MARKERS, time_s=table.time_s, xyz_m=table.xy_m)
    # the frames before the subject is wholly in view, and after, as rows of time alone
    t0, t1 = motion.time_s[0], motion.time_s[-1]
    outside = table.time_s[(table.time_s < t0 - 1e-9) | (table.time_s > t1 + 1e-9)]
    write_motion(out / "motion.csv", motion, blank_times_s=outside)
    t_overlay = 0.0
    if overlay:
        t0 = time.perf_counter()
        write_overlay(video, out / "overlay.mp4", table)
        t_overlay = time.perf_counter() - t0
    report = dict(result.report)
    report["timings_s"] = {
        "decode_detect": report["timings_s"]["decode_detect"],
        "label": report["timings_s"]["label"],
        "overlay": t_overlay,
        "total": time.perf_counter() - t_start,
    }
    write_text_atomic(out / "track_report.json", json.dumps(report, indent=2) + "\n")
    return report


def track_report(
    video,
    table: MarkerTable,
    motion: Motion,
    labels,
    *,
    frame: dict,
    time_span_s: tuple[float, float],
    in_view: tuple[int, int],
    far: str,
    parallax: bool,
    long_gaps: dict,
    timings: dict,
    notes: tuple[str, ...] = (),
) -> dict:
    """``track_report.json``: per marker how it was found, the scale, direction, floor,
    skeleton, far leg, events, knee peaks and what the labelling is sure of (``notes``:
    more for the quality's warning, such as the file's own faults)."""
    status, time_s = table.status, table.time_s
    clinical = clinical_angles_deg(motion)
    lengths = motion.skeleton.segment_lengths_m
    return {
        "video": str(video),
        "frames": len(time_s),
        "time_span_s": [float(t) for t in time_span_s],
        # the frames of motion.csv with the whole body in view (the others: time alone)
        "in_view_frames": [int(in_view[0]), int(in_view[1])],
        "in_view_s": [float(motion.time_s[0]), float(motion.time_s[-1])],
        "fps": motion.fps,
        "markers": {
            m: {
                "visible": int((status[:, i] == MEASURED).sum()),
                "filled": int((status[:, i] == FILLED).sum()),
                "missing": int((status[:, i] == MISSING).sum()),
                "longest_gap_s": _longest_gap(status[:, i], time_s),
            }
            for i, m in enumerate(MARKERS)
        },
        "gaps_left_open": long_gaps,
        "scale_px_per_m": frame["px_per_m"],
        "direction": "right-to-left (mirrored)" if frame["mirrored"] else "left-to-right",
        "ground_line_px": {"v_at_u0": frame["ground"][0], "slope": frame["ground"][1]},
        "segment_lengths_m": dict(lengths),
        "far_leg": {
            "side": far,
            "length_ratio": leg_length_ratio(lengths, far),
            "parallax_corrected": parallax,
        },
        "events_s": {k: list(v) for k, v in motion.events.items()},
        "knee_flexion_peak_deg": {s: float(clinical[f"knee_flexion_{s}"].max()) for s in "lr"},
        "quality": _quality(labels, status, notes),
        "timings_s": timings,
    }


AMBIGUOUS_WARN_FRACTION = 0.05
LOW_MEASURED_FRACTION = 0.8


def _quality(labels, status: np.ndarray, notes: tuple[str, ...] = ()) -> dict:
    """What the labelling is sure of: ambiguous frames per marker, the measured
    fraction of each marker over the frames it was found in at all, the structure's
    fitted lengths and residual tolerances (px), and the distractors set aside."""
    n = len(status)
    amb = labels.ambiguous & (status == MEASURED)
    frac = {m: _measured_share(status[:, i]) for i, m in enumerate(MARKERS)}
    amb_frac = float(amb.any(axis=1).mean()) if n else 0.0
    low = [m for m, f in frac.items() if f < LOW_MEASURED_FRACTION]
    warning = []
    if amb_frac > AMBIGUOUS_WARN_FRACTION:
        warning.append(f"labels ambiguous in {100 * amb_frac:.0f} % of frames")
    if low:
        warning.append(
            "measured in under 80 % of frames: "
            + ", ".join(f"{m} ({100 * frac[m]:.0f} %)" for m in low)
        )
    warning += notes
    return {
        "warning": "; ".join(warning),
        "ambiguous_frames": {m: int(amb[:, i].sum()) for i, m in enumerate(MARKERS)},
        "ambiguous_fraction": amb_frac,
        "measured_fraction": frac,
        "structure_px": {
            f"{a}-{b}": {"length": round(v, 2), "sigma": round(labels.model.sigma_px[(a, b)], 2)}
            for (a, b), v in labels.model.lengths_px.items()
        },
        "foot_handedness": labels.model.handedness,
        "distractor_blobs": labels.distractors,
    }


def _measured_share(status: np.ndarray) -> float:
    """The share of frames a marker was measured in, from the first frame it was
    placed in to the last (a subject walking into the picture, or out of it, has no
    marker to find before or after)."""
    placed = np.flatnonzero(status != MISSING)
    if not placed.size:
        return 0.0
    return float((status[placed[0] : placed[-1] + 1] == MEASURED).mean())


def _longest_gap(status: np.ndarray, time_s: np.ndarray) -> float:
    gap = status != MEASURED
    best, run_start = 0.0, None
    for i, g in enumerate(gap):
        if g and run_start is None:
            run_start = i
        if (not g or i == len(gap) - 1) and run_start is not None:
            end = i if not g else i + 1
            best = max(best, float(time_s[min(end, len(time_s) - 1)] - time_s[run_start]))
            run_start = None
    return best
