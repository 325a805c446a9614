"""Tracking a side-view marker video: markers, motion and a report in memory
(:func:`track`), or written to a folder (:func:`track_video`, ``rotosynth track``).

Frames are processed as they are decoded (memory does not grow with the video's
length: per frame only the labelled marker positions are kept).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, replace

import numpy as np

from ..core.errors import BadInput
from ..core.motion import Motion
from ..core.skeleton import MARKERS
from ..formats.calibration_io import Lens
from ..formats.markers_io import FILLED, MEASURED, MISSING, MarkerTable
from ..formats.video import probe_video
from .config import TrackConfig
from .detect import ColourModel
from .label import label_clip
from .outputs import track_report, write_track
from .parallax import far_side
from .postprocess import drop_jumps, fill_gaps
from .rigid_fill import drop_off_shape, fill_from_skeleton
from .streaks import remeasure_streaks
from .stream import detect_video
from .world import MIN_IN_VIEW_FRAMES, geometry_px, in_view_span, tracked_motion, world_frame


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
    known = np.asarray(tag_rows)
    _refuse_unlabelled(video, len(times), known, dets, groups)
    times, retimed = _increasing_times(np.asarray(times), meta["fps"])
    fps = 1.0 / np.median(np.diff(times)) if len(times) > 1 else (meta["fps"] or 30.0)
    t1 = time.perf_counter()
    labels = label_clip(
        dets,
        {str(rgb): names for rgb, names in groups.items()},
        markers=MARKERS,
        fps=fps,
        known=known,
    )
    # a fast leg marker's streak, measured at its middle (its frames decoded again)
    legs = [[MARKERS.index(m) for m in names] for names in groups.values()]
    legs = [g for g in legs if not {MARKERS.index("hip"), MARKERS.index("shoulder")} & set(g)]
    streak_rows, n_streaks = remeasure_streaks(video, labels.rows, legs)
    labels = replace(labels, rows=streak_rows)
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
            "times": (retimed, fps),
            "exposure": exposure,
            "streaks": n_streaks,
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


#: a file's frame times off a constant rate by less than this share of a frame are
#: that rate's times rounded (a container's millisecond clock: WebM, Matroska, AVI)
ROUNDED_SHARE = 0.1


def _increasing_times(times: np.ndarray, nominal_fps: float | None) -> tuple[np.ndarray, str]:
    """The frames' times ``(n,)`` s, and what was done to them (``""``: kept).

    A file whose timestamps do not increase (a damaged or badly muxed container) is
    timed by its frame rate (the stream's nominal one, else its frames' median step):
    ``"rebuilt"``. Times within ``ROUNDED_SHARE`` of a frame of a constant rate are that
    rate's, rounded by the container's clock (1/60 s written as 16 or 17 ms): they are
    put back on it, ``"rounded"``, so that derivatives see no rounding jitter; a real
    variable rate or a dropped frame stays as the file has it."""
    if len(times) < 2:
        return times, ""
    steps = np.diff(times)
    if not (steps > 0).all():
        steps = steps[steps > 0]
        fps = nominal_fps or (1.0 / float(np.median(steps)) if len(steps) else 30.0)
        return np.arange(len(times)) / fps, "rebuilt"
    k = np.arange(len(times), dtype=float)
    # the stream's nominal rate first (exact), else the times' own
    rates = ([1.0 / nominal_fps] if nominal_fps else []) + [float(np.polyfit(k, times, 1)[0])]
    for step in rates:
        start = float(np.median(times - step * k))
        off = np.abs(times - (start + step * k)).max()
        if off < ROUNDED_SHARE * step:
            return (times, "") if off < 1e-9 else (start + step * k, "rounded")
    return times, ""


def _refuse_unlabelled(video, n_frames: int, known: np.ndarray, dets: dict, groups) -> None:
    """Refuse, before labelling, a clip too short to track, one with no marker of the
    configured colours or tags, and one whose colours are seen in too few frames."""
    if n_frames < MIN_IN_VIEW_FRAMES:
        raise BadInput(
            f"{video}: the video has {n_frames} frame(s); tracking needs at least "
            f"{MIN_IN_VIEW_FRAMES} with the whole body in view"
        )
    if not np.isfinite(known[..., 0]).any() and not any(len(d) for f in dets.values() for d in f):
        raise BadInput(f"{video}: no markers of the configured colours (or tags) found")
    _refuse_rarely_found(
        video,
        {
            name: np.mean([len(d) > 0 for d in dets[str(rgb)]])
            for rgb, names in groups.items()
            for name in names
        },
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
    lens: Lens | None = None,
    parallax: tuple[float, float] | None = None,
    near_side: str | None = None,
    progress=None,
) -> TrackResult:
    """Track ``video``: markers, motion and the report, written nowhere.

    ``parallax``: ``(camera_distance_m, leg_separation_m)``, the camera's distance to
    the near markers' plane and how much farther the far leg's markers stand; the far
    leg's markers are then brought into the near plane (:mod:`.parallax`) before the
    angles. ``near_side``: the leg nearer the camera (default: the one hidden less).
    ``lens``: a calibration's lens (:func:`pipeline.formats.calibration_io.read_calibration`),
    whose distortion is taken out of the pixels before the world; None: none.
    """
    t_start = time.perf_counter()
    config = config or TrackConfig()
    time_s, uv_raw, info = label_video(video, config, progress=progress)
    uv, status, long_gaps = _cleaned_tracks(video, uv_raw, time_s, config)
    if near_side is None:
        far = far_side(status == MEASURED)
    else:
        far = "r" if near_side == "l" else "l"
    uv_geo = geometry_px(uv, lens=lens, parallax=parallax, far=far, video_meta=info["video"])
    xy, frame = world_frame(uv_geo, height_m=height_m, px_per_m=px_per_m)
    # the motion spans the frames with the whole body in view (a subject walking into
    # the picture, or out of it, is not extrapolated); markers.csv keeps every frame
    a, b = in_view_span(video, status, uv, width=info["video"]["width"])
    since_start = time_s - time_s[0]
    motion = tracked_motion(video, xy[a:b], since_start[a:b], config, frame)
    table = MarkerTable(
        names=MARKERS,
        frame=np.arange(len(time_s)),
        time_s=since_start,
        uv_px=np.where(status[..., None] == MISSING, np.nan, uv),
        xy_m=np.where(status[..., None] == MISSING, np.nan, xy),
        status=status,
    )
    labels, (retimed, fps) = info["labels"], info["times"]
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
        notes=(f"frame times not increasing in the file: timed at {fps:g} fps",)
        if retimed == "rebuilt"
        else (),
    )
    # the picture's exposure against a well-exposed one's (the colour value floor's scale)
    report["exposure"] = round(info["exposure"], 4)
    # how the frames were timed: as the file has them, put back on the rate its clock
    # rounded ("rounded"), or rebuilt from the rate ("rebuilt")
    report["frame_times"] = retimed or "as in the file"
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


def _off_border(rows: np.ndarray, *, width: int, height: int) -> np.ndarray:
    """``rows`` (u, v, area, ...) less the discs cut by the image's border (their
    centroid is pulled inwards): NaN where the disc's radius reaches past the edge."""
    radius = np.sqrt(np.nan_to_num(rows[..., 2], nan=0.0) / np.pi) + 1.0
    u, v = rows[..., 0], rows[..., 1]
    cut = (u < radius) | (v < radius) | (u > width - 1 - radius) | (v > height - 1 - radius)
    out = rows.copy()
    out[cut] = np.nan
    return out
