"""Foot contacts, gait events and the phases DS / TO / SS / L of DESIGN.md."""

from __future__ import annotations

from dataclasses import dataclass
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


@dataclass(frozen=True)
class ContactRule:
    """When a sole point (heel or toe) bears the foot.

    A point touches while it is lower than its threshold above its resting height
    (``from_rest``; :func:`rest_heights_m`: markers sit at different heights on the
    shoe, and a far foot seen in perspective rests higher in the image) and, where
    gated, slides slower than ``max_slip_mps`` over the ground or treadmill belt.

    threshold_m : the toe's threshold (and the heel's without ``heel_threshold_m``)
    heel_threshold_m : the heel's own threshold: measured from its resting height it
        can be tight, while a toe marker at the shoe's tip rises as the foot rolls
        over the toes before it leaves
    max_slip_mps : the slip a bearing point stays under (the toe always; the heel
        with ``heel_slip_gated``, for feet whose swing heel skims the floor, its
        strike then being the frame it stops)
    heel_slip_share, toe_slip_share : where given, the point's slip limit is this share
        of its own swing speed (:func:`swing_speed_mps`) instead of ``max_slip_mps``: a
        limit that scales with the subject's pace (:data:`LAB_RULE`)
    min_frames : contact or flight runs shorter than this merge into their neighbours
    """

    threshold_m: float = 0.02
    heel_threshold_m: float | None = 0.008
    max_slip_mps: float = 0.8
    from_rest: bool = True
    heel_slip_gated: bool = True
    heel_slip_share: float | None = None
    toe_slip_share: float | None = None
    min_frames: int = 3


#: For figures whose heel and toe points are the sole itself (the rendered samples,
#: simulated bipeds): height alone, 2 cm, from the ground.
SOLE_HEIGHT_RULE = ContactRule(heel_threshold_m=None, from_rest=False, heel_slip_gated=False)

#: For gait-lab markers (C3D, TRC, BVH): slip limits as shares of each point's swing
#: speed, after Ghoussayni et al. (Gait & Posture 20, 2004: 266-272), who time heel
#: strike and toe off by the heel and forefoot markers' sagittal speed crossing a
#: threshold. A fixed one fails across paces: at the force plates' first loaded frame
#: the heel marker still moves at 8-17 % of its swing speed (the foot turns about the
#: heel's contact below it), the forefoot marker, turning with the foot about the shoe's
#: tip, at 20-48 % in the last loaded one (both Plug-in Gait trials of ../shared/data/lab;
#: any shares in 0.10-0.20 and 0.40-0.50 keep their events within 20 ms, RESULTS.md).
LAB_RULE = ContactRule(heel_slip_share=0.15, toe_slip_share=0.45)


def swing_speed_mps(x_m: np.ndarray, time_s: np.ndarray, belt_mps: float) -> float:
    """A point's swing speed over the ground or belt: the 95th percentile of its
    horizontal speed, m/s (its swings' peaks, robust to a noisy frame).

    ``x_m``: ``(n_frames,)`` horizontal positions, m; ``time_s``: ``(n_frames,)``, s.
    """
    x = np.asarray(x_m, dtype=float)
    if x.size < 2:
        return 0.0
    speed = np.abs(np.gradient(x, time_s) - belt_mps)
    speed = speed[np.isfinite(speed)]
    return float(np.quantile(speed, 0.95)) if speed.size else 0.0


def sole_contacts(
    points: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    rule: ContactRule,
    ground_m: float = 0.0,
) -> dict[str, np.ndarray]:
    """Each sole point's contact, ``heel_l`` ... ``toe_r`` -> ``(n_frames,)`` int8.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        Needs ``heel_l, toe_l, heel_r, toe_r`` (sole points, world frame).
    time_s : (n_frames,) float, s
    """
    belt = belt_speed_mps(points, time_s, ground_m=ground_m, threshold_m=rule.threshold_m)
    rest = rest_heights_m(points, time_s, ground_m=ground_m) if rule.from_rest else {}
    heel_threshold = rule.threshold_m if rule.heel_threshold_m is None else rule.heel_threshold_m
    out = {}
    for side in SIDES:
        for part, threshold, gated, share in (
            ("heel", heel_threshold, rule.heel_slip_gated, rule.heel_slip_share),
            ("toe", rule.threshold_m, True, rule.toe_slip_share),
        ):
            name = f"{part}_{side}"
            x = points[name][:, 0]
            slip = _still_speed_mps(x, time_s, belt) if gated else None
            limit = rule.max_slip_mps
            if share is not None:
                limit = share * swing_speed_mps(x, time_s, belt)
            out[name] = point_contact(
                points[name][:, 1] - ground_m - rest.get(name, 0.0),
                threshold_m=threshold,
                min_frames=rule.min_frames,
                slip_mps=slip,
                max_slip_mps=limit,
            )
    return out


def gait_phases(
    points: dict[str, np.ndarray],
    time_s: np.ndarray,
    *,
    rule: ContactRule,
    ground_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-foot contact and the gait phase of each frame, from the sole points.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        Needs ``heel_l, toe_l, heel_r, toe_r`` (sole points, world frame).
    time_s : (n_frames,) float, s
    rule : how a sole point's contact is decided
    ground_m : float
        Ground height.

    Returns
    -------
    contact : (n_frames, 2) int8
        Left / right foot touches the ground (heel or toe).
    phase : (n_frames,) str
        See :func:`label_phases`.
    """
    soles = sole_contacts(points, time_s, rule=rule, ground_m=ground_m)
    contact = np.stack([soles[f"heel_{s}"] | soles[f"toe_{s}"] for s in SIDES], axis=-1).astype(
        np.int8
    )
    return contact, label_phases(points, contact, soles)


def label_phases(
    points: dict[str, np.ndarray], contact: np.ndarray, soles: dict[str, np.ndarray]
) -> np.ndarray:
    """The phase of each frame, ``(n_frames,)`` str.

    ``SS`` while one foot is off the ground; with both down, ``L`` while the front foot
    touches with its heel only, ``TO`` while the rear foot touches with its toe only
    (landing first), else ``DS``. TO / SS / L name the phase of the leg in swing.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
    contact : (n_frames, 2) int
        Left / right foot down.
    soles : dict ``heel_l`` ... ``toe_r`` -> (n_frames,) int
        Each sole point's own contact (:func:`sole_contacts`).
    """
    contact = np.asarray(contact)
    n = contact.shape[0]
    phase = np.full(n, "DS", dtype="<U2")
    phase[contact.sum(axis=1) <= 1] = "SS"
    mid_x = {s: 0.5 * (points[f"heel_{s}"][:, 0] + points[f"toe_{s}"][:, 0]) for s in SIDES}
    front_is_l = mid_x["l"] >= mid_x["r"]
    both = contact.sum(axis=1) == 2
    heel = {s: soles[f"heel_{s}"] == 1 for s in SIDES}
    toe = {s: soles[f"toe_{s}"] == 1 for s in SIDES}
    for front, rear, mask in (("l", "r", front_is_l), ("r", "l", ~front_is_l)):
        sel = both & mask
        landing = sel & heel[front] & ~toe[front]
        take_off = sel & ~landing & toe[rear] & ~heel[rear]
        phase[landing] = "L"
        phase[take_off] = "TO"
    return phase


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
