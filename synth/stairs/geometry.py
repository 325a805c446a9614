"""The staircase of ``rotosynth stairs``: its treads, where the feet are put on them, and
the nosings a swing passes. Walking direction +x, up (a climb) or down (``down``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FIT_MARGIN_M = 0.004  # a foot this much shorter than the going stands on it whole
TOE_GAP_M = 0.02  # on a shorter going: the toe this far short of the next riser (up), the
# heel this far in front of the riser behind (down)
NOSING_INSET_M = 0.002  # down a shorter going, the foot bears (and pivots) this far inside
# the nosing edge (on it, as near as a tread lookup tells), on the ball of the foot, the
# toes over the edge
MIN_BEARING_FRACTION = 0.5  # of the foot on its tread (the ball of the foot, with room)
MIN_GOING_FOOT_FRACTION = 0.6  # the shortest going, in foot lengths: the heel over the
# nosing (or the toes over the edge going down) and the ball of the foot on the tread


@dataclass(frozen=True)
class StairSpec:
    """The staircase and the walk's timing.

    ``first_riser_x_m``: where tread 1 begins (up) or the top landing ends (down);
    ``landing_m``: depth of the top (up) or bottom (down) landing; ``down``: descend;
    ``landing_after``: a flat landing after this many steps (1 .. steps - 1), as deep as
    ``landing_m`` rounded up to whole goings (the feet keep the flight's rhythm on it).
    """

    rise_m: float
    going_m: float
    steps: int
    first_riser_x_m: float = 0.6
    landing_m: float = 0.8
    nosing_clearance_m: float = 0.045
    swing_s: float = 0.62
    double_support_s: float = 0.22
    fps: float = 60.0
    down: bool = False
    landing_after: int | None = None

    def __post_init__(self) -> None:
        if not 0.05 <= self.rise_m <= 0.25:
            raise ValueError(f"rise must be 0.05 to 0.25 m, got {self.rise_m}")
        if not 0.15 <= self.going_m <= 0.6:
            raise ValueError(f"going must be 0.15 to 0.6 m, got {self.going_m}")
        if not 1 <= self.steps <= 40:
            raise ValueError(f"steps must be 1 to 40, got {self.steps}")
        k = self.landing_after
        if k is not None and not 1 <= k <= self.steps - 1:
            raise ValueError(
                f"--landing-after must be 1 to {self.steps - 1} (a landing between two "
                f"steps of {self.steps}), got {k}"
            )

    @property
    def mid_landing_goings(self) -> int:
        """Depth of the flat landing between flights, in goings."""
        return max(math.ceil(self.landing_m / self.going_m - 1e-9), 2)

    def treads(self) -> list[dict]:
        """The treads in +x order: ``x0_m``, ``x1_m``, ``height_m``.

        Up: tread ``k`` (1..steps) at ``k`` rises, the last the top landing (the ground
        before the first riser is not listed). Down: the top landing at ``steps`` rises,
        the treads below it, and last the ground after the bottom riser (height 0).
        """
        n, g, x = self.steps, self.going_m, self.first_riser_x_m
        mid = self.mid_landing_goings * g
        out = []
        if not self.down:
            for k in range(1, n + 1):
                depth = self.landing_m if k == n else (mid if k == self.landing_after else g)
                out.append({"x0_m": x, "x1_m": x + depth, "height_m": k * self.rise_m})
                x += depth
            return out
        out.append({"x0_m": x - self.landing_m, "x1_m": x, "height_m": n * self.rise_m})
        for j in range(1, n):  # j steps down
            depth = mid if j == self.landing_after else g
            out.append({"x0_m": x, "x1_m": x + depth, "height_m": (n - j) * self.rise_m})
            x += depth
        out.append({"x0_m": x, "x1_m": x + self.landing_m, "height_m": 0.0})
        return out


@dataclass(frozen=True)
class Place:
    """Where one foot is put, flat: ``heel`` ``(2,)`` m, and the sole point it bears and
    pivots on, ``along_m`` from the heel (the toe, or inside the nosing going down)."""

    heel: np.ndarray
    along_m: float
    foot_m: float

    @property
    def toe(self) -> np.ndarray:
        return self.heel + np.array([self.foot_m, 0.0])

    @property
    def pivot(self) -> np.ndarray:
        return self.heel + np.array([self.along_m, 0.0])


def _on_stretch(x0: float, going: float, foot_m: float, *, down: bool) -> float:
    """Heel x of a foot on a stretch of one going starting at ``x0``: centred if it fits,
    else the toe ``TOE_GAP_M`` short of its end (up) or the heel that far from its start
    (down)."""
    if going - foot_m >= FIT_MARGIN_M:
        return x0 + 0.5 * (going - foot_m)
    return x0 + TOE_GAP_M if down else x0 + going - TOE_GAP_M - foot_m


def places(spec: StairSpec, foot_m: float) -> list[Place]:
    """The feet's places in walk order: the start (both feet), one per going of each tread
    (a flight's tread holds one, a landing several), the end (both feet)."""
    g, down = spec.going_m, spec.down
    treads = spec.treads()
    out = []
    if not down:
        heel = np.array([spec.first_riser_x_m - foot_m - 0.06, 0.0])
        out.append(Place(heel, foot_m, foot_m))
    for i, tr in enumerate(treads):
        first, last = i == 0, i == len(treads) - 1
        if down and first:  # the top landing: its last going, at the edge
            starts = [tr["x1_m"] - g]
        elif (not down and last) or (down and last):  # the top (up) / ground (down): one
            starts = [tr["x0_m"]]
        else:
            starts = [tr["x0_m"] + m * g for m in range(round((tr["x1_m"] - tr["x0_m"]) / g))]
        for x0 in starts:
            heel = np.array([_on_stretch(x0, g, foot_m, down=down), tr["height_m"]])
            along = foot_m
            if down and heel[0] + foot_m > tr["x1_m"] and not last:  # toes over the edge
                along = tr["x1_m"] - NOSING_INSET_M - heel[0]
            out.append(Place(heel, along, foot_m))
    return out


def nosings(spec: StairSpec) -> list[np.ndarray]:
    """The nosings ``(2,)`` m in +x order: each edge where the surface steps, at the
    upper tread's height (up: treads' fronts ``x0_m``; down: their ends ``x1_m``)."""
    treads = spec.treads()
    if not spec.down:
        return [np.array([t["x0_m"], t["height_m"]]) for t in treads]
    return [np.array([t["x1_m"], t["height_m"]]) for t in treads[:-1]]


def nosings_between(spec: StairSpec, a: Place, b: Place) -> list[np.ndarray]:
    """The nosings a swing from place ``a`` to place ``b`` passes: up, those its toe
    passes; down, those its heel passes (the toes may start over the edge)."""
    lo, hi = (a.toe[0], b.toe[0]) if not spec.down else (a.heel[0], b.heel[0])
    return [n for n in nosings(spec) if lo < n[0] <= hi]
