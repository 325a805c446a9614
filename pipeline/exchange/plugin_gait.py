"""Vicon Plug-in Gait marker sets (full body and lower body) to the biped's points.

The hip joint centres come from the pelvis markers by Harrington et al.'s regression
(J. Biomech. 40, 2007: 595-602), in the pelvis frame (origin mid-ASIS, x anterior,
z to the right, y up), from the pelvis width PW (ASIS to ASIS) and depth PD (mid-ASIS
to mid-PSIS, or to SACR), in mm::

    x = -0.24 PD - 9.9     y = -0.30 PW - 10.9     z = +-(0.33 PW + 7.3)

The biped's hip is the midpoint of the two. Knee, ankle, heel and toe are the lateral
``KNE``, ``ANK`` and the ``HEE``, ``TOE`` markers (a lateral marker projects onto the
sagittal plane at its joint). The shoulder is the mean of ``LSHO`` and ``RSHO``; a
lower-body set has none, and its trunk is held upright at Winter's trunk-to-thigh
proportion (said in the import report).
"""

from __future__ import annotations

import numpy as np

from ..skeleton import LENGTH_FRACTIONS, SIDES

LEGS = ("KNE", "ANK", "HEE", "TOE")
SHOULDERS = ("LSHO", "RSHO")


def is_plugin_gait_set(names) -> bool:
    """Whether ``names`` hold the Plug-in Gait pelvis and leg markers."""
    have = set(names)
    pelvis = {"LASI", "RASI"} <= have and ({"LPSI", "RPSI"} <= have or "SACR" in have)
    legs = all(f"{s}{m}" in have for s in "LR" for m in LEGS)
    return pelvis and legs


def used_markers(names) -> set[str]:
    """The markers this set reads from a file with ``names``."""
    have = set(names)
    used = {"LASI", "RASI", *(f"{s}{m}" for s in "LR" for m in LEGS)}
    used |= {"LPSI", "RPSI"} if {"LPSI", "RPSI"} <= have else {"SACR"}
    if set(SHOULDERS) <= have:
        used |= set(SHOULDERS)
    return used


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


def plugin_gait_points_m(get) -> tuple[dict[str, np.ndarray], bool]:
    """The biped's points in the lab's 3-D frame, m, from marker trajectories in mm.

    ``get``: marker name -> (n_frames, 3) mm (gaps filled). Returns the points
    (``shoulder``, ``hip`` and per side ``knee``, ``ankle``, ``heel``, ``toe``) and
    whether the shoulder was measured (False: a lower-body set, the shoulder to be
    placed by :func:`upright_shoulder`).
    """
    psis = 0.5 * (get("LPSI") + get("RPSI")) if get("LPSI") is not None else get("SACR")
    left, right = hip_joint_centres_mm(get("LASI"), get("RASI"), psis)
    out = {"hip": 0.5 * (left + right)}
    for s, p in (("l", "L"), ("r", "R")):
        for ours, theirs in zip(("knee", "ankle", "heel", "toe"), LEGS, strict=True):
            out[f"{ours}_{s}"] = get(f"{p}{theirs}")
    measured = get("LSHO") is not None and get("RSHO") is not None
    out["shoulder"] = 0.5 * (get("LSHO") + get("RSHO")) if measured else out["hip"].copy()
    return {k: v / 1000.0 for k, v in out.items()}, measured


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
