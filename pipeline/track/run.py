"""Tracking a side-view marker video: markers, motion and a report in memory
(:func:`track`), or written to a folder (:func:`track_video`, ``rotosynth track``).

Frames are processed as they are decoded (memory does not grow with the video's
length: per frame only the labelled marker positions are kept).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from ..core.filters import lowpass_record, zero_lag_lowpass
from ..core.motion import Motion, estimate_skeleton, segment_angles
from ..core.phases import ContactRule, gait_events, gait_phases
from ..core.resample import fill_gaps as fill_series
from ..core.skeleton import MARKERS, Skeleton
from ..formats.markers_io import FILLED, MEASURED, MISSING, MarkerTable
from ..formats.video import probe_video
from .calibrate import undistort_pixels
from .config import TrackConfig
from .detect import ColourModel
from .label import label_clip
from .outputs import track_report, write_track
from .parallax import bring_into_near_plane, far_side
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
    # a darker picture renders its discs darker too: the value floor follows it
    exposure = picture_exposure(video)
    models = [
        ColourModel.from_rgb(
            str(rgb),
            rgb,
            hue_tol=config.hue_tol,
            sat_min=config.sat_min,
            val_min=config.val_min * exposure,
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

    per_colour = {str(rgb): len(names) for rgb, names in groups.items()}
    detect_video(video, config, models, collect, discs_per_colour=per_colour)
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
    times, rebuilt = _increasing_times(np.asarray(times), meta["fps"])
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
        times,
        uv,
        {
            "detect_s": t_detect,
            "label_s": t_label,
            "video": meta,
            "labels": labels,
            "times_rebuilt_fps": fps if rebuilt else None,
            "exposure": exposure,
        },
    )


#: the value (HSV V, 0..255) of the brightest tenth of a well-exposed picture: the
#: development films' (the samples' 255, the foreign films' 175-179); the colour
#: thresholds (``TrackConfig.val_min``) hold for such pictures
EXPOSED_V = 175.0


def picture_exposure(video) -> float:
    """How exposed ``video``'s first frame is against :data:`EXPOSED_V`: the value of
    its brightest tenth over it, at most 1 (an underexposed picture, below 1, has its
    discs' value floor lowered alike).

    Only that frame is decoded (one decoding thread: no frames queued ahead of it), and
    its HSV value is taken as the largest of R, G and B (what OpenCV's 8-bit HSV has).
    """
    import av

    try:
        with av.open(str(video)) as container:
            for frame in container.decode(container.streams.video[0]):
                value = frame.to_ndarray(format="rgb24").max(axis=2)
                return float(min(1.0, np.percentile(value, 90) / EXPOSED_V))
    except av.FFmpegError as exc:
        raise BadInput(f"{video}: corrupt video ({str(exc).splitlines()[0][:100]})") from None
    return 1.0


def _increasing_times(times: np.ndarray, nominal_fps: float | None) -> tuple[np.ndarray, bool]:
    """The frames' times ``(n,)`` s, and whether they were rebuilt: a file whose
    timestamps do not increase (a damaged or badly muxed container) is timed by its
    frame rate (the stream's nominal one, else its frames' median step)."""
    if len(times) < 2 or (np.diff(times) > 0).all():
        return times, False
    steps = np.diff(times)
    steps = steps[steps > 0]
    fps = nominal_fps or (1.0 / float(np.median(steps)) if len(steps) else 30.0)
    return np.arange(len(times)) / fps, True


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


@dataclass(frozen=True, eq=False)
class TrackResult:
    """What tracking a video gives, in memory (:func:`track`).

    ``markers``: the labelled, cleaned and gap-filled marker table; ``motion``: angles,
    hip, skeleton, contacts, phases and events; ``confidence``: ``(n_frames,
    n_markers)`` 0..1, how sure each measured label is (0 where not measured);
    ``report``: what ``track_report.json`` holds (less the writing's timings).
    """

    markers: MarkerTable
    motion: Motion
    confidence: np.ndarray
    report: dict


def track(
    video: str | os.PathLike,
    *,
    config: TrackConfig | None = None,
    height_m: float | None = None,
    px_per_m: float | None = None,
    lens: dict | None = None,
    parallax: tuple[float, float] | None = None,
    near_side: str | None = None,
    progress=None,
) -> TrackResult:
    """Track ``video``: markers, motion and the report, written nowhere.

    ``parallax``: ``(camera_distance_m, leg_separation_m)``, the camera's distance to
    the near markers' plane and how much farther the far leg's markers stand; the far
    leg's markers are then brought into the near plane (:mod:`.parallax`) before the
    angles. ``near_side``: the leg nearer the camera (default: the one hidden less).
    """
    t_start = time.perf_counter()
    config = config or TrackConfig()
    time_s, uv_raw, info = label_video(video, config, progress=progress)
    uv, status, long_gaps = _cleaned_tracks(video, uv_raw, time_s, config)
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
    xy, frame = _world(uv_geo, height_m=height_m, px_per_m=px_per_m)
    # the motion spans the frames with the whole body in view (a subject walking into
    # the picture, or out of it, is not extrapolated); markers.csv keeps every frame
    a, b = in_view_span(video, status, uv, width=info["video"]["width"])
    since_start = time_s - time_s[0]
    motion = _motion(video, xy[a:b], since_start[a:b], config, frame)
    table = MarkerTable(
        names=MARKERS,
        frame=np.arange(len(time_s)),
        time_s=since_start,
        uv_px=np.where(status[..., None] == MISSING, np.nan, uv),
        xy_m=np.where(status[..., None] == MISSING, np.nan, xy),
        status=status,
    )
    labels, rebuilt = info["labels"], info["times_rebuilt_fps"]
    confidence = np.where(
        status == MEASURED, 1.0 - np.exp(-np.nan_to_num(labels.margin, posinf=1e9) / 4.0), 0.0
    )
    report = track_report(
        video,
        table,
        motion,
        labels,
        frame=frame,
        time_span_s=(time_s[0], time_s[-1]),
        in_view=(a, b),
        far=far,
        parallax=parallax is not None,
        long_gaps=long_gaps,
        timings={
            "decode_detect": info["detect_s"],
            "label": info["label_s"],
            "total": time.perf_counter() - t_start,
        },
        notes=(f"frame times not increasing in the file: timed at {rebuilt:g} fps",)
        if rebuilt
        else (),
    )
    # the picture's exposure against a well-exposed one's (the colour value floor's scale)
    report["exposure"] = round(info["exposure"], 4)
    return TrackResult(markers=table, motion=motion, confidence=confidence, report=report)


def track_video(
    video: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    overlay: bool = True,
    progress=None,
    **options,
) -> dict:
    """Track ``video`` (:func:`track`, with its keyword ``options``) into ``out_dir``
    (:func:`.outputs.write_track`); returns the report (also ``track_report.json``)."""
    t_start = time.perf_counter()
    result = track(video, progress=progress, **options)
    return write_track(result, video, out_dir, overlay=overlay, t_start=t_start)


def _cleaned_tracks(video, uv_raw: np.ndarray, time_s: np.ndarray, config: TrackConfig):
    """Labelled detections ``(n, 10, c)`` -> marker pixels ``(n, 10, 2)`` with partly
    hidden discs, jumps and off-shape foot markers set aside and the gaps filled,
    their status ``(n, 10)`` and the gaps left open (per marker)."""
    n = len(time_s)
    # a disc much smaller than usual is partly hidden: its centroid is biased, so it
    # is dropped and filled from its neighbours like any short gap
    area = uv_raw[..., 2]
    found = np.isfinite(area).any(axis=0)  # (a marker never found has no usual area)
    typical = np.full(area.shape[1], np.nan)
    typical[found] = np.nanmedian(area[:, found], axis=0)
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
    return uv, status, long_gaps


#: the fewest frames of a whole body in view that make a motion (a stride's tenth)
MIN_IN_VIEW_FRAMES = 8
#: a marker first (or last) placed this share of the picture's width from its side
#: border was outside the picture before (or after), not hidden by the other leg
EDGE_SHARE = 0.125


def in_view_span(video, status: np.ndarray, uv: np.ndarray, *, width: int) -> tuple[int, int]:
    """The frames ``a:b`` with the whole body in the picture: from the first frame with
    every marker placed (seen, or filled between sightings) that walked in across a
    side border (first placed within :data:`EDGE_SHARE` of it) to the last of those
    that walk out. A marker hidden at the clip's start or end by the other leg, first
    placed inside the picture, does not shorten the span. ``BadInput`` when it holds
    too few frames."""
    n = len(status)
    a, b = 0, n
    near_edge = EDGE_SHARE * width

    def at_side_border(frame: int, i: int) -> bool:
        return not near_edge <= uv[frame, i, 0] <= width - 1 - near_edge

    for i in range(status.shape[1]):
        placed = np.flatnonzero(status[:, i] != MISSING)
        if not placed.size:
            continue
        first, last = int(placed[0]), int(placed[-1])
        if first > 0 and at_side_border(first, i):  # walked in
            a = max(a, first)
        if last < n - 1 and at_side_border(last, i):  # walks out
            b = min(b, last + 1)
    if b - a < MIN_IN_VIEW_FRAMES:
        raise BadInput(
            f"{video}: the whole body (all {len(MARKERS)} markers) is in the picture in "
            f"only {max(b - a, 0)} of {n} frames (at least {MIN_IN_VIEW_FRAMES} needed)"
        )
    return a, b


def _world(uv_geo: np.ndarray, *, height_m, px_per_m) -> tuple[np.ndarray, dict]:
    """Undistorted marker pixels ``(n, 10, 2)`` -> world points ``(n, 10, 2)`` m and the
    frame they were put in: ``px_per_m``, ``mirrored`` (walking right to left),
    ``ground`` (the floor's line in the image), ``skeleton_px``, ``from``."""
    pts_px = {m: uv_geo[:, i] for i, m in enumerate(MARKERS)}
    # walking direction from the feet: toe ahead of heel
    feet = [pts_px[f"toe_{s}"][:, 0] - pts_px[f"heel_{s}"][:, 0] for s in "lr"]
    mirrored = bool(np.nanmedian(np.concatenate(feet)) < 0)
    ground = ground_line(
        np.stack([pts_px[f"{p}_{s}"][:, 1] for p in ("heel", "toe") for s in "lr"]),
        np.stack([pts_px[f"{p}_{s}"][:, 0] for p in ("heel", "toe") for s in "lr"]),
        kinds=(0, 0, 1, 1),  # heels rest alike, and toes
        belt_kind=1,  # on a treadmill the toes give the floor's tilt
    )
    flat = to_world(uv_geo, px_per_m=1.0, ground=ground, mirrored=mirrored)
    sk_px = estimate_skeleton({m: _fill_nan(flat[:, i]) for i, m in enumerate(MARKERS)})
    # scale: given, or from the subject's height and the segments' median lengths in px
    if px_per_m is None:
        if height_m is None:
            raise BadInput("give the subject's height (--height-m) or a calibration file")
        px_per_m = sk_px.height_m / height_m
    frame = {
        "px_per_m": px_per_m,
        "mirrored": mirrored,
        "ground": ground,
        "skeleton_px": sk_px,
        "from": "height" if height_m is not None else "calibration",
    }
    return flat / px_per_m, frame


def _motion(video, xy: np.ndarray, time_s: np.ndarray, config: TrackConfig, frame) -> Motion:
    """World points ``(n, 10, 2)`` m -> the motion: smoothed angles and hip, the skeleton,
    contacts, phases and events."""
    points = {m: _fill_nan(xy[:, i]) for i, m in enumerate(MARKERS)}
    angles = segment_angles(points)
    hip = points["hip"]
    fps = 1.0 / np.median(np.diff(time_s))
    smoothing = None
    if len(time_s) > 15:
        angles = zero_lag_lowpass(angles, fps=fps, cutoff_hz=config.cutoff_hz)
        hip = zero_lag_lowpass(hip, fps=fps, cutoff_hz=config.cutoff_hz)
        # recorded so identification can filter its regressors the same way
        smoothing = lowpass_record(config.cutoff_hz)
    px_per_m, sk_px = frame["px_per_m"], frame["skeleton_px"]
    skeleton = Skeleton(
        {k: v / px_per_m for k, v in sk_px.segment_lengths_m.items()},
        tuple(v / px_per_m for v in sk_px.ankle_in_foot_m),
    )
    motion = Motion(time_s=time_s, hip_xy_m=hip, angles_rad=angles, skeleton=skeleton)
    # each sole point's contact from its own resting height (markers sit at different
    # heights on the shoe; the far foot rests higher in the image), and only while still
    rule = ContactRule(
        threshold_m=config.contact_threshold_m, heel_threshold_m=config.heel_contact_threshold_m
    )
    contact, phase = gait_phases(motion.points(), motion.time_s, rule=rule)
    calibration = {
        "px_per_m": px_per_m,
        "ground_v_px": list(frame["ground"]),
        "from": frame["from"],
    }
    return motion.with_(
        contact=contact,
        phase=phase,
        events=gait_events(motion.time_s, contact),
        source={"kind": "video", "path": str(video), "mirrored": frame["mirrored"]},
        extra={"calibration": calibration, **({"filter": smoothing} if smoothing else {})},
    )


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
    return np.nan_to_num(fill_series(p, np.arange(len(p)), kind="linear", min_known=1).values)
