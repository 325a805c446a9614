"""ArUco tags standing for markers: ids name them, centres are sub-pixel exact."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from pipeline.core.errors import BadInput
from pipeline.core.skeleton import MARKERS
from pipeline.formats.markers_io import MEASURED, read_markers
from pipeline.formats.video import VideoWriter
from pipeline.track import read_track_config, track_video
from pipeline.track.aruco import tag_centre

from .conftest import SAMPLES

TAG_PX = 28  # the tag's black square, px
QUIET_PX = 4  # its white margin
SCALE = 2  # the sample's truth drawn at twice its size: 1920x1080


def _tag_patch(tag_id: int) -> np.ndarray:
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    tag = cv2.aruco.generateImageMarker(dictionary, tag_id, TAG_PX)
    return cv2.copyMakeBorder(tag, *[QUIET_PX] * 4, cv2.BORDER_CONSTANT, value=255)


def _tag_video(path, truth, frames: int) -> np.ndarray:
    """Tags at the sample's true marker positions (x SCALE): returns where they are drawn
    ``(frames, 10, 2)`` px, NaN where the film hid the marker (such tags are not drawn)."""
    rng = np.random.default_rng(5)
    patches = [_tag_patch(i) for i in range(len(MARKERS))]
    centre = (patches[0].shape[0] - 1) / 2
    drawn = np.full((frames, len(MARKERS), 2), np.nan)
    with VideoWriter(path, width=1920, height=1080, fps=60.0, crf=14) as writer:
        for f in range(frames):
            image = np.clip(rng.normal(150, 3, (1080, 1920)), 0, 255).astype(np.uint8)
            for k, patch in enumerate(patches):
                if truth.status[f, k] != MEASURED:
                    continue
                u, v = SCALE * truth.uv_px[f, k]
                x0, y0 = int(np.floor(u - centre)), int(np.floor(v - centre))
                shift = np.float32([[1, 0, u - centre - x0], [0, 1, v - centre - y0]])
                size = patch.shape[0] + 1
                moved = cv2.warpAffine(
                    patch, shift, (size, size), flags=cv2.INTER_LINEAR, borderValue=255
                )
                image[y0 : y0 + size, x0 : x0 + size] = moved
                drawn[f, k] = u, v
            writer.write(np.repeat(image[..., None], 3, axis=-1))
    return drawn


def test_tag_centre_is_the_diagonals_crossing():
    quad = np.array([[0.0, 0.0], [4.0, 0.0], [3.0, 2.0], [1.0, 2.0]])
    # diagonals (0,0)-(3,2) and (4,0)-(1,2) cross at (2, 4/3), not at the corners' mean
    np.testing.assert_allclose(tag_centre(quad), [2.0, 4.0 / 3.0], atol=1e-12)


def test_tagged_markers_are_named_by_id(tmp_path):
    truth = read_markers(SAMPLES / "walk_clean_truth.csv")
    drawn = _tag_video(tmp_path / "tags.mp4", truth, frames=90)
    ids = "\n".join(f"{name} = {k}" for k, name in enumerate(MARKERS))
    (tmp_path / "tags.toml").write_text(
        f'[aruco]\ndictionary = "DICT_4X4_50"\n[aruco.ids]\n{ids}\n'
    )
    config = read_track_config(tmp_path / "tags.toml")
    px = json.loads((SAMPLES / "walk_clean_film.json").read_text())["px_per_m"]
    track_video(
        tmp_path / "tags.mp4", tmp_path / "out", config=config, px_per_m=SCALE * px, overlay=False
    )
    got = read_markers(tmp_path / "out" / "markers.csv")
    measured = (got.status == MEASURED) & np.isfinite(drawn[..., 0])
    assert measured.sum() >= 0.8 * np.isfinite(drawn[..., 0]).sum()
    err = np.linalg.norm(got.uv_px - drawn, axis=-1)[measured]
    # identity: a tag's id is its name, so no point is ever near another marker
    assert err.max() < 2.0
    assert np.sqrt(np.mean(err**2)) < 0.3


def test_bad_aruco_config(tmp_path):
    bad = {
        "dict.toml": '[aruco]\ndictionary = "DICT_9X9_1"\n[aruco.ids]\nknee_l = 1\n',
        "name.toml": "[aruco.ids]\nelbow = 1\n",
        "twice.toml": "[aruco.ids]\nknee_l = 1\nknee_r = 1\n",
        "key.toml": "[aruco]\nsize = 3\n",
    }
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(BadInput, match=r"(?i)aruco"):
            read_track_config(tmp_path / name)
