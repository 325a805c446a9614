"""Built-in anatomical marker sets (Vicon Plug-in Gait, OpenSim's Rajagopal walking set)
to the biped's points.

Each set names its pelvis, leg and shoulder markers (:class:`LandmarkSet`). The hip
joint centres come from the pelvis markers by Harrington et al.'s regression
(J. Biomech. 40, 2007: 595-602), in the pelvis frame (origin mid-ASIS, x anterior,
z to the right, y up), from the pelvis width PW (ASIS to ASIS) and depth PD (mid-ASIS
to mid-PSIS, or to the sacral marker), in mm::

    x = -0.24 PD - 9.9     y = -0.30 PW - 10.9     z = +-(0.33 PW + 7.3)

The biped's hip is the midpoint of the two. Knee, ankle, heel and toe are the lateral
knee and ankle markers and the heel and toe markers (a lateral marker projects onto the
sagittal plane at its joint). The shoulder is the mean of the two shoulder markers; a
lower-body set has none, and its trunk is held upright at Winter's trunk-to-thigh
proportion (said in the import report).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import LENGTH_FRACTIONS, SIDES

_PARTS = ("knee", "ankle", "heel", "toe")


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

    def used(self, names) -> set[str]:
        """The markers this set reads from a file with ``names``."""
        have = set(names)
        used = {*self.pair("asis"), *(lb for p in _PARTS for lb in self.pair(p))}
        used |= set(self.pair("psis")) if set(self.pair("psis")) <= have else {self.sacrum}
        if set(self.pair("shoulder")) <= have:
            used |= set(self.pair("shoulder"))
        return used

    def sources(self, names) -> dict[str, tuple[str, ...]]:
        """Per biped point, the markers it is drawn from."""
        used = self.used(names)
        pelvis = (*self.pair("asis"), *self.pair("psis"), self.sacrum)
        out = {
            "hip": tuple(m for m in pelvis if m in used),
            "shoulder": tuple(m for m in self.pair("shoulder") if m in used),
        }
        for s in SIDES:
            for part in _PARTS:
                out[f"{part}_{s}"] = (self.label(part, s),)
        return out

    def points_m(self, get) -> tuple[dict[str, np.ndarray], bool]:
        """The biped's points in the lab's 3-D frame, m, from marker trajectories in mm.

        ``get``: marker label -> (n_frames, 3) mm (gaps filled), None for a marker not
        used. Returns the points (``shoulder``, ``hip`` and per side ``knee``,
        ``ankle``, ``heel``, ``toe``) and whether the shoulder was measured (False: a
        lower-body set, the shoulder to be placed by :func:`upright_shoulder`).
        """
        lpsi, rpsi = (get(lb) for lb in self.pair("psis"))
        psis = 0.5 * (lpsi + rpsi) if lpsi is not None and rpsi is not None else get(self.sacrum)
        left, right = hip_joint_centres_mm(*(get(lb) for lb in self.pair("asis")), psis)
        out = {"hip": 0.5 * (left + right)}
        for s in SIDES:
            for part in _PARTS:
                out[f"{part}_{s}"] = get(self.label(part, s))
        shoulders = [get(lb) for lb in self.pair("shoulder")]
        measured = all(x is not None for x in shoulders)
        out["shoulder"] = 0.5 * (shoulders[0] + shoulders[1]) if measured else out["hip"].copy()
        return {k: v / 1000.0 for k, v in out.items()}, measured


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


def hip_joint_centres_mm(
    lasi: np.ndarray, rasi: np.ndarray, psis_mid: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Left and right hip joint centres, ``(n_frames, 3)`` mm each (Harrington 2007).

    ``lasi``, ``rasi``, ``psis_mid``: (n_frames, 3) mm in the lab frame.
    """
    origin = 0.5 * (lasi + rasi)
    z = rasi - lasi
    width = np.linalg.norm(z, axis=-1, keepdims=True)
    z = z / width
    back = origin - psis_mid
    x = back - np.sum(back * z, -1, keepdims=True) * z
    depth = np.linalg.norm(back, axis=-1, keepdims=True)
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    ax, ay, az = -0.24 * depth - 9.9, -0.30 * width - 10.9, 0.33 * width + 7.3
    right = origin + ax * x + ay * y + az * z
    left = origin + ax * x + ay * y - az * z
    return left, right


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
