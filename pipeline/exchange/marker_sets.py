"""Built-in anatomical marker sets (Vicon Plug-in Gait, OpenSim's Rajagopal walking set)
to the biped's points.

Each set names its pelvis, leg and shoulder markers (:class:`LandmarkSet`) and the
regression its hip joint centres come from (:mod:`.joint_centres`: Davis et al.'s for
Plug-in Gait, Harrington et al.'s for OpenSim's set). The biped's hip is the midpoint
of the two. The knee and ankle are, best first (:meth:`LandmarkSet.centres`):

* ``model``: the joint centres the lab's own Plug-in Gait model wrote into the file
  (its femur and tibia segment origins ``{S}FEO``, ``{S}TIO`` and the femur's proximal
  end ``{S}FEP``, which is then the hip): they carry the lab's static calibration (KAD,
  thigh offsets), which the walking trial's markers alone do not;
* ``chord``: Plug-in Gait's chord function (Davis et al. 1991; Vicon's Plug-in Gait
  reference): the knee centre lies in the plane of the hip centre, the lateral knee
  marker and the thigh wand, ``knee width / 2 + marker radius`` from the marker, the
  marker -> centre line perpendicular to the thigh; the ankle likewise from the knee
  centre, the ankle marker, the tibia wand and the ankle width. The widths and the
  marker diameter are the subject's (a C3D's ``PROCESSING`` group,
  :class:`SubjectMeasures`; without a ``MarkerDiameter``, Vicon's default 14 mm).
  Where a wand is not on the segment's lateral side (the chord's centre would lie
  outside the limb), the pelvis's ASIS-to-ASIS axis stands in for it
  (:func:`.joint_centres.medial_chord_mm`, said in the import report);
* ``markers``: the lateral knee and ankle markers themselves (a file without the knee
  and ankle widths or the wands, which the chord function needs).

Heel and toe are the heel and toe markers. The shoulder is the mean of the two shoulder
markers; a lower-body set has none, and its trunk is held upright at Winter's
trunk-to-thigh proportion (said in the import report).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.skeleton import LENGTH_FRACTIONS, SIDES
from .joint_centres import (
    SubjectMeasures,
    davis_hip_centres_mm,
    davis_inputs_mm,
    hip_joint_centres_mm,
    medial_chord_mm,
    unit_rows,
)

_PARTS = ("knee", "ankle", "heel", "toe")
_MODEL = ("model_hip", "model_knee", "model_ankle")


@dataclass(frozen=True)
class LandmarkSet:
    """Marker labels of a set; ``{S}`` stands for the side prefix (``L`` or ``R``)."""

    name: str
    asis: str
    psis: str
    sacrum: str
    knee: str
    ankle: str
    heel: str
    toe: str
    shoulder: str
    thigh_wand: str = ""
    tibia_wand: str = ""
    model_hip: str = ""
    model_knee: str = ""
    model_ankle: str = ""
    #: the hip joint centres' regression: ``davis`` or ``harrington`` (module docstring)
    hip_regression: str = "harrington"

    def label(self, part: str, side: str) -> str:
        """The label of ``part`` (a field name) on ``side`` (``l`` / ``r``)."""
        return getattr(self, part).replace("{S}", side.upper())

    def pair(self, part: str) -> tuple[str, str]:
        return self.label(part, "l"), self.label(part, "r")

    def matches(self, names) -> bool:
        """Whether ``names`` hold this set's pelvis and leg markers."""
        have = set(names)
        pelvis = set(self.pair("asis")) <= have and (
            set(self.pair("psis")) <= have or self.sacrum in have
        )
        return pelvis and all(set(self.pair(p)) <= have for p in _PARTS)

    def centres(self, names, measures: SubjectMeasures | None, *, file_centres: bool = True) -> str:
        """How the knee and ankle centres are found in a file with ``names``: ``model``
        (unless not ``file_centres``), ``chord`` or ``markers`` (the module's docstring)."""
        have = set(names)
        model = (self.model_hip, self.model_knee, self.model_ankle)
        if file_centres and all(model) and all(set(self.pair(p)) <= have for p in _MODEL):
            return "model"
        wands = self.thigh_wand and self.tibia_wand
        if wands and measures is not None and measures.complete:
            if set(self.pair("thigh_wand")) | set(self.pair("tibia_wand")) <= have:
                return "chord"
        return "markers"

    def used(self, names, centres: str = "markers") -> set[str]:
        """The markers this set reads from a file with ``names``, its centres found by
        ``centres`` (:meth:`centres`)."""
        return {lb for labels in self.sources(names, centres).values() for lb in labels}

    def sources(self, names, centres: str = "markers") -> dict[str, tuple[str, ...]]:
        """Per biped point, the markers it is drawn from."""
        have = set(names)
        psis = self.pair("psis") if set(self.pair("psis")) <= have else (self.sacrum,)
        pelvis = (*self.pair("asis"), *psis)
        out = {
            "hip": self.pair("model_hip") if centres == "model" else pelvis,
            "shoulder": self.pair("shoulder") if set(self.pair("shoulder")) <= have else (),
        }
        for s in SIDES:
            for part in ("heel", "toe"):
                out[f"{part}_{s}"] = (self.label(part, s),)
            if centres == "model":
                out[f"knee_{s}"] = (self.label("model_knee", s),)
                out[f"ankle_{s}"] = (self.label("model_ankle", s),)
            elif centres == "chord":
                out[f"knee_{s}"] = (*pelvis, self.label("knee", s), self.label("thigh_wand", s))
                out[f"ankle_{s}"] = (
                    *out[f"knee_{s}"],
                    self.label("ankle", s),
                    self.label("tibia_wand", s),
                )
            else:
                out[f"knee_{s}"] = (self.label("knee", s),)
                out[f"ankle_{s}"] = (self.label("ankle", s),)
        return out

    def points_m(
        self, get, *, centres: str = "markers", measures: SubjectMeasures | None = None
    ) -> tuple[dict[str, np.ndarray], bool, dict[str, str]]:
        """The biped's points in the lab's 3-D frame, m, from marker trajectories in mm.

        ``get``: marker label -> (n_frames, 3) mm (gaps filled), None for a marker not
        used; ``centres``: how the joint centres are found (:meth:`centres`), the
        chord function with the subject's ``measures``. Returns the points
        (``shoulder``, ``hip`` and per side ``knee``, ``ankle``, ``heel``, ``toe``),
        whether the shoulder was measured (False: a lower-body set, the shoulder to be
        placed by :func:`upright_shoulder`) and, with the chord function, per knee and
        ankle the wand it took (:func:`medial_chord_mm`).
        """
        hips = self.hips_mm(get, centres=centres, measures=measures)
        out, wands = {"hip": 0.5 * (hips[0] + hips[1])}, {}
        for k, s in enumerate(SIDES):
            for part in ("heel", "toe"):
                out[f"{part}_{s}"] = get(self.label(part, s))
            if centres == "model":
                knee, ankle = get(self.label("model_knee", s)), get(self.label("model_ankle", s))
            elif centres == "chord":
                right = unit_rows(get(self.label("asis", "r")) - get(self.label("asis", "l")))
                outward = right if s == "r" else -right
                radius = 0.5 * measures.marker_diameter_mm
                knee, wands[f"knee_{s}"] = medial_chord_mm(
                    hips[k],
                    get(self.label("knee", s)),
                    (self.label("thigh_wand", s), get(self.label("thigh_wand", s))),
                    offset_mm=0.5 * measures.knee_width_mm[k] + radius,
                    outward=outward,
                )
                ankle, wands[f"ankle_{s}"] = medial_chord_mm(
                    knee,
                    get(self.label("ankle", s)),
                    (self.label("tibia_wand", s), get(self.label("tibia_wand", s))),
                    offset_mm=0.5 * measures.ankle_width_mm[k] + radius,
                    outward=outward,
                )
            else:
                knee, ankle = get(self.label("knee", s)), get(self.label("ankle", s))
            out[f"knee_{s}"], out[f"ankle_{s}"] = knee, ankle
        shoulders = [get(lb) for lb in self.pair("shoulder")]
        measured = all(x is not None for x in shoulders)
        out["shoulder"] = 0.5 * (shoulders[0] + shoulders[1]) if measured else out["hip"].copy()
        return {k: v / 1000.0 for k, v in out.items()}, measured, wands

    def hips_mm(
        self, get, *, centres: str, measures: SubjectMeasures | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Left and right hip joint centres, ``(n_frames, 3)`` mm: the file's model's
        (``centres == "model"``), else by the set's regression (module docstring)."""
        if centres == "model":
            return tuple(get(lb) for lb in self.pair("model_hip"))
        lpsi, rpsi = (get(lb) for lb in self.pair("psis"))
        psis = 0.5 * (lpsi + rpsi) if lpsi is not None and rpsi is not None else get(self.sacrum)
        lasi, rasi = (get(lb) for lb in self.pair("asis"))
        if self.hip_regression == "harrington":
            return hip_joint_centres_mm(lasi, rasi, psis)
        legs = [[get(self.label(p, s)) for p in ("asis", "knee", "ankle")] for s in SIDES]
        return davis_hip_centres_mm(lasi, rasi, psis, **davis_inputs_mm(measures, lasi, rasi, legs))


PLUG_IN_GAIT = LandmarkSet(
    name="Plug-in Gait",
    asis="{S}ASI",
    psis="{S}PSI",
    sacrum="SACR",
    knee="{S}KNE",
    ankle="{S}ANK",
    heel="{S}HEE",
    toe="{S}TOE",
    shoulder="{S}SHO",
    thigh_wand="{S}THI",
    tibia_wand="{S}TIB",
    model_hip="{S}FEP",
    model_knee="{S}FEO",
    model_ankle="{S}TIO",
    hip_regression="davis",
)
#: OpenSim's Rajagopal-2015 walking markers (the Moco ``example3DWalking`` set).
OPENSIM_RAJAGOPAL = LandmarkSet(
    name="OpenSim Rajagopal walking set",
    asis="{S}.ASIS",
    psis="{S}.PSIS",
    sacrum="S2",
    knee="{S}.Knee",
    ankle="{S}.Ankle",
    heel="{S}.Heel",
    toe="{S}.Toe",
    shoulder="{S}.Shoulder",
)
LANDMARK_SETS = (PLUG_IN_GAIT, OPENSIM_RAJAGOPAL)


def landmark_set_of(names) -> LandmarkSet | None:
    """The built-in set whose markers ``names`` hold, or None."""
    return next((s for s in LANDMARK_SETS if s.matches(names)), None)


def upright_shoulder(points: dict[str, np.ndarray]) -> np.ndarray:
    """A shoulder straight above the hip, ``(n_frames, 2)`` m (sagittal): the trunk at
    Winter's proportion to the measured thighs."""
    thigh = np.median(
        np.concatenate(
            [np.linalg.norm(points[f"knee_{s}"] - points["hip"], axis=-1) for s in SIDES]
        )
    )
    trunk = LENGTH_FRACTIONS["trunk"] / LENGTH_FRACTIONS["thigh"] * thigh
    return points["hip"] + np.array([0.0, trunk])
