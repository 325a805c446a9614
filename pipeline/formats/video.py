"""H.264 MP4 in and out with PyAV; encoding runs in a thread, overlapped with rendering."""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..core.errors import BadInput
from .atomic import atomic_paths

#: x264 threads per writer; 0 lets x264 choose. ``rotosynth batch`` gives its workers 1
#: (through the environment) so that parallel clips do not oversubscribe the cores.
ENCODER_THREADS_ENV = "ROTOSYNTH_ENCODER_THREADS"


#: full-range (JPEG) chroma -> BT.601 video range (16..240)
_CHROMA_TO_VIDEO = np.clip(np.rint(128 + (np.arange(256) - 128) * 224 / 255), 16, 240).astype(
    np.uint8
)


def rgb_to_i420(frame_rgb: np.ndarray) -> np.ndarray:
    """``(h, w, 3)`` uint8 RGB (even ``h``, ``w``) to I420 ``(h * 3 // 2, w)`` uint8.

    BT.601 video range, each chroma sample that of its 2x2 block's mean colour
    (centred, as swscale reads yuv420p back: colour-weighted centres do not slip);
    ~3x faster than swscale's own conversion, with no GIL held.
    """
    import cv2

    h, w = frame_rgb.shape[:2]
    out = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2YUV_I420)  # its luma; chroma replaced
    block = cv2.resize(frame_rgb, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    ycrcb = cv2.LUT(cv2.cvtColor(block, cv2.COLOR_RGB2YCrCb), _CHROMA_TO_VIDEO)
    # the planes follow each other in memory (a frame height not a multiple of 4 starts
    # a chroma plane inside a row of ``w``)
    flat, quarter = out.reshape(-1), (h // 2) * (w // 2)
    flat[h * w : h * w + quarter] = ycrcb[..., 2].reshape(-1)
    flat[h * w + quarter :] = ycrcb[..., 1].reshape(-1)
    return out


class VideoWriter:
    """Encode RGB frames to an H.264 MP4 (yuv420p) in a background thread.

    The file appears at ``path`` only when the writer is closed without error.

    Parameters
    ----------
    path : output ``.mp4``
    width, height : int, even
    fps : float
    crf : int
        x264 constant rate factor (lower = better quality, larger file).
    preset : str
        x264 speed preset; ``superfast`` keeps encoding under the render time.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        width: int,
        height: int,
        fps: float,
        crf: int = 20,
        preset: str = "superfast",
        queue_size: int = 16,
    ) -> None:
        if width % 2 or height % 2:
            raise BadInput(f"H.264 needs an even frame size, got {width}x{height}")
        self.path = Path(path)
        self._atomic = atomic_paths(self.path)
        (self._tmp,) = self._atomic.__enter__()
        import av

        self._container = av.open(str(self._tmp), mode="w", format="mp4")
        rate = Fraction(fps).limit_denominator(1001)
        stream = self._container.add_stream("libx264", rate=rate)
        stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
        stream.options = {"crf": str(crf), "preset": preset}
        stream.codec_context.thread_count = int(os.environ.get(ENCODER_THREADS_ENV, "0") or 0)
        self._stream = stream
        self._queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._encode_loop, daemon=True)
        self._thread.start()
        self.frames_written = 0

    def _encode_loop(self) -> None:
        import av

        try:
            while (frame := self._queue.get()) is not None:
                if frame.ndim == 3:
                    frame = rgb_to_i420(frame)
                vf = av.VideoFrame.from_ndarray(frame, format="yuv420p")
                for packet in self._stream.encode(vf):
                    self._container.mux(packet)
            for packet in self._stream.encode():
                self._container.mux(packet)
        except BaseException as exc:  # re-raised in the caller's thread
            self._error = exc
            while self._queue.get() is not None:
                pass

    def write(self, frame_rgb: np.ndarray) -> None:
        """Queue one ``(height, width, 3)`` uint8 RGB or ``(height * 3 // 2, width)`` I420 frame."""
        if self._error is not None:
            raise self._error
        self._queue.put(np.ascontiguousarray(frame_rgb, dtype=np.uint8))
        self.frames_written += 1

    def close(self, *, discard: bool = False) -> None:
        """Flush and finish the file (``discard``: drop it, leaving nothing behind)."""
        self._queue.put(None)
        self._thread.join()
        self._container.close()
        err = self._error or (RuntimeError("discarded") if discard else None)
        if err is None:
            self._atomic.__exit__(None, None, None)
        else:
            self._atomic.__exit__(type(err), err, None)
            if not discard:
                raise err

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(discard=exc_type is not None)


class PngWriter:
    """Write frames as ``frame_00000.png``... into a folder, encoded in a background thread.

    The frames go to a hidden sibling folder first; on :meth:`close` it replaces
    ``folder`` (an earlier set of frames there is removed), so an interrupted clip
    leaves the old folder as it was and no half-written PNG.
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        import tempfile
        from concurrent.futures import ThreadPoolExecutor

        self.folder = Path(folder)
        self.folder.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.folder.name}.", dir=self.folder.parent))
        self._pool = ThreadPoolExecutor(max_workers=1)
        self._pending: list = []
        self.frames_written = 0

    def write(self, frame_rgb: np.ndarray) -> None:
        """Queue one ``(height, width, 3)`` uint8 RGB frame."""
        import cv2

        path = self._tmp / f"frame_{self.frames_written:05d}.png"
        bgr = np.ascontiguousarray(frame_rgb[..., ::-1])
        self._pending.append(self._pool.submit(cv2.imwrite, str(path), bgr))
        self.frames_written += 1
        if len(self._pending) > 8:
            if not self._pending.pop(0).result():
                raise OSError(f"{self.folder}: could not write a PNG frame")

    def close(self, *, discard: bool = False) -> None:
        """Finish the frames and move them into place (``discard``: drop them)."""
        import shutil

        self._pool.shutdown(wait=True)
        ok = all(f.result() for f in self._pending)
        if discard or not ok:
            shutil.rmtree(self._tmp, ignore_errors=True)
            if not discard:
                raise OSError(f"{self.folder}: could not write a PNG frame")
            return
        if self.folder.exists():
            old = self.folder.with_name(f".{self.folder.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            self.folder.rename(old)
            self._tmp.rename(self.folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            self._tmp.rename(self.folder)

    def __enter__(self) -> PngWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(discard=exc_type is not None)


def probe_video(path: str | os.PathLike) -> dict:
    """Width, height, frame rate, frame count (estimate) and duration of a video file."""
    import av

    p = Path(path)
    if not p.is_file():
        raise BadInput(f"{path}: no such file")
    try:
        with av.open(str(p)) as container:
            if not container.streams.video:
                raise BadInput(f"{path}: holds no video stream")
            s = container.streams.video[0]
            rate = float(s.average_rate or s.guessed_rate or 0) or None
            duration = float(s.duration * s.time_base) if s.duration else None
            turns = _quarter_turns(next(container.decode(s), None))
            width, height = s.codec_context.width, s.codec_context.height
            return {
                # as shown: a phone's portrait film is stored on its side
                "width": height if turns % 2 else width,
                "height": width if turns % 2 else height,
                "fps": rate,
                "frames": int(s.frames) or None,
                "duration_s": duration,
                "codec": s.codec_context.name,
                "rotation_deg": 90 * turns,
            }
    except BadInput:
        raise
    except Exception as exc:
        raise BadInput(f"{path}: not a readable video ({str(exc).splitlines()[0][:100]})") from None


def _quarter_turns(frame) -> int:
    """Counter-clockwise quarter turns that show a decoded frame upright (its display
    matrix, as a phone writes for a film held in portrait), 0..3; 0 without a frame."""
    rotation = getattr(frame, "rotation", 0) or 0
    return round(rotation / 90.0) % 4


def expected_frames(meta: dict) -> int:
    """The frame count a :func:`probe_video` result promises (0 when it cannot tell)."""
    return meta["frames"] or int((meta["duration_s"] or 0) * (meta["fps"] or 0))


def iter_frames(path: str | os.PathLike) -> Iterator[tuple[float, np.ndarray]]:
    """Decode a video: ``(time_s, (height, width, 3) uint8 RGB)`` per frame, as decoded.

    Times come from the stream's timestamps, relative to the first frame.
    """
    for t, frame in iter_decoded(path):
        yield t, frame.to_ndarray(format="rgb24")


def iter_decoded(path: str | os.PathLike) -> Iterator[tuple[float, object]]:
    """Decode a video: ``(time_s, av.VideoFrame)`` per frame, not yet converted to RGB;
    a frame stored on its side (a display rotation) turned upright, as RGB.

    For callers that convert in worker threads (``frame.to_ndarray(format="rgb24")``
    releases the GIL); times as in :func:`iter_frames`.
    """
    import av

    probe_video(path)
    t0 = None
    try:
        with av.open(str(path)) as container:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            for index, frame in enumerate(container.decode(stream)):
                t = (
                    float(frame.time)
                    if frame.time is not None
                    else index / float(stream.average_rate or 30)
                )
                t0 = t if t0 is None else t0
                turns = _quarter_turns(frame)
                if turns:
                    upright = np.rot90(frame.to_ndarray(format="rgb24"), k=turns)
                    frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(upright), "rgb24")
                yield t - t0, frame
    except av.FFmpegError as exc:
        raise BadInput(f"{path}: corrupt video ({str(exc).splitlines()[0][:100]})") from None
    if t0 is None:
        raise BadInput(f"{path}: the video has no frames")
