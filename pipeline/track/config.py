"""Tracking configuration, read and validated once (TOML at the CLI edge)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from ..core.errors import BadInput
from ..core.skeleton import MARKER_COLOURS_RGB, MARKERS
from ..formats.tomlio import read_toml


@dataclass(frozen=True)
class TrackConfig:
    """How markers are found and motion is derived.

    ``colours`` maps each marker name to its RGB colour (markers sharing a colour are
    told apart by the skeleton's geometry). ``aruco_ids`` maps marker names to ArUco
    tag ids of ``aruco_dictionary``: those markers are found by their tags instead of
    their colours. ``cutoff_hz``: zero-lag 4th-order Butterworth low-pass of the
    angles; ``max_gap_s``: longest gap filled.
    """

    colours: dict = field(default_factory=lambda: dict(MARKER_COLOURS_RGB))
    hue_tol: float = 20.0
    sat_min: float = 90.0
    val_min: float = 50.0
    cutoff_hz: float = 6.0
    max_gap_s: float = 0.25
    contact_threshold_m: float = 0.02
    # the heel from its own resting height: about three times a tracked marker's noise
    # (0.5 px at ~200 px/m)
    heel_contact_threshold_m: float = 0.008
    min_area_px: int = 6
    min_visible_fraction: float = 0.6  # of a marker's usual blob area, else not measured
    aruco_dictionary: str = "DICT_4X4_50"
    aruco_ids: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [m for m in MARKERS if m not in self.colours]
        if missing:
            raise ValueError(f"no colour for marker(s) {', '.join(missing)}")
        for name, rgb in self.colours.items():
            if len(rgb) != 3 or not all(0 <= int(c) <= 255 for c in rgb):
                raise ValueError(f"colour of {name} must be three values 0-255")
        if not (0 < self.cutoff_hz < 100 and 0 < self.max_gap_s <= 5):
            raise ValueError("cutoff_hz in (0, 100), max_gap_s in (0, 5]")
        unknown = [m for m in self.aruco_ids if m not in MARKERS]
        if unknown:
            raise ValueError(f"aruco.ids: unknown marker(s) {', '.join(unknown)}")
        ids = list(self.aruco_ids.values())
        if not all(isinstance(i, int) and i >= 0 for i in ids) or len(set(ids)) < len(ids):
            raise ValueError("aruco.ids: tag ids must be distinct integers >= 0")
        if self.aruco_ids:
            from .aruco import make_detector

            make_detector(self.aruco_dictionary)  # raises for an unknown dictionary


#: the configuration's numbers
_NUMBERS = (
    "hue_tol",
    "sat_min",
    "val_min",
    "cutoff_hz",
    "max_gap_s",
    "contact_threshold_m",
    "heel_contact_threshold_m",
    "min_area_px",
    "min_visible_fraction",
)


def read_track_config(path: str | os.PathLike | None) -> TrackConfig:
    """A :class:`TrackConfig` from TOML (``[colours] knee_l = [0, 200, 60]`` etc.;
    ``[aruco] dictionary = "DICT_4X4_50"`` with ``[aruco.ids] knee_l = 3`` etc.)."""
    if path is None:
        return TrackConfig()
    doc = read_toml(path, what="config")
    known = {"colours", "aruco", *_NUMBERS}
    unknown = set(doc) - known
    if unknown:
        raise BadInput(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    colours = dict(MARKER_COLOURS_RGB)
    extra = doc.pop("colours", {})
    if not isinstance(extra, dict):
        raise BadInput(f"{path}: [colours] must be a table")
    for name, rgb in extra.items():
        if name not in MARKERS:
            raise BadInput(f"{path}: colours.{name}: unknown marker")
        colours[name] = tuple(rgb) if isinstance(rgb, list) else rgb
    aruco = doc.pop("aruco", {})
    if not isinstance(aruco, dict) or set(aruco) - {"dictionary", "ids"}:
        raise BadInput(f'{path}: [aruco] holds only dictionary = "DICT_..." and [aruco.ids]')
    if not isinstance(aruco.get("ids", {}), dict):
        raise BadInput(f"{path}: [aruco.ids] must be a table of marker = tag id")
    if "dictionary" in aruco:
        doc["aruco_dictionary"] = aruco["dictionary"]
    doc["aruco_ids"] = dict(aruco.get("ids", {}))
    for key, value in doc.items():
        if key in _NUMBERS and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise BadInput(f"{path}: {key} must be a number, got {value!r}")
    if not isinstance(doc.get("min_area_px", 0), int):
        raise BadInput(f"{path}: min_area_px must be a whole number of pixels")
    try:
        return TrackConfig(colours=colours, **doc)
    except (TypeError, ValueError) as exc:
        raise BadInput(f"{path}: {exc}") from None
