"""What ``rotosynth stairs`` measures on a synthesised climb (``stairs_report.json``)."""

from __future__ import annotations

import numpy as np

from pipeline.motion import Motion
from pipeline.phases import runs, surface_height_m
from pipeline.skeleton import SIDES

from .stairs import MIN_BEARING_FRACTION

SOLE_SAMPLES = 21


def sole_points(pts: dict, side: str) -> np.ndarray:
    """Points along the sole heel → toe, ``(n_frames, SOLE_SAMPLES, 2)`` m."""
    s = np.linspace(0.0, 1.0, SOLE_SAMPLES)[None, :, None]
    heel, toe = pts[f"heel_{side}"][:, None], pts[f"toe_{side}"][:, None]
    return heel + s * (toe - heel)


def stairs_report(motion: Motion, stats: dict) -> dict:
    """Contacts on treads, penetration, nosing clearance, hip rise, skate, timing."""
    treads = list(motion.stairs)
    pts = motion.points()
    n = motion.n_frames
    # deepest foot point inside the stairs (sole points and the ankles), every frame
    depth = 0.0
    for side in SIDES:
        sole = sole_points(pts, side)
        depth = max(depth, float(np.max(surface_height_m(sole[..., 0], treads) - sole[..., 1])))
    # each landing: the foot on the tread its toe lands on, at its height; on a going
    # shorter than the foot the heel stands over the nosing, with enough foot bearing
    contacts = []
    phase = np.asarray(motion.phase)
    for label, a, _ in runs(phase):
        if label != "DS" or a == 0:
            continue
        side = "l" if motion.contact[a - 1, 0] == 0 else "r"
        heel, toe = pts[f"heel_{side}"][a], pts[f"toe_{side}"][a]
        tread = next(
            (t for t in treads if t["x0_m"] <= toe[0] <= t["x1_m"]),
            {"x0_m": -np.inf, "x1_m": treads[0]["x0_m"], "height_m": 0.0},
        )
        over_m = max(tread["x0_m"] - float(heel[0]), 0.0)
        bearing = (float(toe[0]) - max(float(heel[0]), tread["x0_m"])) / (toe[0] - heel[0])
        contacts.append(
            {
                "side": side,
                "t_s": float(motion.time_s[a]),
                "tread_height_m": tread["height_m"],
                "heel_x_m": float(heel[0]),
                "toe_x_m": float(toe[0]),
                "heel_over_nosing_m": over_m,
                "bearing_fraction": float(bearing),
                "within_tread": bool(toe[0] <= tread["x1_m"] and bearing >= MIN_BEARING_FRACTION),
                "height_error_m": float(
                    max(abs(heel[1] - tread["height_m"]), abs(toe[1] - tread["height_m"]))
                ),
            }
        )
    # swing toe over each nosing it passes: its height when it crosses the nosing's x
    clearances = []
    for label, a, b in runs(phase):
        if label != "SS":
            continue
        side = "l" if motion.contact[a, 0] == 0 else "r"
        toe = pts[f"toe_{side}"][a : b + 1]
        for tr in treads:
            x = tr["x0_m"]
            cross = np.flatnonzero((toe[:-1, 0] < x) & (toe[1:, 0] >= x))
            for k in cross:
                w = (x - toe[k, 0]) / (toe[k + 1, 0] - toe[k, 0])
                y = toe[k, 1] + w * (toe[k + 1, 1] - toe[k, 1])
                clearances.append(
                    {
                        "side": side,
                        "t_s": float(motion.time_s[a + k]),
                        "nosing_height_m": tr["height_m"],
                        "clearance_m": float(y - tr["height_m"]),
                    }
                )
    # skate: how far a planted toe (and a flat planted heel) moves per frame
    skate = []
    for i, side in enumerate(SIDES):
        on = (motion.contact[1:, i] == 1) & (motion.contact[:-1, i] == 1)
        for p in ("toe", "heel"):
            step = np.linalg.norm(np.diff(pts[f"{p}_{side}"], axis=0), axis=-1)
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
        "hip_rise_m": float(motion.hip_xy_m[-1, 1] - motion.hip_xy_m[0, 1]),
        "stairs_rise_m": float(treads[-1]["height_m"]),
        "stance_skate_mm_per_frame": {
            "mean": float(skate.mean()) if skate.size else 0.0,
            "max": float(skate.max()) if skate.size else 0.0,
        },
        **stats,
    }


def plot_climb(motion: Motion, path) -> None:
    """Segment angles over the climb (SS shaded) and the feet's paths over the stairs; PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.skeleton import SEGMENTS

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
