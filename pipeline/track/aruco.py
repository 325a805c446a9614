"""ArUco tags as markers: each tag's id names the marker it stands for (``cv2.aruco``).

A tag carries its identity, so tagged markers need no colour grouping or geometric
labelling: a tag's centre (the crossing of its diagonals, from sub-pixel refined
corners: the projected centre, also under perspective) is that marker's measurement.
"""

from __future__ import annotations

import cv2
import numpy as np


def dictionary_names() -> list[str]:
    """The predefined ArUco dictionaries OpenCV offers (``DICT_4X4_50``, ...)."""
    return sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))


def make_detector(dictionary: str) -> cv2.aruco.ArucoDetector:
    """A detector for ``dictionary`` with sub-pixel corner refinement.

    Raises ``ValueError`` for an unknown dictionary name.
    """
    if dictionary not in dictionary_names():
        raise ValueError(
            f"unknown ArUco dictionary {dictionary!r} (e.g. {', '.join(dictionary_names()[:3])})"
        )
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 3
    return cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), params
    )


def tag_centre(corners: np.ndarray) -> np.ndarray:
    """The crossing of a quadrilateral's diagonals: ``corners (4, 2)`` px -> ``(2,)`` px."""
    p0, p1, p2, p3 = np.asarray(corners, dtype=float)
    d1, d2 = p2 - p0, p3 - p1
    denom = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(denom) < 1e-9:
        return corners.mean(axis=0)
    s = ((p1[0] - p0[0]) * d2[1] - (p1[1] - p0[1]) * d2[0]) / denom
    return p0 + s * d1


def detect_tags(
    frame_rgb: np.ndarray, detector: cv2.aruco.ArucoDetector, names_by_id: dict[int, str]
) -> dict[str, np.ndarray]:
    """Tagged markers seen in one frame.

    Returns
    -------
    dict marker name -> (3,) float: ``u, v`` (px, pixel centres at integers) and the
    tag's area (px²). A tag id seen twice in the frame is left out (ambiguous).
    """
    gray = cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2GRAY)
    corners, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return {}
    ids = ids.ravel()
    out = {}
    for quad, tag in zip(corners, ids, strict=True):
        name = names_by_id.get(int(tag))
        if name is None or np.count_nonzero(ids == tag) > 1:
            continue
        quad = quad.reshape(4, 2)
        u, v = tag_centre(quad)
        out[name] = np.array([u, v, abs(cv2.contourArea(quad.astype(np.float32)))])
    return out
