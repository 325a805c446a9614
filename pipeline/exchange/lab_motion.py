"""3-D marker trajectories of a gait lab to the sagittal biped.

Three ways from markers to the biped's ten points:

* the **OpenSim gait set** (:mod:`pipeline.exchange.reference`): ``R.ASIS``, ``L.Thigh.Upper``,
  ``R.Heel``… with functional hip, knee and ankle centres from the segment clusters;
* the **anatomical sets** of :mod:`.marker_sets` (Vicon Plug-in Gait full and lower
  body, OpenSim's Rajagopal walking set): hip joint centres by Harrington's regression,
  lateral knee and ankle markers;
* a **mapping TOML** for any other set: each biped marker is one source label or the
  mean of several::

      [markers]
      shoulder = ["LSHO", "RSHO"]
      hip = ["LASI", "RASI", "LPSI", "RPSI"]
      knee_l = "LKNE"
      ...                      # all ten of DESIGN.md's markers

      [plane]                  # optional
      up = "z"                 # the lab's vertical axis (default: found from the data)

A trial starts at the first frame where every marker it uses is seen and ends at the
last (:func:`trim_unseen_ends`); gaps between are filled by a spline. The sagittal plane
is spanned by the vertical and the walking direction (the hip's travel, or the
heel→toe direction on a treadmill); a trial that turns is refused or cut to its
straight part (:mod:`.straight`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from ..core.motion import Motion, estimate_skeleton, segment_angles
from ..core.phases import LAB_RULE
from ..core.skeleton import MARKERS, SIDES
from ..formats.trc import TrcData
from .joint_centres import SubjectMeasures
from .marker_map import AXES
from .marker_sets import LandmarkSet, upright_shoulder
from .reference import CLUSTERS, PELVIS, SIDE_PREFIX, fill_gaps, grounded_motion
from .straight import straight_frames


@dataclass(frozen=True)
class LabOptions:
    """How a lab trial becomes the biped.

    straight_part : cut a trial that turns to its longest straight part instead of
        refusing it
    max_turn_deg : the change of walking direction a straight walk stays within
    file_centres : take the joint centres the lab's own model wrote into the file
        (Plug-in Gait's segment outputs) where it has them; False: build them from the
        markers (:mod:`.marker_sets`)
    """

    straight_part: bool = False
    max_turn_deg: float = 20.0
    file_centres: bool = True


def is_opensim_gait_set(names) -> bool:
    needed = [*PELVIS] + ["R." + m for c in CLUSTERS.values() for m in c]
    return all(n in names for n in needed)


def trim_unseen_ends(trc: TrcData, used, *, where: str) -> tuple[TrcData, dict]:
    """The trial from the first frame where every marker in ``used`` is seen to the last.

    Returns the cut trial (its times still counted from the file's first frame) and
    ``{"start_frames", "end_frames"}``: how many frames were cut at each end.
    """
    cols = [i for i, name in enumerate(trc.names) if name in used]
    each = np.isfinite(trc.xyz[:, cols]).all(axis=2)
    rare = [trc.names[c] for c, k in zip(cols, each.sum(axis=0), strict=True) if k < 2]
    if rare:
        raise BadInput(
            f"{where}: marker {', '.join(rare)} is seen in fewer than two frames of "
            f"{len(trc.time_s)}; cannot import"
        )
    seen = each.all(axis=1)
    if seen.sum() < 2:
        raise BadInput(
            f"{where}: the markers it uses are never all seen in two frames; cannot import"
        )
    a, b = int(np.argmax(seen)), len(seen) - int(np.argmax(seen[::-1]))
    part = TrcData(trc.names, trc.frame[a:b], trc.time_s[a:b], trc.xyz[a:b], trc.units, trc.rate_hz)
    return part, {"start_frames": a, "end_frames": len(seen) - b}


def sagittal_plane(points3: dict[str, np.ndarray], *, up: str | None) -> tuple[np.ndarray, ...]:
    """Unit ``(forward, up)`` vectors, ``(3,)`` each, of the plane the subject walks in."""
    if up is None:
        # the lab axis along which the body stands: shoulder above the feet
        tall = np.nanmean(points3["shoulder"] - 0.5 * (points3["toe_l"] + points3["toe_r"]), 0)
        k = int(np.argmax(np.abs(tall)))
        up_v = np.zeros(3)
        up_v[k] = np.sign(tall[k])
    else:
        up_v = np.eye(3)[AXES[up]]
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
    """The biped fitted to sagittal marker points, standing on y = 0, with its phases
    (contacts from each sole point's resting height and slip, :class:`ContactRule`).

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
        rule=LAB_RULE,
    )


def sagittal_biped(
    points3: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    up: str | None,
    source: dict,
    extra: dict,
    options: LabOptions,
    upright_trunk: bool = False,
) -> Motion:
    """The biped of 3-D points (m): checked for a straight walk (or cut to its straight
    part), projected onto the walking plane, fitted, grounded.

    ``upright_trunk``: the shoulder is not measured; the trunk is held upright
    (:func:`.marker_sets.upright_shoulder`). ``extra`` goes to ``motion.extra["import"]``.
    """
    _, up_v = sagittal_plane(points3, up=up)
    fps = 1.0 / float(np.median(np.diff(time_s)))
    keep, heading = straight_frames(
        points3,
        up_v,
        fps=fps,
        max_turn_deg=options.max_turn_deg,
        cut=options.straight_part,
        where=source["path"],
    )
    points3 = {k: v[keep] for k, v in points3.items()}
    forward, up_v = sagittal_plane(points3, up=up)
    points = {k: np.stack([v @ forward, v @ up_v], axis=-1) for k, v in points3.items()}
    if upright_trunk:
        points["shoulder"] = upright_shoulder(points)
    extra = {**extra, "forward": forward.tolist(), "up": up_v.tolist(), "heading": heading}
    return planar_motion(points, time_s[keep], source=source, extra={"import": extra})


def mapped_points(trc: TrcData, mapping: dict, *, where: str) -> tuple[dict, dict]:
    """The biped's 3-D points (m) from markers mapped by ``mapping``, and per point the
    frames filled."""
    unknown = sorted({lb for labels in mapping.values() for lb in labels} - set(trc.names))
    if unknown:
        raise BadInput(f"{where}: the map names markers not in the file: {', '.join(unknown)}")
    used = {lb for labels in mapping.values() for lb in labels}
    xyz, gap = fill_gaps(trc.in_metres(), trc.time_s, names=trc.names, required=used, where=where)
    index = {n: i for i, n in enumerate(trc.names)}
    points3 = {
        name: np.mean([xyz[:, index[lb]] for lb in labels], axis=0)
        for name, labels in mapping.items()
    }
    filled = {
        name: int(np.any([gap[:, index[lb], 0] for lb in labels], axis=0).sum())
        for name, labels in mapping.items()
    }
    return points3, filled


#: What the import report says of each way to the joint centres (:meth:`LandmarkSet.centres`).
_KNEE_ANKLE_CENTRES = {
    "model": "the file's own Plug-in Gait joint centres (femur and tibia segment origins)",
    "chord": "Plug-in Gait's chord function: the subject's knee and ankle widths, "
    "marker diameter {d}, the thigh and tibia wands",
    "markers": "the lateral knee and ankle markers ({why})",
}


def hip_centre_text(markers: LandmarkSet, centres: str, measures: SubjectMeasures | None) -> str:
    """What the import report says of the hip joint centres (:mod:`.marker_sets`)."""
    if centres == "model":
        return "the file's own Plug-in Gait hip centres (femur segments' proximal ends)"
    if markers.hip_regression == "harrington":
        return "Harrington et al. 2007 regression on the pelvis markers"
    m = measures or SubjectMeasures()
    given = {
        "leg length": "the subject's" if m.leg_length_mm else "ASIS -> knee -> ankle markers",
        "inter-ASIS distance": "the subject's" if m.inter_asis_mm else "the ASIS markers",
        "ASIS-trochanter distance": "the subject's"
        if m.asis_trochanter_mm
        else "0.1288 leg length - 48.56",
    }
    return (
        "Davis et al. 1991 (Plug-in Gait) regression on the pelvis markers: "
        + ", ".join(f"{k} {v}" for k, v in given.items())
        + f", marker radius half the diameter {_diameter(m)}"
    )


def _diameter(m: SubjectMeasures) -> str:
    return f"{m.marker_diameter_mm:g} mm" + (
        "" if m.marker_diameter_given else " (Vicon's default; no MarkerDiameter in the file)"
    )


def _why_markers(markers: LandmarkSet, names, measures: SubjectMeasures | None) -> str:
    """Why the chord function is not used: what it needs that the file lacks."""
    if not markers.thigh_wand:
        return "the set has no wands for the chord function"
    have = set(names)
    wands = (*markers.pair("thigh_wand"), *markers.pair("tibia_wand"))
    lacking = [lb for lb in wands if lb not in have]
    if not (measures or SubjectMeasures()).complete:
        lacking.append("the subject's KneeWidth / AnkleWidth")
    if lacking:
        return "the chord function needs " + ", ".join(lacking) + ", not in the file"
    return "the file's own centres set aside"


def landmark_points(
    trc: TrcData,
    markers: LandmarkSet,
    *,
    where: str,
    measures: SubjectMeasures | None = None,
    file_centres: bool = True,
) -> tuple[dict, bool, dict]:
    """The biped's 3-D points (m) of an anatomical set (:mod:`.marker_sets`), whether
    the shoulder was measured, and what the import report says of them.

    ``measures``: the subject's knee and ankle widths (a C3D's ``PROCESSING`` group),
    for the chord function where the file lacks its model's joint centres (or
    ``file_centres`` is False).
    """
    centres = markers.centres(trc.names, measures, file_centres=file_centres)
    used = markers.used(trc.names, centres)
    mm = 1000.0 * trc.in_metres()
    xyz, gap = fill_gaps(mm, trc.time_s, names=trc.names, required=used, where=where)
    index = {n: i for i, n in enumerate(trc.names)}
    points3, measured, wands = markers.points_m(
        lambda name: xyz[:, index[name]] if name in used else None,
        centres=centres,
        measures=measures,
    )
    shoulders = ", ".join(markers.pair("shoulder"))
    extra = {
        "marker_set": markers.name + (" full body" if measured else " lower body"),
        "joint_centres": centres,
        "hip_joint_centre": hip_centre_text(markers, centres, measures),
        "knee_ankle_centres": _KNEE_ANKLE_CENTRES[centres].format(
            d=_diameter(measures or SubjectMeasures()),
            why=_why_markers(markers, trc.names, measures),
        ),
        "trunk": f"from {shoulders}" if measured else "held upright (no shoulder markers)",
        **({"chord_wands": wands} if wands else {}),
        "filled": {lb: int(gap[:, index[lb], 0].sum()) for lb in sorted(used)},
    }
    return points3, measured, extra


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


def source_gaps(trc: TrcData, sources: dict[str, tuple[str, ...]], keep) -> np.ndarray:
    """Per kept frame and biped marker: whether a source marker it is drawn from (along
    its chain) was filled there, ``(n_frames, n_markers)`` bool."""
    index = {name: i for i, name in enumerate(trc.names)}
    missing = ~np.isfinite(trc.xyz).all(axis=2)[keep]
    out = np.zeros((missing.shape[0], len(MARKERS)), bool)
    for k, marker in enumerate(MARKERS):
        labels = {lb for point in _CHAIN[marker] for lb in sources.get(point, ())}
        cols = [index[lb] for lb in labels if lb in index]
        if cols:
            out[:, k] = missing[:, cols].any(axis=1)
    return out
