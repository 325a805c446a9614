"""The planar seven-segment biped: segment names, lengths, markers and anthropometry.

Segment angle convention (DESIGN.md): direction from the proximal to the distal
point, counter-clockwise from +x, radians. Thigh hanging down = -pi/2, trunk
upright = +pi/2, flat foot = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

#: Standard gravity, m/s².
GRAVITY_MPS2 = 9.81
SIDES = ("l", "r")
SEGMENTS = ("trunk", "thigh_l", "shank_l", "foot_l", "thigh_r", "shank_r", "foot_r")
MARKERS = (
    "shoulder",
    "hip",
    "knee_l",
    "ankle_l",
    "heel_l",
    "toe_l",
    "knee_r",
    "ankle_r",
    "heel_r",
    "toe_r",
)

# (proximal point, distal point) of each segment; the foot runs heel -> toe.
SEGMENT_POINTS = MappingProxyType(
    {
        "trunk": ("hip", "shoulder"),
        **{f"thigh_{s}": ("hip", f"knee_{s}") for s in SIDES},
        **{f"shank_{s}": (f"knee_{s}", f"ankle_{s}") for s in SIDES},
        **{f"foot_{s}": (f"heel_{s}", f"toe_{s}") for s in SIDES},
    }
)

# Where each marker sits: (segment, fraction of the way from its proximal to its distal
# point). Heel and toe sit on the sole's edge, so their height is the foot's clearance.
MARKER_PLACEMENT = MappingProxyType(
    {
        "shoulder": ("trunk", 1.0),
        "hip": ("trunk", 0.0),
        **{f"knee_{s}": (f"thigh_{s}", 1.0) for s in SIDES},
        **{f"ankle_{s}": (f"shank_{s}", 1.0) for s in SIDES},
        **{f"heel_{s}": (f"foot_{s}", 0.0) for s in SIDES},
        **{f"toe_{s}": (f"foot_{s}", 1.0) for s in SIDES},
    }
)

# Default colours of DESIGN.md, RGB 0..255.
MARKER_COLOURS_RGB = MappingProxyType(
    {
        "shoulder": (255, 220, 0),
        "hip": (255, 220, 0),
        **{f"{p}_l": (0, 200, 60) for p in ("knee", "ankle", "heel", "toe")},
        **{f"{p}_r": (230, 0, 200) for p in ("knee", "ankle", "heel", "toe")},
    }
)

# Winter (2009), "Biomechanics and Motor Control of Human Movement", table 4.1:
# mass fraction of body mass, centre of mass from the proximal end as a fraction
# of segment length, radius of gyration about the centre of mass / segment length.
# "trunk" is Winter's HAT (head, arms, trunk; greater trochanter -> glenohumeral).
ANTHROPOMETRY = MappingProxyType(
    {
        "trunk": {"mass_fraction": 0.678, "com_from_proximal": 0.626, "gyration_about_com": 0.496},
        "thigh": {"mass_fraction": 0.100, "com_from_proximal": 0.433, "gyration_about_com": 0.323},
        "shank": {"mass_fraction": 0.0465, "com_from_proximal": 0.433, "gyration_about_com": 0.302},
        "foot": {"mass_fraction": 0.0145, "com_from_proximal": 0.50, "gyration_about_com": 0.475},
    }
)

# Segment lengths as fractions of standing height (Drillis & Contini, via Winter fig. 4.1).
LENGTH_FRACTIONS = MappingProxyType(
    {
        "trunk": 0.288,  # hip (0.530 H) to shoulder (0.818 H)
        "thigh": 0.245,
        "shank": 0.246,
        "foot": 0.152,
    }
)
ANKLE_HEIGHT_FRACTION = 0.039
ANKLE_ALONG_FOOT_FRACTION = 0.25  # ankle above a point a quarter of the way heel -> toe


def segment_kind(segment: str) -> str:
    """``"thigh_l"`` -> ``"thigh"``; ``"trunk"`` -> ``"trunk"``."""
    return segment.split("_")[0]


@dataclass(frozen=True)
class Skeleton:
    """Segment lengths and the ankle's place in the foot frame.

    Parameters
    ----------
    segment_lengths_m : mapping segment name -> length, m
        One entry per name in ``SEGMENTS``; ``foot_*`` is the heel-to-toe distance.
    ankle_in_foot_m : (2,) float, m
        Ankle position in the foot frame (origin at the heel marker, x along
        heel -> toe, y up), the same for both feet.
    """

    segment_lengths_m: MappingProxyType = field(default_factory=dict)
    ankle_in_foot_m: tuple[float, float] = (0.065, 0.07)

    def __post_init__(self) -> None:
        lengths = dict(self.segment_lengths_m)
        missing = [s for s in SEGMENTS if s not in lengths]
        if missing:
            raise ValueError(f"segment lengths missing for {', '.join(missing)}")
        for name, value in lengths.items():
            if name not in SEGMENTS:
                raise ValueError(f"unknown segment {name!r}")
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"segment length of {name} must be positive, got {value}")
        object.__setattr__(
            self, "segment_lengths_m", MappingProxyType({s: float(lengths[s]) for s in SEGMENTS})
        )
        ax, ay = (float(v) for v in self.ankle_in_foot_m)
        if not (np.isfinite(ax) and np.isfinite(ay)):
            raise ValueError("ankle_in_foot_m must be finite")
        object.__setattr__(self, "ankle_in_foot_m", (ax, ay))

    @classmethod
    def from_height(cls, height_m: float) -> Skeleton:
        """Anthropometric default skeleton for a standing height."""
        if not np.isfinite(height_m) or height_m <= 0:
            raise ValueError(f"height must be positive, got {height_m}")
        lengths = {s: LENGTH_FRACTIONS[segment_kind(s)] * height_m for s in SEGMENTS}
        foot = lengths["foot_l"]
        return cls(lengths, (ANKLE_ALONG_FOOT_FRACTION * foot, ANKLE_HEIGHT_FRACTION * height_m))

    def length(self, segment: str) -> float:
        return self.segment_lengths_m[segment]

    @property
    def leg_length_m(self) -> float:
        """Hip to sole with straight legs (left side)."""
        return self.length("thigh_l") + self.length("shank_l") + self.ankle_in_foot_m[1]

    @property
    def height_m(self) -> float:
        """Standing height implied by the segments (sole to shoulder, plus the head)."""
        standing_shoulder = self.leg_length_m + self.length("trunk")
        return standing_shoulder / (1.0 - 0.182)  # shoulder sits at 0.818 H

    def scaled(self, factor: float) -> Skeleton:
        """The same proportions, every length times ``factor``."""
        return Skeleton(
            {s: v * factor for s, v in self.segment_lengths_m.items()},
            tuple(v * factor for v in self.ankle_in_foot_m),
        )


def segment_masses_kg(body_mass_kg: float) -> dict[str, float]:
    """Mass of each segment of ``SEGMENTS`` for a body mass (Winter fractions)."""
    return {s: ANTHROPOMETRY[segment_kind(s)]["mass_fraction"] * body_mass_kg for s in SEGMENTS}
