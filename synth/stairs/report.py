"""What ``rotosynth stairs`` measures on a synthesised climb (``stairs_report.json``)."""

from __future__ import annotations

import itertools

import numpy as np

from pipeline.core.motion import Motion
from pipeline.core.phases import runs, surface_height_m
from pipeline.core.skeleton import SEGMENTS, SIDES

from .geometry import MIN_BEARING_FRACTION

SOLE_SAMPLES = 21
DEPTH_STEP_M = 0.001  # sole points this far apart for the depth: the depth is
# 1-Lipschitz along the sole, so its maximum is missed by at most half of this
_FAR_M = 1e6  # the ground before the first tread, and the last tread, run this far


def sole_points(pts: dict, side: str, *, n: int = SOLE_SAMPLES) -> np.ndarray:
    """``n`` points along the sole heel → toe, ``(n_frames, n, 2)`` m."""
    s = np.linspace(0.0, 1.0, n)[None, :, None]
    heel, toe = pts[f"heel_{side}"][:, None], pts[f"toe_{side}"][:, None]
    return heel + s * (toe - heel)


def _surface_pieces(treads: list[dict]) -> list[tuple[float, float, float]]:
    """The surface :func:`surface_height_m` gives, as flat pieces ``(x0_m, x1_m,
    height_m)`` in +x order: the ground before the first tread, then each tread running
    on to the next (the last to :data:`_FAR_M`)."""
    starts = [-_FAR_M] + [float(t["x0_m"]) for t in treads] + [_FAR_M]
    heights = [0.0] + [float(t["height_m"]) for t in treads]
    return [(starts[i], starts[i + 1], heights[i]) for i in range(len(heights))]


def depth_in_stairs_m(xy_m: np.ndarray, treads: list[dict]) -> np.ndarray:
    """How far each point lies inside the stairs' solid: its distance to the nearest
    point of the surface (tread or riser, in any direction), 0 outside.

    ``xy_m`` ``(..., 2)`` m; returns ``(...)`` m. A point a few mm behind a riser is
    that few mm deep, not its depth under the tread above.
    """
    x, y = xy_m[..., 0], xy_m[..., 1]
    pieces = _surface_pieces(treads)
    dist = np.full(x.shape, np.inf)
    for x0, x1, h in pieces:  # the flat pieces (treads, ground)
        dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
        dist = np.minimum(dist, np.hypot(dx, y - h))
    for (_, x_riser, h0), (_, _, h1) in itertools.pairwise(pieces):  # the risers
        dy = np.maximum(np.maximum(min(h0, h1) - y, y - max(h0, h1)), 0.0)
        dist = np.minimum(dist, np.hypot(x - x_riser, dy))
    return np.where(y < surface_height_m(x, treads), dist, 0.0)


def max_depth_in_stairs_m(pts: dict, treads: list[dict]) -> float:
    """The deepest any sole point (heel to toe, :data:`DEPTH_STEP_M` apart) goes into
    the stairs in any frame (:func:`depth_in_stairs_m`), m."""
    depth = 0.0
    for side in SIDES:
        foot_m = float(np.max(np.linalg.norm(pts[f"toe_{side}"] - pts[f"heel_{side}"], axis=1)))
        sole = sole_points(pts, side, n=int(np.ceil(foot_m / DEPTH_STEP_M)) + 1)
        depth = max(depth, float(np.max(depth_in_stairs_m(sole, treads))))
    return depth


def _nosings(treads: list[dict]) -> list[tuple[float, float]]:
    """Each edge where the surface steps, ``(x_m, height_m)`` at the upper side's height."""
    out = [(float(treads[0]["x0_m"]), float(treads[0]["height_m"]))]
    for lower, upper in itertools.pairwise(treads):
        if upper["height_m"] != lower["height_m"]:
            out.append((float(upper["x0_m"]), float(max(lower["height_m"], upper["height_m"]))))
    return out


def _tread_at(treads: list[dict], x: float) -> dict:
    """The tread under ``x`` (the ground before the first one when none)."""
    under = [t for t in treads if t["x0_m"] <= x]
    if under:
        return under[-1]
    return {"x0_m": -np.inf, "x1_m": treads[0]["x0_m"], "height_m": 0.0}


def _landing(motion: Motion, pts: dict, treads: list[dict], side: str, a: int, b: int) -> dict:
    """One landing, the double support run ``[a, b)`` after ``side``'s swing."""
    fine = np.linspace(0.0, 1.0, 201)[:, None]
    heel, toe = pts[f"heel_{side}"][a], pts[f"toe_{side}"][a]
    sole = heel + fine * (toe - heel)
    gap = sole[:, 1] - surface_height_m(sole[:, 0], treads)
    touch = int(np.argmin(gap))
    tread = _tread_at(treads, float(sole[touch, 0]))
    # where the foot settles: the first frame of the run with the foot flat
    foot = motion.angles_rad[a:b, SEGMENTS.index(f"foot_{side}")]
    flat = np.flatnonzero(np.abs(foot) <= np.radians(0.05))
    f = a + (int(flat[0]) if flat.size else int(np.argmin(np.abs(foot))))
    heel, toe = pts[f"heel_{side}"][f], pts[f"toe_{side}"][f]
    over_m = max(tread["x0_m"] - float(heel[0]), 0.0)
    toes_over_m = max(float(toe[0]) - tread["x1_m"], 0.0)
    lo, hi = max(float(heel[0]), tread["x0_m"]), min(float(toe[0]), tread["x1_m"])
    bearing = max(hi - lo, 0.0) / float(toe[0] - heel[0])
    # the parts of the foot off the tread are over lower ones (the penetration says more)
    off_ok = all(
        float(surface_height_m(x, treads)) <= tread["height_m"] + 1e-9
        for x in (float(heel[0]), float(toe[0]))
    )
    return {
        "side": side,
        "t_s": float(motion.time_s[a]),
        "tread_height_m": tread["height_m"],
        "touchdown_along_fraction": float(fine[touch, 0]),
        "touchdown_foot_deg": float(np.degrees(foot[0])),
        "touchdown_gap_m": float(gap[touch]),
        "settled_t_s": float(motion.time_s[f]),
        "heel_x_m": float(heel[0]),
        "toe_x_m": float(toe[0]),
        "heel_over_nosing_m": over_m,
        "toes_over_edge_m": toes_over_m,
        "bearing_fraction": float(bearing),
        "within_tread": bool(
            tread["x0_m"] <= sole[touch, 0] <= tread["x1_m"]
            and off_ok
            and bearing >= MIN_BEARING_FRACTION
        ),
        "height_error_m": float(
            max(
                abs(gap[touch]),
                abs(heel[1] - tread["height_m"]),
                abs(toe[1] - tread["height_m"]),
            )
        ),
    }


def stairs_report(motion: Motion, stats: dict) -> dict:
    """Contacts on treads, penetration, nosing clearance, hip rise (< 0 down), skate,
    timing."""
    treads = list(motion.stairs)
    pts = motion.points()
    n = motion.n_frames
    depth = max_depth_in_stairs_m(pts, treads)  # the sole, every frame
    # each landing: the sole point that touches first and the tread it touches, then
    # the foot where it settles (flat): on the tread, at its height; on a going shorter
    # than the foot the heel stands over the nosing (up) or the toes over the edge (down)
    contacts = []
    phase = np.asarray(motion.phase)
    for label, a, b in runs(phase):
        if label != "DS" or a == 0:
            continue
        side = "l" if motion.contact[a - 1, 0] == 0 else "r"
        contacts.append(_landing(motion, pts, treads, side, a, b))
    # swing toe (and heel) over each nosing it passes: its height when it crosses the
    # nosing's x, above the nosing
    clearances, heel_clearances = [], []
    edges = _nosings(treads)
    for label, a, b in runs(phase):
        if label != "SS":
            continue
        side = "l" if motion.contact[a, 0] == 0 else "r"
        for point, out in (("toe", clearances), ("heel", heel_clearances)):
            xy = pts[f"{point}_{side}"][a : b + 1]
            for x, h in edges:
                cross = np.flatnonzero((xy[:-1, 0] < x) & (xy[1:, 0] >= x))
                for k in cross:
                    w = (x - xy[k, 0]) / (xy[k + 1, 0] - xy[k, 0])
                    y = xy[k, 1] + w * (xy[k + 1, 1] - xy[k, 1])
                    out.append(
                        {
                            "side": side,
                            "t_s": float(motion.time_s[a + k]),
                            "nosing_height_m": h,
                            "clearance_m": float(y - h),
                        }
                    )
    # skate: how far a planted toe (and a flat planted heel) slides per frame
    skate = []
    for i, side in enumerate(SIDES):
        on = (motion.contact[1:, i] == 1) & (motion.contact[:-1, i] == 1)
        for p in ("toe", "heel"):
            step = np.abs(np.diff(pts[f"{p}_{side}"][:, 0]))  # sliding along the tread
            height = pts[f"{p}_{side}"][1:, 1] - surface_height_m(pts[f"{p}_{side}"][1:, 0], treads)
            planted = on & (height < 0.002)
            skate.extend(step[planted])
    skate = np.asarray(skate) * 1e3
    return {
        "frames": n,
        "duration_s": float(motion.time_s[-1] - motion.time_s[0]),
        "treads": treads,
        "contacts": contacts,
        "max_penetration_m": max(depth, 0.0),
        "nosing_clearance": clearances,
        "min_nosing_clearance_m": min((c["clearance_m"] for c in clearances), default=None),
        "heel_nosing_clearance": heel_clearances,
        "min_heel_nosing_clearance_m": min(
            (c["clearance_m"] for c in heel_clearances), default=None
        ),
        "hip_rise_m": float(motion.hip_xy_m[-1, 1] - motion.hip_xy_m[0, 1]),
        # up: the top landing's height; down (ending on the ground), minus the top's
        "stairs_rise_m": float(treads[-1]["height_m"] or -treads[0]["height_m"]),
        "stance_skate_mm_per_frame": {
            "mean": float(skate.mean()) if skate.size else 0.0,
            "max": float(skate.max()) if skate.size else 0.0,
        },
        **stats,
    }


#: issue 6: no foot point inside the stairs by more than this, m
MAX_PENETRATION_M = 0.002


def climb_fault(report: dict, *, down: bool, identified: bool) -> str | None:
    """Why the climb of ``report`` (:func:`stairs_report`) goes through the stairs, in
    words, or None: a foot point deeper than :data:`MAX_PENETRATION_M` in them, or the
    toe below a nosing it crosses. ``identified``: the climb was solved on a model."""
    depth_m, nosing_m = report["max_penetration_m"], report["min_nosing_clearance_m"]
    if depth_m <= MAX_PENETRATION_M and (nosing_m is None or nosing_m >= 0):
        return None
    return (
        "the "
        + ("descent " if down else "climb ")
        + ("the model gives " if identified else "")
        + f"goes {1e3 * depth_m:.0f} mm into the stairs (toe over the nosings >= "
        + (f"{nosing_m:.3f} m)" if nosing_m is not None else "-)")
        + ("; without --model the anthropometric gravity is used" if identified else "")
    )


def plot_climb(motion: Motion, path) -> None:
    """Segment angles over the climb (SS shaded) and the feet's paths over the stairs; PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 8))
    for k, seg in enumerate(SEGMENTS):
        top.plot(motion.time_s, np.degrees(motion.angles_rad[:, k]), lw=1.1, label=seg)
    for label, a, b in runs(np.asarray(motion.phase)):
        if label == "SS":
            top.axvspan(motion.time_s[a], motion.time_s[b - 1], color="0.92", zorder=0)
    top.set_xlabel("time (s)")
    top.set_ylabel("segment angle (deg)")
    top.legend(fontsize=7, ncol=4)
    pts = motion.points()
    xs = np.linspace(pts["heel_l"][:, 0].min() - 0.3, motion.stairs[-1]["x1_m"], 400)
    bottom.fill_between(xs, surface_height_m(xs, motion.stairs), -0.05, color="0.7", step="post")
    for side, colour in (("l", "tab:green"), ("r", "tab:purple")):
        for p, style in (("toe", "-"), ("heel", ":")):
            xy = pts[f"{p}_{side}"]
            bottom.plot(xy[:, 0], xy[:, 1], style, color=colour, lw=1, label=f"{p} {side}")
    bottom.plot(motion.hip_xy_m[:, 0], motion.hip_xy_m[:, 1], color="k", lw=1, label="hip")
    bottom.set_aspect("equal")
    bottom.set_xlabel("x (m)")
    bottom.set_ylabel("y (m)")
    bottom.legend(fontsize=7, ncol=5)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
