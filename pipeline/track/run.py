"""``rotosynth track``: a side-view marker video to markers, motion and an overlay.

Frames are processed as they are decoded (memory does not grow with the video's
length: per frame only the labelled marker positions are kept).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..csvtable import format_rows
from ..errors import BadInput
from ..filters import lowpass_record, zero_lag_lowpass
from ..markers_io import FILLED, MEASURED, MISSING, MarkerTable, write_markers
from ..motion import Motion, clinical_angles_deg, estimate_skeleton, segment_angles
from ..motion_io import write_motion
from ..phases import ContactRule, gait_events, gait_phases
from ..skeleton import MARKERS, Skeleton
from ..trc import write_trc
from ..video import probe_video
from .calibrate import undistort_pixels
from .config import TrackConfig
from .detect import ColourModel
from .label import label_clip
from .overlay import write_overlay
from .parallax import bring_into_near_plane, far_side, leg_length_ratio
from .postprocess import drop_jumps, fill_gaps, ground_line, to_world
from .rigid_fill import drop_off_shape, fill_from_skeleton
from .stream import detect_video


def _groups(config: TrackConfig) -> dict[tuple, list[str]]:
    """The colour-found markers by colour (tagged markers are found by their tags)."""
    groups: dict[tuple, list[str]] = {}
    for name in MARKERS:
        if name not in config.aruco_ids:
            groups.setdefault(tuple(int(c) for c in config.colours[name]), []).append(name)
    return groups


def label_video(
    video: str | os.PathLike, config: TrackConfig, *, progress=None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Decode and label: times ``(n,)`` s, marker pixels ``(n, 10, 2)`` (NaN unseen)."""
    meta = probe_video(video)
    groups = _groups(config)
    models = [
        ColourModel.from_rgb(
            str(rgb), rgb, hue_tol=config.hue_tol, sat_min=config.sat_min, val_min=config.val_min
        )
        for rgb in groups
    ]
    times: list[float] = []
    tag_rows: list[np.ndarray] = []
    dets: dict[str, list[np.ndarray]] = {str(rgb): [] for rgb in groups}
    t0 = time.perf_counter()

    def collect(t, found) -> None:
        colours, tags = found
        row = np.full((len(MARKERS), 3), np.nan)  # u, v, blob area
        for name, tag in tags.items():
            row[MARKERS.index(name)] = tag
        for key in dets:
            dets[key].append(colours[key])
        times.append(t)
        tag_rows.append(row)
        if progress is not None:
            progress(1)

    detect_video(video, config, models, collect)
    t_detect = time.perf_counter() - t0  # decoding and detection together
    if not times:
        raise BadInput(f"{video}: the video has no frames")
    known = np.asarray(tag_rows)
    if not np.isfinite(known[..., 0]).any() and not any(len(d) for f in dets.values() for d in f):
        raise BadInput(f"{video}: no markers of the configured colours (or tags) found")
    # colours seen in too few frames to label anything: said before labelling
    _refuse_rarely_found(
        video,
        {
            name: np.mean([len(d) > 0 for d in dets[str(rgb)]])
            for rgb, names in groups.items()
            for name in names
        },
    )
    fps = 1.0 / np.median(np.diff(times)) if len(times) > 1 else (meta["fps"] or 30.0)
    t1 = time.perf_counter()
    labels = label_clip(
        dets,
        {str(rgb): names for rgb, names in groups.items()},
        markers=MARKERS,
        fps=fps,
        known=known,
    )
    t_label = time.perf_counter() - t1
    uv = _off_border(labels.rows, width=meta["width"], height=meta["height"])
    seen = np.isfinite(uv[..., 0])
    if not seen.any():
        raise BadInput(f"{video}: no markers of the configured colours (or tags) found")
    _refuse_rarely_found(video, {m: seen[:, i].mean() for i, m in enumerate(MARKERS)})
    return (
        np.asarray(times),
        uv,
        {"detect_s": t_detect, "label_s": t_label, "video": meta, "labels": labels},
    )


RARELY_FOUND_SHARE = 0.2  # a marker found in fewer frames than this is not found ...
MOST_NOT_FOUND = 4  # ... and a clip with more such markers is refused


def _refuse_rarely_found(video, found_share: dict[str, float]) -> None:
    """``BadInput`` naming the markers found in under ``RARELY_FOUND_SHARE`` of the
    frames, when they are more than ``MOST_NOT_FOUND``."""
    rare = [m for m, share in found_share.items() if share < RARELY_FOUND_SHARE]
    if len(rare) > MOST_NOT_FOUND:
        raise BadInput(
            f"{video}: no markers of the configured colours found for {', '.join(rare)} "
            f"(in under {100 * RARELY_FOUND_SHARE:.0f} % of the frames)"
        )


def track_video(
    video: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    config: TrackConfig | None = None,
    height_m: float | None = None,
    px_per_m: float | None = None,
    lens: dict | None = None,
    overlay: bool = True,
    parallax: tuple[float, float] | None = None,
    near_side: str | None = None,
    progress=None,
) -> dict:
    """Track ``video`` into ``out_dir``; returns the report (also ``track_report.json``).

    ``parallax``: ``(camera_distance_m, leg_separation_m)``, the camera's distance to
    the near markers' plane and how much farther the far leg's markers stand; the far
    leg's markers are then brought into the near plane (:mod:`.parallax`) before the
    angles. ``near_side``: the leg nearer the camera (default: the one hidden less).
    """
    t_start = time.perf_counter()
    config = config or TrackConfig()
    out = Path(out_dir)
    time_s, uv_raw, info = label_video(video, config, progress=progress)
    n = len(time_s)
    # a disc much smaller than usual is partly hidden: its centroid is biased, so it
    # is dropped and filled from its neighbours like any short gap
    area = uv_raw[..., 2]
    typical = np.nanmedian(area, axis=0)
    partial = area < config.min_visible_fraction * typical[None]
    uv_raw = np.where(partial[..., None], np.nan, uv_raw[..., :2])
    uv = np.stack([drop_jumps(uv_raw[:, i], time_s) for i in range(len(MARKERS))], axis=1)
    uv = drop_off_shape(uv)
    # what the skeleton places first (rigid foot, two-link leg), then splines
    uv, rigid = fill_from_skeleton(uv, time_s, max_gap_s=config.max_gap_s)
    status = np.empty((n, len(MARKERS)), np.int8)
    long_gaps = {}
    for i, name in enumerate(MARKERS):
        uv[:, i], status[:, i], gaps = fill_gaps(uv[:, i], time_s, max_gap_s=config.max_gap_s)
        if gaps:
            long_gaps[name] = gaps
    status[rigid] = FILLED
    # a marker found in too few frames to place it anywhere: say which (never zero-fill)
    lost = [m for i, m in enumerate(MARKERS) if (status[:, i] == MEASURED).sum() < 2]
    if lost:
        raise BadInput(
            f"{video}: marker(s) {', '.join(lost)} found in fewer than 2 of {n} frames "
            "(check their colours in --config, or the footage)"
        )
    # world geometry uses undistorted pixels (markers.csv keeps the source frame's)
    uv_geo = undistort_pixels(uv, lens) if lens and "camera_matrix" in lens else uv
    if near_side is None:
        far = far_side(status == MEASURED)
    else:
        far = "r" if near_side == "l" else "l"
    if parallax is not None:
        # principal point: the calibration's, else the image centre
        if lens and "camera_matrix" in lens:
            principal = (lens["camera_matrix"][0][2], lens["camera_matrix"][1][2])
        else:
            meta = info["video"]
            principal = ((meta["width"] - 1) / 2.0, (meta["height"] - 1) / 2.0)
        uv_geo = bring_into_near_plane(
            uv_geo,
            far=far,
            camera_distance_m=parallax[0],
            leg_separation_m=parallax[1],
            principal_px=principal,
        )
    pts_px = {m: uv_geo[:, i] for i, m in enumerate(MARKERS)}
    # walking direction from the feet: toe ahead of heel
    feet = [pts_px[f"toe_{s}"][:, 0] - pts_px[f"heel_{s}"][:, 0] for s in "lr"]
    mirrored = bool(np.nanmedian(np.concatenate(feet)) < 0)
    # scale: given, or from the subject's height and the segments' median lengths in px
    ground = ground_line(
        np.stack([pts_px[f"{p}_{s}"][:, 1] for p in ("heel", "toe") for s in "lr"]),
        np.stack([pts_px[f"{p}_{s}"][:, 0] for p in ("heel", "toe") for s in "lr"]),
        kinds=(0, 0, 1, 1),  # heels rest alike, and toes
        belt_kind=1,  # on a treadmill the toes give the floor's tilt
    )
    flat = to_world(uv_geo, px_per_m=1.0, ground=ground, mirrored=mirrored)
    sk_px = estimate_skeleton({m: _fill_nan(flat[:, i]) for i, m in enumerate(MARKERS)})
    if px_per_m is None:
        if height_m is None:
            raise BadInput("give the subject's height (--height-m) or a calibration file")
        px_per_m = sk_px.height_m / height_m
    xy = flat / px_per_m
    points = {m: xy[:, i] for i, m in enumerate(MARKERS)}
    complete = {m: _fill_nan(p) for m, p in points.items()}
    angles = segment_angles(complete)
    hip = complete["hip"]
    fps = 1.0 / np.median(np.diff(time_s))
    smoothing = None
    if n > 15:
        angles = zero_lag_lowpass(angles, fps=fps, cutoff_hz=config.cutoff_hz)
        hip = zero_lag_lowpass(hip, fps=fps, cutoff_hz=config.cutoff_hz)
        # recorded so identification can filter its regressors the same way
        smoothing = lowpass_record(config.cutoff_hz)
    skeleton = Skeleton(
        {k: v / px_per_m for k, v in sk_px.segment_lengths_m.items()},
        tuple(v / px_per_m for v in sk_px.ankle_in_foot_m),
    )
    motion = Motion(time_s=time_s - time_s[0], hip_xy_m=hip, angles_rad=angles, skeleton=skeleton)
    # each sole point's contact from its own resting height (markers sit at different
    # heights on the shoe; the far foot rests higher in the image), and only while still
    pts = motion.points()
    rule = ContactRule(
        threshold_m=config.contact_threshold_m, heel_threshold_m=config.heel_contact_threshold_m
    )
    contact, phase = gait_phases(pts, motion.time_s, rule=rule)
    events = gait_events(motion.time_s, contact)
    source = {"kind": "video", "path": str(video), "mirrored": mirrored}
    calibration = {
        "px_per_m": px_per_m,
        "ground_v_px": list(ground),
        "from": "height" if height_m is not None else "calibration",
    }
    motion = motion.with_(
        contact=contact,
        phase=phase,
        events=events,
        source=source,
        extra={"calibration": calibration, **({"filter": smoothing} if smoothing else {})},
    )
    table = MarkerTable(
        names=MARKERS,
        frame=np.arange(n),
        time_s=motion.time_s,
        uv_px=np.where(status[..., None] == MISSING, np.nan, uv),
        xy_m=np.where(status[..., None] == MISSING, np.nan, xy),
        status=status,
    )
    labels = info["labels"]
    confidence = np.where(
        status == MEASURED, 1.0 - np.exp(-np.nan_to_num(labels.margin, posinf=1e9) / 4.0), 0.0
    )
    write_markers(out / "markers.csv", table)
    write_text_atomic(
        out / "track_quality.csv",
        format_rows(
            ["frame", "time_s", *(f"{m}_conf" for m in MARKERS)],
            [np.arange(n), motion.time_s, *confidence.T],
            [".0f", ".6f", *([".3f"] * len(MARKERS))],
        ),
    )
    write_trc(out / "markers.trc", names=MARKERS, time_s=motion.time_s, xyz_m=table.xy_m)
    write_motion(out / "motion.csv", motion)
    clinical = clinical_angles_deg(motion)
    t_overlay = 0.0
    if overlay:
        t0 = time.perf_counter()
        write_overlay(video, out / "overlay.mp4", table)
        t_overlay = time.perf_counter() - t0
    report = {
        "video": str(video),
        "frames": n,
        "time_span_s": [float(time_s[0]), float(time_s[-1])],
        "fps": fps,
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
        "scale_px_per_m": px_per_m,
        "direction": "right-to-left (mirrored)" if mirrored else "left-to-right",
        "ground_line_px": {"v_at_u0": ground[0], "slope": ground[1]},
        "segment_lengths_m": dict(skeleton.segment_lengths_m),
        "far_leg": {
            "side": far,
            "length_ratio": leg_length_ratio(skeleton.segment_lengths_m, far),
            "parallax_corrected": parallax is not None,
        },
        "events_s": events,
        "knee_flexion_peak_deg": {s: float(clinical[f"knee_flexion_{s}"].max()) for s in "lr"},
        "quality": _quality(labels, status),
        "timings_s": {
            "decode_detect": info["detect_s"],
            "label": info["label_s"],
            "overlay": t_overlay,
            "total": time.perf_counter() - t_start,
        },
    }
    write_text_atomic(out / "track_report.json", json.dumps(report, indent=2) + "\n")
    return report


AMBIGUOUS_WARN_FRACTION = 0.05
LOW_MEASURED_FRACTION = 0.8


def _quality(labels, status: np.ndarray) -> dict:
    """What the labelling is sure of: ambiguous frames per marker, the measured
    fraction of each marker over the frames it was found in at all, the structure's
    fitted lengths and residual tolerances (px), and the distractors set aside."""
    n = len(status)
    amb = labels.ambiguous & (status == MEASURED)
    frac = {m: float((status[:, i] == MEASURED).mean()) for i, m in enumerate(MARKERS)}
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


def _off_border(rows: np.ndarray, *, width: int, height: int) -> np.ndarray:
    """``rows`` (u, v, area, ...) less the discs cut by the image's border (their
    centroid is pulled inwards): NaN where the disc's radius reaches past the edge."""
    radius = np.sqrt(np.nan_to_num(rows[..., 2], nan=0.0) / np.pi) + 1.0
    u, v = rows[..., 0], rows[..., 1]
    cut = (u < radius) | (v < radius) | (u > width - 1 - radius) | (v > height - 1 - radius)
    out = rows.copy()
    out[cut] = np.nan
    return out


def _fill_nan(p: np.ndarray) -> np.ndarray:
    """Linear interpolation across NaN runs (long gaps), nearest at the ends."""
    out = p.copy()
    ok = np.isfinite(p[:, 0])
    if ok.all() or not ok.any():
        return np.nan_to_num(out)
    idx = np.arange(len(p))
    for c in range(p.shape[1]):
        out[~ok, c] = np.interp(idx[~ok], idx[ok], p[ok, c])
    return out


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
