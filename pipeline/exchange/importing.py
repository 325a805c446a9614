"""``rotosynth import FILE -o DIR [--map MAP.toml]``: lab marker files to the tracker's outputs.

Two ways from 3-D markers to the sagittal biped:

* the **built-in OpenSim gait map** (:mod:`pipeline.reference`): the OpenSim gait
  marker set (``R.ASIS``, ``L.Thigh.Upper``, ``R.Heel``…) with functional hip, knee and
  ankle centres from the pelvis and segment clusters;
* a **mapping TOML** for any other marker set: each biped marker is one source
  label or the mean of several::

      [markers]
      shoulder = ["LSHO", "RSHO"]
      hip = ["LASI", "RASI", "LPSI", "RPSI"]
      knee_l = "LKNE"
      ...                      # all ten of DESIGN.md's markers

      [plane]                  # optional
      up = "z"                 # the lab's vertical axis (default: found from the data)

The sagittal plane is spanned by the vertical and the walking direction (the hip's
travel, or the heel→toe direction on a treadmill). Gaps are filled by a spline and
flagged ``ok = 0`` in ``markers.csv``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..errors import BadInput
from ..markers_io import FILLED, MEASURED, MarkerTable, write_markers
from ..motion import Motion, estimate_skeleton, segment_angles
from ..motion_io import write_motion
from ..reference import (
    CLUSTERS,
    PELVIS,
    SIDE_PREFIX,
    fill_gaps,
    grounded_motion,
    reference_motion,
)
from ..skeleton import MARKERS, SIDES
from ..tomlio import read_toml
from ..trc import TrcData, write_trc
from .labread import read_marker_file
from .plugin_gait import (
    LEGS,
    SHOULDERS,
    is_plugin_gait_set,
    plugin_gait_points_m,
    upright_shoulder,
    used_markers,
)

_AXES = {"x": 0, "y": 1, "z": 2}


def read_marker_map(path: str | os.PathLike) -> tuple[dict[str, tuple[str, ...]], str | None]:
    """``(biped marker -> source labels, up axis or None)`` from a mapping TOML."""
    doc = read_toml(path, what="map")
    table = doc.get("markers")
    if not isinstance(table, dict):
        raise BadInput(f"{path}: needs a [markers] table")
    missing = [m for m in MARKERS if m not in table]
    if missing:
        raise BadInput(f"{path}: [markers] lacks {', '.join(missing)}")
    mapping = {}
    for name in MARKERS:
        labels = table[name]
        labels = (labels,) if isinstance(labels, str) else tuple(labels)
        if not labels or not all(isinstance(x, str) and x for x in labels):
            raise BadInput(f"{path}: [markers] {name} must be a label or a list of labels")
        mapping[name] = labels
    up = doc.get("plane", {}).get("up")
    if up is not None and up not in _AXES:
        raise BadInput(f"{path}: [plane] up must be x, y or z, got {up!r}")
    return mapping, up


def is_opensim_gait_set(names) -> bool:
    needed = [*PELVIS] + ["R." + m for c in CLUSTERS.values() for m in c]
    return all(n in names for n in needed)


def sagittal_plane(points3: dict[str, np.ndarray], *, up: str | None) -> tuple[np.ndarray, ...]:
    """Unit ``(forward, up)`` vectors, ``(3,)`` each, of the plane the subject walks in."""
    if up is None:
        # the lab axis along which the body stands: shoulder above the feet
        tall = np.nanmean(points3["shoulder"] - 0.5 * (points3["toe_l"] + points3["toe_r"]), 0)
        k = int(np.argmax(np.abs(tall)))
        up_v = np.zeros(3)
        up_v[k] = np.sign(tall[k])
    else:
        up_v = np.eye(3)[_AXES[up]]
    hip = points3["hip"]
    travel = hip[np.isfinite(hip).all(1)]
    direction = travel[-1] - travel[0] if len(travel) > 1 else np.zeros(3)
    direction = direction - up_v * (direction @ up_v)
    if np.linalg.norm(direction) < 0.5:  # on a treadmill: the way the feet point
        foot = np.nanmean(
            np.concatenate([points3[f"toe_{s}"] - points3[f"heel_{s}"] for s in SIDES]), 0
        )
        direction = foot - up_v * (foot @ up_v)
    norm = np.linalg.norm(direction)
    if not norm > 1e-9:
        raise BadInput("cannot find the walking direction (no hip travel and no foot direction)")
    return direction / norm, up_v


def planar_motion(
    points: dict[str, np.ndarray], time_s: np.ndarray, *, source: dict, extra: dict
) -> Motion:
    """The biped fitted to sagittal marker points, standing on y = 0, with its phases.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        The ten markers of DESIGN.md.
    time_s : (n_frames,) float, s
    """
    return grounded_motion(
        np.asarray(time_s, float) - time_s[0],
        points["hip"],
        segment_angles(points),
        estimate_skeleton(points),
        source=source,
        extra=extra,
    )


def mapped_motion(trc: TrcData, mapping: dict, *, up: str | None, source_path: str) -> Motion:
    """The sagittal biped from markers mapped by ``mapping`` (see the module doc)."""
    unknown = sorted({lb for labels in mapping.values() for lb in labels} - set(trc.names))
    if unknown:
        raise BadInput(
            f"{source_path}: the map names markers not in the file: {', '.join(unknown)}"
        )
    used = {lb for labels in mapping.values() for lb in labels}
    xyz, gap = fill_gaps(
        trc.in_metres(), trc.time_s, names=trc.names, required=used, where=source_path
    )
    index = {n: i for i, n in enumerate(trc.names)}
    points3 = {
        name: np.mean([xyz[:, index[lb]] for lb in labels], axis=0)
        for name, labels in mapping.items()
    }
    filled = {
        name: int(np.any([gap[:, index[lb], 0] for lb in labels], axis=0).sum())
        for name, labels in mapping.items()
    }
    return _sagittal_biped(
        points3, trc.time_s, up=up, source_path=source_path, extra={"filled": filled}
    )


def _sagittal_biped(
    points3: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    up: str | None,
    source_path: str,
    extra: dict,
    upright_trunk: bool = False,
) -> Motion:
    """The biped of 3-D points (m): projected onto the walking plane, fitted, grounded.

    ``upright_trunk``: the shoulder is not measured; the trunk is held upright
    (:func:`.plugin_gait.upright_shoulder`).
    """
    forward, up_v = sagittal_plane(points3, up=up)
    points = {k: np.stack([v @ forward, v @ up_v], axis=-1) for k, v in points3.items()}
    if upright_trunk:
        points["shoulder"] = upright_shoulder(points)
    return planar_motion(
        points,
        time_s,
        source={"kind": "markers", "path": source_path, "mirrored": False},
        extra={"import": {**extra, "forward": forward.tolist(), "up": up_v.tolist()}},
    )


def plugin_gait_motion(trc: TrcData, *, source_path: str) -> Motion:
    """The sagittal biped of a Vicon Plug-in Gait set (:mod:`.plugin_gait`)."""
    used = used_markers(trc.names)
    mm = 1000.0 * trc.in_metres()
    xyz, gap = fill_gaps(mm, trc.time_s, names=trc.names, required=used, where=source_path)
    index = {n: i for i, n in enumerate(trc.names)}
    points3, measured = plugin_gait_points_m(
        lambda name: xyz[:, index[name]] if name in index and name in used else None
    )
    extra = {
        "marker_set": "Plug-in Gait " + ("full body" if measured else "lower body"),
        "hip_joint_centre": "Harrington et al. 2007 regression on the pelvis markers",
        "trunk": "from LSHO, RSHO" if measured else "held upright (no shoulder markers)",
        "filled": {lb: int(gap[:, index[lb], 0].sum()) for lb in sorted(used)},
    }
    return _sagittal_biped(
        points3,
        trc.time_s,
        up=None,
        source_path=source_path,
        extra=extra,
        upright_trunk=not measured,
    )


#: Each biped marker and the markers above it in the chain its position is drawn from.
_CHAIN = {
    "shoulder": ("hip", "shoulder"),
    "hip": ("hip",),
    **{f"knee_{s}": ("hip", f"knee_{s}") for s in SIDES},
    **{f"ankle_{s}": ("hip", f"knee_{s}", f"ankle_{s}") for s in SIDES},
    **{
        f"{p}_{s}": ("hip", f"knee_{s}", f"ankle_{s}", f"heel_{s}", f"toe_{s}")
        for p in ("heel", "toe")
        for s in SIDES
    },
}


def opensim_sources() -> dict[str, tuple[str, ...]]:
    """Per biped point, the OpenSim gait-set markers ``reference_points`` locates it from."""
    cluster = {
        (s, k): tuple(SIDE_PREFIX[s] + m for m in CLUSTERS[k]) for s in SIDES for k in CLUSTERS
    }
    out = {
        "hip": (*PELVIS, *cluster["l", "thigh"], *cluster["r", "thigh"]),
        "shoulder": ("R.Acromium", "L.Acromium"),
    }
    for s in SIDES:
        out[f"knee_{s}"] = cluster[s, "thigh"] + cluster[s, "shank"]
        out[f"ankle_{s}"] = cluster[s, "shank"] + cluster[s, "foot"]
        out[f"heel_{s}"] = out[f"toe_{s}"] = cluster[s, "foot"]
    return out


def plugin_gait_sources(names) -> dict[str, tuple[str, ...]]:
    """Per biped point, the Plug-in Gait markers it is drawn from."""
    used = used_markers(names)
    pelvis = tuple(m for m in ("LASI", "RASI", "LPSI", "RPSI", "SACR") if m in used)
    out = {"hip": pelvis, "shoulder": tuple(m for m in SHOULDERS if m in used)}
    for s, p in (("l", "L"), ("r", "R")):
        for ours, theirs in zip(("knee", "ankle", "heel", "toe"), LEGS, strict=True):
            out[f"{ours}_{s}"] = (p + theirs,)
    return out


def _source_gaps(trc: TrcData, sources: dict[str, tuple[str, ...]], n: int) -> np.ndarray:
    """Per frame and biped marker: whether a source marker it is drawn from (along its
    chain) was filled there, ``(n_frames, n_markers)`` bool."""
    index = {name: i for i, name in enumerate(trc.names)}
    missing = ~np.isfinite(trc.xyz).all(axis=2)[:n]
    out = np.zeros((n, len(MARKERS)), bool)
    for k, marker in enumerate(MARKERS):
        labels = {lb for point in _CHAIN[marker] for lb in sources.get(point, ())}
        cols = [index[lb] for lb in labels if lb in index]
        if cols:
            out[:, k] = missing[:, cols].any(axis=1)
    return out


def import_markers(
    path: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    map_path: str | os.PathLike | None = None,
) -> dict:
    """Import a TRC / C3D (or BVH) file into ``out_dir``; returns ``import_report.json``.

    Writes ``markers.csv``, ``markers.trc``, ``motion.csv`` + ``motion.json`` and the report.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    if Path(path).suffix.lower() == ".bvh":
        from .bvhread import bvh_motion

        motion, gaps = bvh_motion(path), None
    else:
        trc = read_marker_file(path)
        if map_path is not None:
            mapping, up = read_marker_map(map_path)
            motion = mapped_motion(trc, mapping, up=up, source_path=str(path))
            sources = {name: tuple(labels) for name, labels in mapping.items()}
        elif is_opensim_gait_set(trc.names):
            motion = reference_motion(trc, source_path=str(path))
            sources = opensim_sources()
            t0 = motion.time_s[0]  # the clip starts at 0, as a tracked one does
            motion = motion.with_(
                time_s=motion.time_s - t0,
                events={k: [x - t0 for x in v] for k, v in motion.events.items()},
            )
        elif is_plugin_gait_set(trc.names):
            motion = plugin_gait_motion(trc, source_path=str(path))
            sources = plugin_gait_sources(trc.names)
        else:
            shown = ", ".join(trc.names[:5]) + ("…" if len(trc.names) > 5 else "")
            raise BadInput(
                f"{path}: unknown markers ({shown}) and no --map MAP.toml "
                "(built in: the OpenSim gait set and Vicon Plug-in Gait)"
            )
        motion = motion.with_(source={**motion.source, "kind": Path(path).suffix[1:].lower()})
        gaps = _source_gaps(trc, sources, motion.n_frames)
    pts = motion.points()
    n = motion.n_frames
    xy = np.stack([pts[m] for m in MARKERS], axis=1)
    status = np.full((n, len(MARKERS)), MEASURED, np.int8)
    if gaps is not None:
        status[gaps] = FILLED
    table = MarkerTable(
        names=MARKERS,
        frame=np.arange(n),
        time_s=motion.time_s,
        uv_px=np.full((n, len(MARKERS), 2), np.nan),
        xy_m=xy,
        status=status,
    )
    out.mkdir(parents=True, exist_ok=True)
    write_markers(out / "markers.csv", table)
    write_trc(
        out / "markers.trc", names=MARKERS, time_s=motion.time_s, xyz_m=xy, rate_hz=motion.fps
    )
    write_motion(out / "motion.csv", motion)
    report = {
        "input": str(path),
        "frames": n,
        "time_span_s": [float(motion.time_s[0]), float(motion.time_s[-1])],
        "fps": motion.fps,
        "map": "file " + str(map_path) if map_path else "built-in",
        "frames_with_filled_markers": int(gaps.any(axis=1).sum()) if gaps is not None else 0,
        "segment_lengths_m": dict(motion.skeleton.segment_lengths_m),
        "events": motion.events,
        "details": motion.extra.get("import") or motion.extra.get("reference") or {},
        "seconds": time.perf_counter() - t0,
    }
    write_text_atomic(out / "import_report.json", json.dumps(report, indent=2, default=dict) + "\n")
    return report
