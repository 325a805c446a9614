"""Joint centres from markers: the hip joint centres' regressions and Plug-in Gait's
chord function (:mod:`.marker_sets` names the markers).

The hip joint centres come from the pelvis markers by one of two regressions, in the
pelvis frame (origin mid-ASIS, x anterior, y to the left, z up), mm:

* ``davis`` (Plug-in Gait's own; Davis, Ounpuu, Tyburski & Gage, Hum. Mov. Sci. 10,
  1991: 575-587, the Newington regression; Vicon's Plug-in Gait reference): from the
  mean leg length L, the inter-ASIS distance A, each side's ASIS-to-trochanter distance
  T (else ``0.1288 L - 48.56``) and the marker radius r, with C = 0.115 L - 15.3,
  theta = 0.5 rad, beta = 0.314 rad::

      x = C cos(theta) sin(beta) - (T + r) cos(beta)
      y = -+(C sin(theta) - A / 2)            (left +, right -)
      z = -C cos(theta) cos(beta) - (T + r) sin(beta)

  L, A and T are the subject's parameters (a C3D's ``PROCESSING`` group:
  ``LLegLength``, ``InterAsisDistance``, ``LAsisTrocanterDistance`` ...) when the file
  gives them; else L is each leg's ASIS -> knee -> ankle marker length and A the
  ASIS markers' distance, their medians over the trial (:func:`davis_inputs_mm`);
* ``harrington`` (OpenSim's set; Harrington et al., J. Biomech. 40, 2007: 595-602), from
  the pelvis width PW (ASIS to ASIS) and depth PD (mid-ASIS to mid-PSIS, or to the
  sacral marker): x = -0.24 PD - 9.9, y = +-(0.33 PW + 7.3) (left +), z = -0.30 PW - 10.9.

The chord function (Davis et al. 1991; Vicon's Plug-in Gait reference) places a knee
or ankle centre from the centre above, the lateral marker, the segment's wand and
``width / 2 + marker radius`` (:func:`chord_centre_mm`, :func:`medial_chord_mm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Vicon's default marker diameter, mm (Plug-in Gait's ``MarkerDiameter`` subject
#: parameter when the file does not give it).
MARKER_DIAMETER_MM = 14.0


@dataclass(frozen=True)
class SubjectMeasures:
    """The subject's measurements Plug-in Gait places the knee and ankle centres with
    (a C3D's ``PROCESSING`` group), mm; None where the file does not give them.

    knee_width_mm, ankle_width_mm : (left, right)
    marker_diameter_mm : the markers' diameter (Vicon's default without one)
    leg_length_mm, asis_trochanter_mm : (left, right), for Davis's hip centres
    inter_asis_mm : the ASIS-to-ASIS distance, likewise
    marker_diameter_given : whether the file gives the diameter
    """

    knee_width_mm: tuple[float, float] | None = None
    ankle_width_mm: tuple[float, float] | None = None
    marker_diameter_mm: float = MARKER_DIAMETER_MM
    leg_length_mm: tuple[float, float] | None = None
    inter_asis_mm: float | None = None
    asis_trochanter_mm: tuple[float, float] | None = None
    marker_diameter_given: bool = False

    @property
    def complete(self) -> bool:
        """Whether both widths of both sides are given (and positive)."""
        widths = (*(self.knee_width_mm or ()), *(self.ankle_width_mm or ()))
        return len(widths) == 4 and all(w > 0 for w in widths)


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


def davis_inputs_mm(
    measures: SubjectMeasures | None, lasi: np.ndarray, rasi: np.ndarray, legs
) -> dict:
    """The keyword inputs of :func:`davis_hip_centres_mm`: the subject's parameters
    where ``measures`` give them, else the leg lengths and the inter-ASIS distance from
    the markers (medians over the trial) and the ASIS-to-trochanter distances by
    Davis's ``0.1288 L - 48.56``.

    ``legs``: per side (left, right) its ASIS, knee and ankle markers, (n_frames, 3) mm.
    """
    m = measures or SubjectMeasures()
    leg = m.leg_length_mm or tuple(
        float(
            np.nanmedian(
                np.linalg.norm(knee - asis, axis=-1) + np.linalg.norm(ankle - knee, axis=-1)
            )
        )
        for asis, knee, ankle in legs
    )
    asis = m.inter_asis_mm or float(np.nanmedian(np.linalg.norm(lasi - rasi, axis=-1)))
    troch = m.asis_trochanter_mm or tuple(0.1288 * x - 48.56 for x in leg)
    return {
        "leg_length_mm": tuple(leg),
        "inter_asis_mm": asis,
        "asis_trochanter_mm": tuple(troch),
        "marker_radius_mm": 0.5 * m.marker_diameter_mm,
    }


def davis_hip_centres_mm(
    lasi: np.ndarray,
    rasi: np.ndarray,
    psis_mid: np.ndarray,
    *,
    leg_length_mm: tuple[float, float],
    inter_asis_mm: float,
    asis_trochanter_mm: tuple[float, float],
    marker_radius_mm: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Left and right hip joint centres, ``(n_frames, 3)`` mm each, by Davis et al.'s
    (Plug-in Gait's) regression (module docstring; the inputs in mm).

    ``lasi``, ``rasi``, ``psis_mid``: (n_frames, 3) mm in the lab frame.
    """
    origin = 0.5 * (lasi + rasi)
    y = unit_rows(lasi - rasi)
    x = origin - psis_mid
    x = unit_rows(x - np.sum(x * y, -1, keepdims=True) * y)
    z = np.cross(x, y)
    theta, beta = 0.500000178813934, 0.314000427722931  # Vicon's constants, rad
    c = 0.115 * float(np.mean(leg_length_mm)) - 15.3
    out = []
    for sign, troch in zip((1.0, -1.0), asis_trochanter_mm, strict=True):
        ax = c * np.cos(theta) * np.sin(beta) - (troch + marker_radius_mm) * np.cos(beta)
        ay = sign * (0.5 * inter_asis_mm - c * np.sin(theta))
        az = -c * np.cos(theta) * np.cos(beta) - (troch + marker_radius_mm) * np.sin(beta)
        out.append(origin + ax * x + ay * y + az * z)
    return out[0], out[1]


def unit_rows(v: np.ndarray) -> np.ndarray:
    """``v`` (rows of vectors, last axis) scaled to unit length."""
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def chord_centre_mm(
    proximal: np.ndarray, marker: np.ndarray, wand: np.ndarray, *, offset_mm: float
) -> np.ndarray:
    """A joint centre by Plug-in Gait's chord function, ``(n_frames, 3)`` mm.

    The centre lies in the plane of ``proximal`` (the joint centre above), ``marker``
    (the lateral joint marker) and ``wand`` (the segment's wand marker), ``offset_mm``
    from the marker, the marker -> centre line perpendicular to the centre -> proximal
    line, on the side of the proximal -> marker line away from the wand (medial).
    All inputs ``(n_frames, 3)`` mm in the lab frame.
    """
    reach = proximal - marker
    length = np.linalg.norm(reach, axis=-1, keepdims=True)
    along = reach / length
    side = wand - marker
    side = side - np.sum(side * along, -1, keepdims=True) * along
    medial = -side / np.linalg.norm(side, axis=-1, keepdims=True)
    # the angle at the marker between the proximal centre and the joint centre
    cos = np.clip(offset_mm / length, -1.0, 1.0)
    return marker + offset_mm * (cos * along + np.sqrt(1.0 - cos**2) * medial)


def medial_chord_mm(
    proximal: np.ndarray,
    marker: np.ndarray,
    wand: tuple[str, np.ndarray],
    *,
    offset_mm: float,
    outward: np.ndarray,
) -> tuple[np.ndarray, str]:
    """A joint centre by the chord function (:func:`chord_centre_mm`) with the named
    ``wand`` (label, (n_frames, 3) mm), and what it took.

    The chord function takes the wand to lie on the segment's lateral side, in its
    coronal plane; the centre then lies medial of the lateral ``marker``. Where the
    centre it gives lies lateral of the marker instead (its offset from the marker,
    median over the trial, points along ``outward``, the pelvis's ASIS-to-ASIS axis
    towards this side, (n_frames, 3) unit), the wand stands on the front or the inside
    of the segment and the centre would be the joint's mirror image outside the limb.
    The chord then takes the pelvis's axis through the marker as its wand (the
    segment's coronal plane taken as the pelvis's), and says so.
    """
    label, points = wand
    centre = chord_centre_mm(proximal, marker, points, offset_mm=offset_mm)
    if np.nanmedian(np.sum((centre - marker) * outward, axis=-1)) <= 0.0:
        return centre, label
    virtual = marker + 100.0 * outward
    return (
        chord_centre_mm(proximal, marker, virtual, offset_mm=offset_mm),
        f"the pelvis's ASIS-to-ASIS axis (with {label} the chord's centre lay outside the "
        "limb, lateral of the marker)",
    )
