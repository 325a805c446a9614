"""Labelling detections with marker names, frame by frame.

Markers of one colour form a group (default: the yellow trunk pair and one group per
leg, so the legs can never swap). Alive tracks are continued by constant-velocity
prediction and optimal assignment (Hungarian, gated); a group whose tracks are lost is
(re)acquired only when all its markers are seen at once, by the skeleton's geometry:
shoulder above hip; knee highest, then ankle; of the two lowest, the heel is the one
horizontally nearer the ankle (the ankle sits over the back of the foot), the toe the
other. A fully seen group is checked against the same geometry every frame.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

_ROLE_ORDER = ("shoulder", "hip", "knee", "ankle", "heel", "toe")


def role(name: str) -> str:
    return name.split("_")[0]


def geometric_labels(names: list[str], points: np.ndarray) -> dict[str, int] | None:
    """Assign ``points (k, 2)`` (k == len(names)) to ``names`` by the skeleton's geometry."""
    roles = [role(n) for n in names]
    order = np.argsort(points[:, 1])  # top (small v) first
    if set(roles) == {"shoulder", "hip"}:
        return {
            names[roles.index("shoulder")]: int(order[0]),
            names[roles.index("hip")]: int(order[1]),
        }
    if set(roles) == {"knee", "ankle", "heel", "toe"}:
        knee, ankle, low_a, low_b = (int(i) for i in order)
        near_a = abs(points[low_a, 0] - points[ankle, 0])
        near_b = abs(points[low_b, 0] - points[ankle, 0])
        heel, toe = (low_a, low_b) if near_a <= near_b else (low_b, low_a)
        idx = {"knee": knee, "ankle": ankle, "heel": heel, "toe": toe}
        return {n: idx[r] for n, r in zip(names, roles, strict=True)}
    if len(names) == 1:
        return {names[0]: 0}
    return _ordered_labels(names, roles, points, order)


def _ordered_labels(names, roles, points, order) -> dict[str, int] | None:
    """Any other group (some of its markers found by tags): top to bottom in the
    skeleton's order; a heel and toe pair told apart by the ankle (or knee) above."""
    rank = {r: i for i, r in enumerate(_ROLE_ORDER)}
    rank["toe"] = rank["heel"]
    if len(set(roles)) < len(roles) or not set(roles) <= set(rank):
        return None
    by_rank = sorted(range(len(names)), key=lambda j: rank[roles[j]])
    out = {names[j]: int(order[k]) for k, j in enumerate(by_rank)}
    if {"heel", "toe"} <= set(roles):
        above = next((r for r in ("ankle", "knee") if r in roles), None)
        if above is None:
            return None
        ref = points[out[names[roles.index(above)]], 0]
        heel, toe = names[roles.index("heel")], names[roles.index("toe")]
        a, b = out[heel], out[toe]
        if abs(points[a, 0] - ref) > abs(points[b, 0] - ref):
            out[heel], out[toe] = b, a
    return out


def geometry_ok(labels: dict[str, np.ndarray]) -> bool:
    """Whether a fully seen group's positions obey the skeleton's vertical order."""
    by_role = {role(n): p for n, p in labels.items()}
    if {"shoulder", "hip"} <= set(by_role):
        return by_role["shoulder"][1] < by_role["hip"][1]
    if {"knee", "ankle", "heel", "toe"} <= set(by_role):
        k, a = by_role["knee"], by_role["ankle"]
        return k[1] < a[1] < max(by_role["heel"][1], by_role["toe"][1]) + 2.0
    return True


class GroupTracker:
    """Tracks the markers of one colour through a clip."""

    def __init__(self, names: list[str], *, gate_px: float, coast_frames: int) -> None:
        self.names = list(names)
        self.gate_px = gate_px
        self.coast_frames = coast_frames
        self.last = np.full((len(names), 2), np.nan)
        self.velocity = np.zeros((len(names), 2))
        self.missed = np.full(len(names), 10**9)

    def _predict(self) -> np.ndarray:
        return self.last + self.velocity * np.minimum(self.missed, self.coast_frames)[:, None]

    def update(self, detections: np.ndarray) -> np.ndarray:
        """Rows ``(n, c)`` of this frame (NaN where not seen) from detections ``(k, c)``.

        Columns 0 and 1 are the position (px); further columns (e.g. the blob's area)
        travel with the assignment.
        """
        n = len(self.names)
        rows_in = detections
        detections = rows_in[:, :2]
        out_rows = np.full((n, rows_in.shape[1]), np.nan)
        out = np.full((n, 2), np.nan)
        chosen = np.full(n, -1)
        alive = self.missed <= self.coast_frames
        if len(detections) == n and (not alive.all() or n == 1):
            labels = geometric_labels(self.names, detections)
            if labels is not None:
                for j, name in enumerate(self.names):
                    chosen[j] = labels[name]
                    out[j] = detections[labels[name]]
        elif alive.any() and len(detections):
            pred = self._predict()
            rows = np.flatnonzero(alive)
            gap = pred[rows, None, :] - detections[None, :, :]
            cost = np.hypot(gap[..., 0], gap[..., 1])
            gate = self.gate_px * (1 + 0.5 * np.minimum(self.missed[rows], 4))[:, None]
            cost = np.where(cost > gate, 1e6, cost)
            r, c = linear_sum_assignment(cost)
            for i, k in zip(r, c, strict=True):
                if cost[i, k] < 1e6:
                    chosen[rows[i]] = k
                    out[rows[i]] = detections[k]
        seen = np.isfinite(out[:, 0])
        if seen.all() and n > 1:
            full = {name: out[j] for j, name in enumerate(self.names)}
            if not geometry_ok(full):
                labels = geometric_labels(self.names, out.copy())
                if labels is not None:
                    src, src_k = out.copy(), chosen.copy()
                    for j, name in enumerate(self.names):
                        out[j] = src[labels[name]]
                        chosen[j] = src_k[labels[name]]
        # the track state: velocity from consecutive measurements only
        steady = seen & (self.missed == 0)
        self.velocity[steady] = out[steady] - self.last[steady]
        self.velocity[seen & (self.missed > self.coast_frames)] = 0.0
        self.last[seen] = out[seen]
        self.missed = np.where(seen, 0, self.missed + 1)
        picked = chosen >= 0
        out_rows[picked] = rows_in[chosen[picked]]
        return out_rows
