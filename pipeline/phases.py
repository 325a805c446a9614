"""Foot contacts, gait events and the phases DS / TO / SS / L of DESIGN.md."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from .skeleton import SIDES

if TYPE_CHECKING:
    from .motion import Motion


def point_contact(
    height_m: np.ndarray,
    *,
    threshold_m: float,
    min_frames: int = 3,
    slip_mps: np.ndarray | None = None,
    max_slip_mps: float = 0.8,
) -> np.ndarray:
    """1 where a sole point rests on the ground, ``(n_frames,)`` int8.

    A point is in contact while it is lower than ``threshold_m`` above the
    ground and, where ``slip_mps`` (its horizontal speed relative to the ground
    or belt) is given, slower than ``max_slip_mps``; runs (of contact or of
    flight) shorter than ``min_frames`` are merged into their neighbours, so a
    noisy crossing yields one event.
    """
    down = np.asarray(height_m) < threshold_m
    if slip_mps is not None:
        down &= np.abs(slip_mps) < max_slip_mps
    structure = np.ones(min_frames, dtype=bool)
    down = ndimage.binary_closing(down, structure=structure, border_value=0) | down
    down = ndimage.binary_opening(down, structure=structure)
    return down.astype(np.int8)


def belt_speed_mps(
    points: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    ground_m: float = 0.0,
    threshold_m: float = 0.01,
) -> float:
    """Horizontal speed of the ground under the stance foot: ~0 overground, -belt on a treadmill.

    The median horizontal velocity of the heels and toes while their foot is flat
    (heel and toe both lower than ``threshold_m``).
    """
    speeds = []
    for side in SIDES:
        heel, toe = points[f"heel_{side}"], points[f"toe_{side}"]
        flat = (heel[:, 1] - ground_m < threshold_m) & (toe[:, 1] - ground_m < threshold_m)
        for p in (heel, toe):
            speeds.append(np.gradient(p[:, 0], time_s)[flat])
    low = np.concatenate(speeds)
    return float(np.median(low)) if low.size else 0.0


def gait_phases(
    points: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    ground_m: float = 0.0,
    threshold_m: float = 0.02,
    max_slip_mps: float = 0.8,
    min_frames: int = 3,
    rest_m: dict[str, float] | None = None,
    heel_slip_gated: bool = False,
    heel_threshold_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-foot contact and the gait phase of each frame.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        Needs ``heel_l, toe_l, heel_r, toe_r`` (sole points, world frame).
    time_s : (n_frames,) float, s
    ground_m : float
        Ground height.
    threshold_m : float
        A sole point lower than this above the ground is in contact; the toe must
        also slide slower than ``max_slip_mps`` over the ground (or treadmill belt).
    rest_m : dict sole point name -> float, optional
        Each sole point's own resting height above ``ground_m`` (from
        :func:`rest_heights_m`: markers sit at different heights on the shoe, and a
        far foot seen in perspective rests higher in the image); heights are taken
        from there.
    heel_slip_gated : bool
        The heel too must be still to touch (for footage whose swing heel skims the
        floor; its strike is then the frame it stops).
    heel_threshold_m : float, optional
        The heel's own threshold (default ``threshold_m``): measured from its resting
        height it can be tight, while a toe marker at the shoe's tip rises as the
        foot rolls over the toes before it leaves.

    Returns
    -------
    contact : (n_frames, 2) int8
        Left / right foot touches the ground (heel or toe).
    phase : (n_frames,) str
        ``SS`` while one foot is off the ground; with both down, ``L`` while the
        front foot touches with its heel only, ``TO`` while the rear foot touches
        with its toe only (landing first), else ``DS``. TO / SS / L name the
        phase of the leg in swing.
    """
    belt = belt_speed_mps(points, time_s, ground_m=ground_m, threshold_m=threshold_m)

    rest_m = rest_m or {}

    def contact_of(name: str, *, gated: bool, threshold: float) -> np.ndarray:
        slip = _still_speed_mps(points[name][:, 0], time_s, belt) if gated else None
        return point_contact(
            points[name][:, 1] - ground_m - rest_m.get(name, 0.0),
            threshold_m=threshold,
            min_frames=min_frames,
            slip_mps=slip,
            max_slip_mps=max_slip_mps,
        )

    # The heel lands fast (it is still sliding at strike): height alone; the toe
    # skims the floor in mid-swing: height and slip.
    heel_threshold = threshold_m if heel_threshold_m is None else heel_threshold_m
    heel = {
        s: contact_of(f"heel_{s}", gated=heel_slip_gated, threshold=heel_threshold) for s in SIDES
    }
    toe = {s: contact_of(f"toe_{s}", gated=True, threshold=threshold_m) for s in SIDES}
    contact = np.stack([heel[s] | toe[s] for s in SIDES], axis=-1).astype(np.int8)
    n = contact.shape[0]
    phase = np.full(n, "DS", dtype="<U2")
    one_down = contact.sum(axis=1) == 1
    phase[one_down | (contact.sum(axis=1) == 0)] = "SS"
    mid_x = {s: 0.5 * (points[f"heel_{s}"][:, 0] + points[f"toe_{s}"][:, 0]) for s in SIDES}
    front_is_l = mid_x["l"] >= mid_x["r"]
    both = contact.sum(axis=1) == 2
    for front, rear, mask in (("l", "r", front_is_l), ("r", "l", ~front_is_l)):
        sel = both & mask
        landing = sel & (heel[front] == 1) & (toe[front] == 0)
        take_off = sel & ~landing & (toe[rear] == 1) & (heel[rear] == 0)
        phase[landing] = "L"
        phase[take_off] = "TO"
    return contact, phase


def rest_heights_m(
    points: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    ground_m: float = 0.0,
    still_mps: float = 0.1,
    max_rest_m: float = 0.05,
) -> dict[str, float]:
    """Each sole point's resting height above ``ground_m``: ``heel_l`` ... ``toe_r`` -> m.

    The median height of the point's still frames (slower than ``still_mps`` over the
    ground or belt) among its lowest 40 %; 0 where it is never still and low, or
    where that height is over ``max_rest_m`` (a marker on a shoe sits within a few
    centimetres of the sole: a point still higher up is a foot held in the air).
    """
    belt = belt_speed_mps(points, time_s, ground_m=ground_m, threshold_m=0.03)
    out = {}
    for side in SIDES:
        for part in ("heel", "toe"):
            name = f"{part}_{side}"
            h = points[name][:, 1] - ground_m
            speed = np.abs(_still_speed_mps(points[name][:, 0], time_s, belt))
            ok = np.isfinite(h) & np.isfinite(speed)
            if ok.sum() < 5:
                out[name] = 0.0
                continue
            rest = ok & (h <= np.quantile(h[ok], 0.4)) & (speed < still_mps)
            level = float(np.median(h[rest])) if rest.sum() >= 3 else 0.0
            out[name] = level if abs(level) <= max_rest_m else 0.0
    return out


def _still_speed_mps(x_m: np.ndarray, time_s: np.ndarray, belt_mps: float) -> np.ndarray:
    """Per frame the slower of the point's moves to and from its neighbours, over the belt.

    A point is still at a frame if it did not move since the one before or does not
    move to the next: contact then ends the frame the point starts to slide, not half
    a frame earlier as a central difference (which sees the next frame's move) would.
    """
    x = np.asarray(x_m, dtype=float)
    if x.size < 2:
        return np.zeros_like(x)
    step = np.diff(x) / np.diff(time_s) - belt_mps
    back = np.r_[step[0], step]
    ahead = np.r_[step, step[-1]]
    return np.where(np.abs(back) < np.abs(ahead), back, ahead)


def gait_events(time_s: np.ndarray, contact: np.ndarray) -> dict[str, list[float]]:
    """Heel-strike (contact onset) and toe-off (contact end) times per side, s.

    Onsets at the clip's first frame and ends at its last are not events.
    """
    t = np.asarray(time_s)
    events: dict[str, list[float]] = {}
    for i, side in enumerate(SIDES):
        d = np.diff(np.asarray(contact)[:, i].astype(int))
        events[f"heel_strike_{side}"] = [float(t[k + 1]) for k in np.flatnonzero(d == 1)]
        events[f"toe_off_{side}"] = [float(t[k + 1]) for k in np.flatnonzero(d == -1)]
    return events


def surface_height_m(x_m, stairs=(), *, ground_m: float = 0.0) -> np.ndarray:
    """Height of what a foot at ``x_m`` stands on: the ground, or the tread under it.

    ``stairs``: the treads of ``motion.json`` (``x0_m``, ``height_m``; walking +x, each
    tread running on to the next). ``x_m`` of any shape; the result has its shape.
    """
    x = np.asarray(x_m, dtype=float)
    height = np.full(x.shape, float(ground_m))
    for tread in stairs:
        height = np.where(x >= tread["x0_m"], tread["height_m"], height)
    return height


def contact_points(
    points: dict[str, np.ndarray],
    contact: np.ndarray,
    *,
    ground_m: float = 0.0,
    near_m: float = 0.005,
) -> dict[str, np.ndarray]:
    """Per side, the sole point that bears the foot's contact: ``(n_frames, 2)``, NaN when none.

    The lower of heel and toe while the foot is in contact and that point is within
    ``near_m`` of the ground.
    """
    out = {}
    for i, side in enumerate(SIDES):
        heel, toe = points[f"heel_{side}"], points[f"toe_{side}"]
        lower = np.where((heel[:, 1] <= toe[:, 1])[:, None], heel, toe)
        ok = (np.asarray(contact)[:, i] == 1) & (lower[:, 1] - ground_m < near_m)
        out[side] = np.where(ok[:, None], lower, np.nan)
    return out


def stance_skate_m(
    points: dict[str, np.ndarray], contact: np.ndarray, *, ground_m: float = 0.0
) -> np.ndarray:
    """Horizontal slide of the planted contact point between consecutive frames, m.

    Only steps where the same point (heel or toe) of a foot bears contact in both
    frames count; returns the flat array of slides (mean it for "mm per frame").
    """
    slides = []
    bearing = contact_points(points, contact, ground_m=ground_m)
    for side in SIDES:
        heel, toe = points[f"heel_{side}"], points[f"toe_{side}"]
        heel_low = heel[:, 1] <= toe[:, 1]
        cp = bearing[side]
        same = np.isfinite(cp[1:, 0]) & np.isfinite(cp[:-1, 0]) & (heel_low[1:] == heel_low[:-1])
        slides.append(np.abs(np.diff(cp[:, 0]))[same])
    return np.concatenate(slides)


def swing_side(motion: Motion) -> np.ndarray:
    """``(n_frames,)`` str: ``l``/``r`` for the leg in swing, ``""`` in DS, ``lr`` in flight."""
    contact = np.asarray(motion.contact)
    phase = np.asarray(motion.phase)
    pts = motion.points()
    mid_x = {s: 0.5 * (pts[f"heel_{s}"][:, 0] + pts[f"toe_{s}"][:, 0]) for s in SIDES}
    front = np.where(mid_x["l"] >= mid_x["r"], "l", "r")
    rear = np.where(front == "l", "r", "l")
    side = np.full(len(phase), "", dtype="<U2")
    ss = phase == "SS"
    off_l, off_r = contact[:, 0] == 0, contact[:, 1] == 0
    side[ss & off_l & ~off_r] = "l"
    side[ss & off_r & ~off_l] = "r"
    side[ss & off_l & off_r] = "lr"
    side[phase == "TO"] = rear[phase == "TO"]
    side[phase == "L"] = front[phase == "L"]
    return side


def runs(labels: np.ndarray) -> list[tuple[str, int, int]]:
    """Maximal runs ``(label, a, b)`` of equal labels, frames ``[a, b)``."""
    labels = np.asarray(labels)
    if len(labels) == 0:
        return []
    cuts = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, len(labels)]
    return [(str(labels[a]), int(a), int(b)) for a, b in zip(starts, ends, strict=True)]
