"""The tracker's fast paths give what the plain computations give, to the bit.

Detection from a decoded 4:2:0 frame's planes (:mod:`pipeline.track.yuv`: tabulated RGB,
candidate masks read only where a pixel's chroma may be a candidate) against detection
on the frame converted whole; the compiled fixed-object check against the offset-by-
offset computation it replaced; the first frame's exposure against OpenCV's HSV value.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.formats.video import iter_decoded, iter_frames
from pipeline.track import yuv
from pipeline.track.config import TrackConfig
from pipeline.track.detect import (
    ColourModel,
    _candidate_mask,
    candidate_bits,
    detect_markers,
    detect_markers_yuv,
)
from pipeline.track.distractors import (
    REACH_PX,
    STILL_OFFSETS_S,
    STILL_PX,
    STILL_SHARE,
    STILL_STEP_S,
    still_blobs,
)
from pipeline.track.run import EXPOSED_V, _groups, picture_exposure

from .conftest import REPO, SAMPLES

FOOTAGE = REPO.parent / "shared" / "footage"


def _models() -> list[ColourModel]:
    config = TrackConfig()
    return [
        ColourModel.from_rgb(
            str(rgb), rgb, hue_tol=config.hue_tol, sat_min=config.sat_min, val_min=config.val_min
        )
        for rgb in _groups(config)
    ]


@pytest.mark.parametrize(
    ("video", "frames"),
    [(SAMPLES / "walk_scuff.mp4", 40), (FOOTAGE / "foreign_treadmill_clutter.mp4", 25)],
)
def test_detection_from_planes_equals_detection_from_rgb(video, frames):
    """Every frame's candidate masks, and the refined discs of every colour, equal
    those found on the frame converted whole (``frame.to_ndarray(format="rgb24")``),
    at each reduction of the candidate search."""
    if not video.is_file():
        pytest.skip(f"{video} not present")
    models = _models()
    key = tuple((m.hue, m.hue_tol, m.sat_min, m.val_min) for m in models)
    readers = {}
    compared = 0
    for i, (_, frame) in enumerate(iter_decoded(video)):
        if i == frames:
            break
        if not readers:
            tabs = yuv.checked_tables(frame, key, lambda rgb: candidate_bits(rgb, models))
            assert tabs is not None  # an 8-bit 4:2:0 H.264 file is tabulated
            shape = (frame.height, frame.width)
            readers = {f: yuv.RgbReader(shape, tabs, f, len(models)) for f in (1, 2, 3)}
        rgb = frame.to_ndarray(format="rgb24")
        for f, reader in readers.items():
            small = cv2.resize(rgb, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_NEAREST)
            hsv = cv2.cvtColor(small, cv2.COLOR_RGB2HSV)
            masks = reader.masks(yuv.planes(frame))
            for j, model in enumerate(models):
                np.testing.assert_array_equal(masks[j], _candidate_mask(hsv, model))
            plain = detect_markers(rgb, models, min_area=6, factor=f)
            fast = detect_markers_yuv(reader, frame, models, min_area=6)
            assert plain.keys() == fast.keys()
            for name in plain:
                np.testing.assert_array_equal(fast[name], plain[name])
                compared += len(plain[name])
    assert compared > 3 * frames  # the discs were there to compare


def _still_plain(blobs: np.ndarray, *, fps: float) -> np.ndarray:
    """:func:`still_blobs` computed offset by offset over all frames at once."""
    n, k = blobs.shape[:2]
    step = max(1, round(STILL_STEP_S * fps))
    far = max(1, round(STILL_OFFSETS_S[-1] * fps))
    near_span = max(1, round(STILL_OFFSETS_S[0] * fps))
    radius = np.sqrt(np.nan_to_num(blobs[..., 2], nan=0.0) / np.pi) if blobs.shape[-1] > 2 else 0
    reach = np.maximum(REACH_PX, radius)
    present, put = np.zeros((n, k), int), np.zeros((n, k), int)
    reached = np.zeros((n, k, 2), int)
    t = np.arange(n)
    for o in range(step, far + 1, step):
        for side, off in enumerate((-o, o)):
            ok = (t + off >= 0) & (t + off < n)
            other = blobs[np.clip(t + off, 0, n - 1), :, :2]
            d = np.linalg.norm(blobs[:, :, None, :2] - other[:, None], axis=-1)
            nearest = np.min(np.where(np.isnan(d), np.inf, d), axis=2)
            here = ok[:, None] & (nearest <= reach)
            present += here
            put += here & (nearest <= STILL_PX)
            reached[..., side] = np.where(here & (nearest <= STILL_PX), o, reached[..., side])
    both = (reached >= near_span).all(axis=-1)
    share = put >= STILL_SHARE * np.maximum(present, 1)
    return both & share & (present > 0) & np.isfinite(blobs[..., 0])


@pytest.mark.parametrize("fps", [25.0, 30.0, 60.0, 120.0])
def test_still_blobs_equals_the_plain_computation(fps):
    """Fixed, jittering (0.3 to 3 px) and drifting blobs, a third of them unseen: the
    compiled check marks exactly the blobs the plain one does, with and without the
    area column (the reach from the blob's radius)."""
    rng = np.random.default_rng(4)
    marked = 0
    for _ in range(12):
        n, k = int(rng.integers(5, 240)), int(rng.integers(1, 7))
        blobs = np.full((n, k, 5), np.nan)
        jitter = rng.choice([0.0, 0.3, 1.0, 3.0], size=(1, k, 1))
        drift = rng.choice([0.0, 0.5], size=(1, k, 1)) * np.arange(n)[:, None, None]
        blobs[..., :2] = rng.uniform(0, 40, (k, 2)) + drift + jitter * rng.normal(size=(n, k, 2))
        blobs[..., 2] = rng.uniform(5, 300, (n, k))
        blobs[rng.random((n, k)) < 0.3] = np.nan
        for cols in (5, 2):
            fast = still_blobs(blobs[..., :cols], fps=fps)
            np.testing.assert_array_equal(fast, _still_plain(blobs[..., :cols], fps=fps))
            marked += int(fast.sum())
    assert marked > 0  # fixed blobs were there to find


def test_picture_exposure_is_the_first_frames_hsv_value():
    """The exposure from the first frame alone equals the 90th percentile of its OpenCV
    HSV value over :data:`EXPOSED_V`, at most 1 (the sample, and the foreign films
    where present)."""
    videos = [SAMPLES / "walk_scuff.mp4", *sorted(FOOTAGE.glob("*.mp4"))]
    for video in videos:
        _, first = next(iter_frames(video))
        value = cv2.cvtColor(first, cv2.COLOR_RGB2HSV)[..., 2]
        expected = min(1.0, float(np.percentile(value, 90)) / EXPOSED_V)
        assert picture_exposure(video) == expected, video
