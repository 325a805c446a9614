"""The biped as capsule instances: limbs, joints, head, markers, shadows, ghost."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.skeleton import MARKER_COLOURS_RGB, SEGMENT_POINTS, SIDES, Skeleton
from .renderer import MODE_FLAT, MODE_SHADED, MODE_SOFT, capsule_row

# depth layers (smaller is nearer the camera)
DEPTH_FAR_LEG, DEPTH_TRUNK, DEPTH_NEAR_LEG, DEPTH_NEAR_MARKERS = 0.70, 0.50, 0.30, 0.10
DEPTH_SHADOW = 0.90


@dataclass(frozen=True)
class FigureStyle:
    """Look of the figure; radii are fractions of the figure's height."""

    near_rgb: tuple[float, float, float] = (0.85, 0.42, 0.22)
    far_rgb: tuple[float, float, float] = (0.55, 0.30, 0.20)
    trunk_rgb: tuple[float, float, float] = (0.25, 0.45, 0.75)
    joint_rgb: tuple[float, float, float] = (0.92, 0.90, 0.86)
    head_rgb: tuple[float, float, float] = (0.93, 0.78, 0.64)
    radius_frac: dict | None = None
    joint_radius_frac: float = 0.024
    head: bool = True
    joints: bool = True
    alpha: float = 1.0
    marker_diameter_frac: float = 0.0  # > 0 draws the coloured disc markers (virtual camera)
    marker_colours: dict | None = None  # marker name -> RGB 0..255 (default: DESIGN.md's)

    def radius(self, kind: str, height_m: float) -> float:
        frac = self.radius_frac or {"trunk": 0.075, "thigh": 0.042, "shank": 0.033, "foot": 0.020}
        return frac[kind] * height_m


GHOST_STYLE = FigureStyle(
    near_rgb=(0.55, 0.62, 0.72),
    far_rgb=(0.50, 0.56, 0.66),
    trunk_rgb=(0.55, 0.62, 0.72),
    joint_rgb=(0.7, 0.74, 0.8),
    head_rgb=(0.6, 0.66, 0.75),
    alpha=0.35,
)


def _leg_rows(points, side: str, depth: float, rgba, h: float, style: FigureStyle) -> list:
    """One leg's capsule rows (thigh, shank, foot; then its joints when drawn), at
    ``depth``, coloured ``rgba``, for a figure ``h`` m tall."""
    rows = []
    for kind in ("thigh", "shank", "foot"):
        p0, p1 = (points[n] for n in SEGMENT_POINTS[f"{kind}_{side}"])
        if kind == "foot":  # the foot's volume sits above the sole line
            rot = np.arctan2(p1[1] - p0[1], p1[0] - p0[0])
            lift = style.radius("foot", h) * np.array([-np.sin(rot), np.cos(rot)])
            rows.append(capsule_row(p0 + lift, p1 + lift, style.radius("foot", h), depth, rgba))
            rows.append(
                capsule_row(
                    points[f"ankle_{side}"], p0 + lift, style.radius("foot", h) * 1.2, depth, rgba
                )
            )
        else:
            rows.append(capsule_row(p0, p1, style.radius(kind, h), depth, rgba))
    if style.joints:
        for joint in (f"knee_{side}", f"ankle_{side}"):
            rows.append(
                capsule_row(
                    points[joint],
                    points[joint],
                    style.joint_radius_frac * h,
                    depth - 0.01,
                    (*style.joint_rgb, rgba[3]),
                )
            )
    return rows


def figure_rows(
    points: dict[str, np.ndarray],
    skeleton: Skeleton,
    *,
    near_side: str = "r",
    style: FigureStyle = FigureStyle(),
    depth_bias: float = 0.0,
    marker_points: dict[str, np.ndarray] | None = None,
) -> list[list[float]]:
    """Capsule rows for one frame of the figure.

    Parameters
    ----------
    points : dict name -> (2,) float, m
        One frame of :func:`forward_kinematics`.
    near_side : ``"l"`` or ``"r"``
        The leg nearer the camera (drawn in front of the trunk; the other behind).
    marker_points : dict name -> (2,) float, m
        Where the marker discs are drawn (default: at ``points``).
    """
    h = skeleton.height_m
    a = style.alpha
    rows = []
    far_side = "l" if near_side == "r" else "r"
    layers = {near_side: DEPTH_NEAR_LEG, far_side: DEPTH_FAR_LEG}
    for side in SIDES:
        rgb = style.near_rgb if side == near_side else style.far_rgb
        rows.extend(_leg_rows(points, side, layers[side] + depth_bias, (*rgb, a), h, style))
    hip, shoulder = points["hip"], points["shoulder"]
    rows.append(
        capsule_row(
            hip, shoulder, style.radius("trunk", h), DEPTH_TRUNK + depth_bias, (*style.trunk_rgb, a)
        )
    )
    if style.head:
        d = (shoulder - hip) / max(np.linalg.norm(shoulder - hip), 1e-9)
        head = shoulder + d * 0.10 * h
        rows.append(
            capsule_row(
                head, head, 0.062 * h, DEPTH_TRUNK + depth_bias - 0.01, (*style.head_rgb, a)
            )
        )
    if style.joints:
        rows.append(
            capsule_row(
                hip,
                hip,
                style.joint_radius_frac * h * 1.3,
                DEPTH_NEAR_LEG + depth_bias - 0.02,
                (*style.joint_rgb, a),
            )
        )
    if style.marker_diameter_frac > 0:
        rows.extend(
            marker_rows(
                marker_points or points,
                skeleton,
                near_side=near_side,
                style=style,
                colours=style.marker_colours,
            )
        )
    return rows


def head_top(points: dict[str, np.ndarray], skeleton: Skeleton) -> np.ndarray:
    """Top of the drawn head, ``(..., 2)`` m (for framing)."""
    d = points["shoulder"] - points["hip"]
    d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
    return points["shoulder"] + d * 0.162 * skeleton.height_m


def marker_layer(name: str, near_side: str) -> float:
    """Depth of a marker disc: on its own segment, hip and shoulder on the near side."""
    if name in ("hip", "shoulder"):
        return DEPTH_NEAR_MARKERS
    side = name[-1]
    return (DEPTH_NEAR_LEG if side == near_side else DEPTH_FAR_LEG) - 0.05


def marker_rows(
    points: dict[str, np.ndarray],
    skeleton: Skeleton,
    *,
    near_side: str,
    style: FigureStyle,
    colours: dict | None = None,
) -> list[list[float]]:
    """Flat coloured discs at the marker points (default colours of DESIGN.md)."""
    r = 0.5 * style.marker_diameter_frac * skeleton.height_m
    colours = colours or MARKER_COLOURS_RGB
    rows = []
    for name, rgb in colours.items():
        p = points[name]
        rows.append(
            capsule_row(
                p, p, r, marker_layer(name, near_side), (*(np.asarray(rgb) / 255.0), 1.0), MODE_FLAT
            )
        )
    return rows


def shadow_rows(
    points: dict[str, np.ndarray],
    skeleton: Skeleton,
    *,
    ground_y_m: float = 0.0,
    strength: float = 0.35,
) -> list[list[float]]:
    """Soft contact shadows on the ground: one under the body, one under each foot."""
    h = skeleton.height_m
    rows = []
    hip = points["hip"]
    rows.append(
        capsule_row(
            (hip[0] - 0.12 * h, ground_y_m),
            (hip[0] + 0.12 * h, ground_y_m),
            0.05 * h,
            DEPTH_SHADOW,
            (0, 0, 0, 0.5 * strength),
            MODE_SOFT,
        )
    )
    for side in SIDES:
        heel, toe = points[f"heel_{side}"], points[f"toe_{side}"]
        lift = max(min(heel[1], toe[1]) - ground_y_m, 0.0)
        fade = float(np.exp(-lift / (0.08 * h)))
        rows.append(
            capsule_row(
                (heel[0], ground_y_m),
                (toe[0], ground_y_m),
                0.025 * h * (1 + lift / (0.1 * h)),
                DEPTH_SHADOW,
                (0, 0, 0, strength * fade),
                MODE_SOFT,
            )
        )
    return rows


__all__ = ["GHOST_STYLE", "MODE_SHADED", "FigureStyle", "figure_rows", "marker_rows", "shadow_rows"]
