"""What the studio opens: a run folder, a video (tracked on opening) or a motion CSV."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.core.errors import BadInput
from pipeline.core.motion import Motion
from pipeline.formats.calibration_io import Lens
from pipeline.formats.markers_io import MarkerTable, read_markers
from pipeline.formats.motion_io import read_motion, read_sidecar
from pipeline.formats.tomlio import read_json

from .state import EDIT_KEYS, Settings

#: Smallest size of the tracked overlay's dots, lines and names (1: a 960-px frame's).
MIN_OVERLAY_SCALE = 0.6
#: Suffixes opened as videos (as ``rotosynth batch`` finds them).
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".m4v", ".webm")


@dataclass(frozen=True, eq=False)
class Source:
    """An opened source.

    ``motion`` is the captured motion the edits start from; ``motion_path`` the file it
    was read from (what ``rotosynth edit`` would take; None for a video tracked in
    memory); ``video`` the source footage and ``markers`` its tracked markers (in the
    video's pixels), each None when there is none; ``settings`` the edit a run folder
    was made with (defaults otherwise); ``model_path`` a run folder's ``model.json``
    (what the synthesis tasks solve on without ``--set model=``), None without one.
    """

    path: Path
    kind: str
    motion: Motion
    motion_path: Path | None = None
    video: Path | None = None
    markers: MarkerTable | None = None
    settings: Settings = field(default_factory=Settings)
    model_path: Path | None = None

    @property
    def n_frames(self) -> int:
        return self.motion.n_frames

    def solver(self, **options):
        """A :class:`studio.worker.Worker` solving this source's edits and tasks."""
        from .worker import Worker

        model = str(self.model_path) if self.model_path else None
        where = str(self.motion_path or self.path)
        return Worker(self.motion, where=where, model_path=model, **options)


def _run_video(folder: Path) -> Path | None:
    """The footage a run folder was made from (``run_report.json``'s input), if it is a
    video that is still there (as given, or beside the folder)."""
    report = folder / "run_report.json"
    if not report.is_file():
        return None
    try:
        given = Path(read_json(report, what="run report")["input"])
    except (BadInput, KeyError, TypeError):
        raise BadInput(f"{report}: not a run report (no input)") from None
    if given.suffix.lower() not in VIDEO_SUFFIXES:
        return None
    for path in (given, folder.parent / given.name, folder / given.name):
        if path.is_file():
            return path
    return None


def _run_settings(motion_csv: Path) -> Settings:
    """The edit recorded in a run's ``edited.json`` (``source.edited``), else defaults;
    bounded by the run's ``model.json`` where the run's edit was (``run_report.json``)."""
    run = motion_csv.parent.parent
    values = {}
    try:
        edits = read_sidecar(run / "edited.json")["source"]["edited"]
    except (BadInput, KeyError, TypeError):
        edits = {}
    keep = {"clearance_m": "clearance", "step_length_scale": "step_length_scale"}
    keep["rate_scale"] = "rate_scale"
    if isinstance(edits, dict):
        values = {ours: edits[key] for key, ours in keep.items() if edits.get(key) is not None}
        if edits.get("plant_feet") and edits.get("step_length_scale", 1.0) == 1.0:
            values["plant_feet"] = True
    try:
        bounded = read_json(run / "run_report.json", what="run report")["models"]["edit"]
    except (BadInput, KeyError, TypeError):
        bounded = None
    if isinstance(bounded, dict) and bounded.get("bounds_from") == "model":
        model = run / str(bounded.get("model", "model.json"))
        if model.is_file():
            values["model"] = str(model)
    return Settings(**{k: v for k, v in values.items() if k in EDIT_KEYS})


def _open_run(folder: Path) -> Source:
    for stage in ("track", "import"):
        motion_csv = folder / stage / "motion.csv"
        if motion_csv.is_file():
            break
    else:
        raise BadInput(f"{folder}: not a run folder (no track/motion.csv or import/motion.csv)")
    markers_csv = folder / stage / "markers.csv"
    video = _run_video(folder) if stage == "track" else None
    markers = read_markers(markers_csv) if video is not None and markers_csv.is_file() else None
    return Source(
        path=folder,
        kind="run",
        motion=read_motion(motion_csv),
        motion_path=motion_csv,
        video=video,
        markers=markers,
        settings=_run_settings(motion_csv),
        model_path=folder / "model.json" if (folder / "model.json").is_file() else None,
    )


def open_source(
    path: str | Path,
    *,
    height_m: float | None = None,
    px_per_m: float | None = None,
    lens: Lens | None = None,
) -> Source:
    """Open ``path``: a run folder (``rotosynth run``'s output), a video or a motion CSV.

    A video is tracked on opening (in memory), scaled by the subject's ``height_m`` or a
    calibration's ``px_per_m`` (and ``lens``), as ``rotosynth track`` does.

    Raises
    ------
    BadInput
        A missing or unreadable source, or a video without a scale.
    """
    path = Path(path)
    if path.is_dir():
        return _open_run(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return Source(path=path, kind="motion", motion=read_motion(path), motion_path=path)
    if suffix in VIDEO_SUFFIXES:
        if height_m is None and px_per_m is None:
            raise BadInput(
                f"{path}: a video is tracked on opening: give the subject's height "
                "(--height-m H) or --calibration FILE"
            )
        from pipeline.track import track

        tracked = track(path, height_m=height_m, px_per_m=px_per_m, lens=lens)
        return Source(
            path=path, kind="video", motion=tracked.motion, video=path, markers=tracked.markers
        )
    if not path.exists():
        raise BadInput(f"{path}: no such file or folder")
    raise BadInput(
        f"{path}: not a run folder, a video ({' '.join(VIDEO_SUFFIXES)}) or a motion .csv"
    )


class VideoFrames:
    """The source video's frames by index, decoded once in order and kept (RGB uint8),
    scaled down to at most ``max_width`` px (None: as decoded) and, for a long clip,
    further so that all of them fit in ``budget_bytes``.

    ``scale`` is the factor from the video's pixels to the kept frames' pixels.
    """

    def __init__(
        self, path: str | Path, *, max_width: int | None = None, budget_bytes: int = 400 << 20
    ) -> None:
        from pipeline.formats.video import expected_frames, probe_video

        meta = probe_video(path)
        self.path = Path(path)
        w, h = meta["width"] // 2 * 2, meta["height"] // 2 * 2
        n = max(1, expected_frames(meta))
        scale = 1.0 if max_width is None else min(1.0, max_width / w)
        scale = min(scale, np.sqrt(budget_bytes / (3.0 * w * h * n)))
        self.scale = float(scale)
        self.size = (max(2, int(w * scale) // 2 * 2), max(2, int(h * scale) // 2 * 2))
        self._crop = (w, h)
        self._frames: list[np.ndarray] = []
        self._decoder = None
        self.exhausted = False

    def __getitem__(self, k: int) -> np.ndarray:
        """Frame ``k`` (the last one for ``k`` past the end), ``(h, w, 3)`` uint8 RGB."""

        from pipeline.formats.video import iter_frames

        if self._decoder is None and not self.exhausted:
            self._decoder = iter_frames(self.path)
        while len(self._frames) <= k and not self.exhausted:
            try:
                _, frame = next(self._decoder)
            except StopIteration:
                self.exhausted, self._decoder = True, None
                break
            w, h = self._crop
            frame = np.ascontiguousarray(frame[:h, :w])
            if self.size != (w, h):
                frame = shrink(frame, self.size)
            self._frames.append(frame)
        if not self._frames:
            raise BadInput(f"{self.path}: the video has no frames")
        return self._frames[min(k, len(self._frames) - 1)]


def shrink(image: np.ndarray, size) -> np.ndarray:
    """``image`` scaled down to ``size`` (w, h): by the whole factor first as block means
    (OpenCV's area filter, fast at a whole factor, slow at any other), then bilinear."""
    import cv2

    h, w = image.shape[:2]
    k = int(min(w / size[0], h / size[1]))
    if k >= 2:
        block = np.ascontiguousarray(image[: h // k * k, : w // k * k])
        image = cv2.resize(block, (w // k, h // k), interpolation=cv2.INTER_AREA)
    if image.shape[1::-1] != tuple(size):
        image = cv2.resize(image, tuple(size), interpolation=cv2.INTER_LINEAR)
    return image


def source_frame(source: Source, frames: VideoFrames, k: int) -> np.ndarray | None:
    """Frame ``k`` of the source footage with the tracked markers drawn on (a new
    array), or None without footage."""
    if source.video is None:
        return None
    image = np.array(frames[k])
    if source.markers is not None and k < len(source.markers.time_s):
        from pipeline.track.overlay import draw_overlay

        s = frames.scale
        draw_overlay(
            image,
            source.markers.uv_px[k] * s + 0.5 * (s - 1),
            source.markers.status[k],
            source.markers.names,
            # drawn at least at 0.6 of its 960-px size: small frames keep legible dots
            scale=max(max(frames.size) / 960.0, MIN_OVERLAY_SCALE),
        )
    return image
