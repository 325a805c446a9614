"""The sample walks made from the reference gait: looped, overground, planted, scuffing.

Each step is a pure function of a ``Motion``; ``walk_gaits`` chains them into the
two walks that ``python -m pipeline.film.samples`` films (see ``pipeline.film.samples``).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BPoly

from ..core.motion import Motion, forward_kinematics, leg_ik
from ..core.phases import SOLE_HEIGHT_RULE, belt_speed_mps, gait_events, gait_phases
from ..core.skeleton import SEGMENTS

SCUFF_DEPTH_M = 0.016  # "at least 1.5 cm" with margin for rounding
MAX_STRIDE_S = 2.0


def _seg(name: str) -> int:
    return SEGMENTS.index(name)


def looped_gait(motion: Motion, *, seconds: float) -> Motion:
    """Repeat whole strides of a treadmill gait to ``seconds``, seamless at the joins.

    One stride runs between two right heel strikes; the residual mismatch of its
    end against its start is spread linearly over the stride, so angles and the
    hip (height, and its drift on the treadmill) are periodic. The stride's
    duration is ``source["stride_s"]``.
    """
    strikes = motion.events.get("heel_strike_r", [])
    if len(strikes) < 2:
        raise ValueError("the gait needs two right heel strikes to loop a stride")
    i0, i1 = (int(np.searchsorted(motion.time_s, s)) for s in strikes[:2])
    ang = motion.angles_rad[i0 : i1 + 1].copy()
    hip = motion.hip_xy_m[i0 : i1 + 1].copy()
    ramp = np.linspace(0, 1, len(ang))[:, None]
    ang -= ramp * (ang[-1] - ang[0])
    hip -= ramp * (hip[-1] - hip[0])
    ang, hip = ang[:-1], hip[:-1]
    dt = 1.0 / motion.fps
    n = round(seconds / dt) + 1
    reps = int(np.ceil(n / len(ang)))
    angles = np.concatenate([ang] * reps)[:n]
    hip_xy = np.concatenate([hip] * reps)[:n]
    time_s = np.arange(n) * dt
    pts = forward_kinematics(angles, hip_xy, motion.skeleton)
    contact, phase = gait_phases(pts, time_s, rule=SOLE_HEIGHT_RULE)
    return Motion(
        time_s=time_s,
        hip_xy_m=hip_xy,
        angles_rad=angles,
        skeleton=motion.skeleton,
        contact=contact,
        phase=phase,
        events=gait_events(time_s, contact),
        source={**motion.source, "looped_strides": reps, "stride_s": (len(ang)) * dt},
        extra=dict(motion.extra),
    )


def with_overground(motion: Motion) -> Motion:
    """The treadmill gait walked overground: the hip advances at the belt speed.

    A foot on a treadmill moves with the belt, so adding the belt speed (measured
    from the flat stance feet) to the hip plants it.
    """
    t = motion.time_s
    belt = belt_speed_mps(motion.points(), t)
    hip = motion.hip_xy_m.copy()
    hip[:, 0] += -belt * (t - t[0])
    source = {**motion.source, "treadmill": False, "overground_speed_mps": -belt}
    return _with_phases(motion.with_(hip_xy_m=hip, source=source))


def planted_landings(
    motion: Motion,
    *,
    approach_s: float = 0.15,
    touchdown_mps: float = 0.5,
    still_m: float = 0.001,
    near_m: float = 0.005,
) -> Motion:
    """Each landing heel brought down where it stops, instead of sliding in on the floor.

    The reference's rigid-foot heel point reaches the floor while the real, rounded
    heel is still rolling in, so it slides up to 4 cm a frame over the first frames
    of contact. For every heel strike the heel path from ``approach_s`` before it to
    the first frame it is still (slides less than ``still_m`` a frame, lower than
    ``near_m``) is replaced by quintic Hermite curves that match the original path's
    position, velocity and acceleration at the start and end still horizontally
    and descending at ``touchdown_mps`` (the heel strike). The foot keeps its angle;
    thigh and shank follow by leg inverse kinematics from the unchanged hip.
    Contacts, phases and events are recomputed.
    """
    t = motion.time_s
    pts = motion.points()
    angles = motion.angles_rad.copy()
    sk = motion.skeleton
    lead = round(approach_s * motion.fps)
    for side in "lr":
        heel, ankle = pts[f"heel_{side}"], pts[f"ankle_{side}"]
        vel = np.gradient(heel, t, axis=0)
        acc = np.gradient(vel, t, axis=0)
        still = np.r_[False, np.abs(np.diff(heel[:, 0])) < still_m] & (heel[:, 1] < near_m)
        contact = motion.contact[:, "lr".index(side)].astype(int)
        for strike in np.flatnonzero(np.diff(contact) == 1) + 1:
            start = strike - lead
            stops = np.flatnonzero(still[strike : strike + 2 * lead])
            if start < 1 or not stops.size:
                continue  # a landing cut by the clip's start, or one already planted
            stop = strike + int(stops[0])
            span = np.arange(start, stop + 1)
            ends = ([heel[stop, 0], 0.0, 0.0], [heel[stop, 1], -touchdown_mps, 0.0])
            path = np.stack(
                [
                    BPoly.from_derivatives(
                        [t[start], t[stop]],
                        [[heel[start, d], vel[start, d], acc[start, d]], ends[d]],
                    )(t[span])
                    for d in range(2)
                ],
                axis=-1,
            )
            th, sh = leg_ik(
                motion.hip_xy_m[span],
                path + ankle[span] - heel[span],
                sk.length(f"thigh_{side}"),
                sk.length(f"shank_{side}"),
            )
            for j, new in ((_seg(f"thigh_{side}"), th), (_seg(f"shank_{side}"), sh)):
                angles[span, j] = new + 2 * np.pi * np.round((angles[span, j] - new) / (2 * np.pi))
    return _with_phases(motion.with_(angles_rad=angles))


def excerpt(motion: Motion, *, start_s: float, seconds: float) -> Motion:
    """``seconds`` of the motion from ``start_s``, its clock and hip travel restarted at 0."""
    k = int(np.searchsorted(motion.time_s, start_s - 0.5 / motion.fps))
    part = motion.frames(k, k + round(seconds * motion.fps) + 1)
    hip = part.hip_xy_m.copy()
    hip[:, 0] -= hip[0, 0] - motion.hip_xy_m[0, 0]
    return _with_phases(part.with_(time_s=part.time_s - part.time_s[0], hip_xy_m=hip))


def _with_phases(motion: Motion) -> Motion:
    t = motion.time_s
    contact, phase = gait_phases(motion.points(), t, rule=SOLE_HEIGHT_RULE)
    return motion.with_(contact=contact, phase=phase, events=gait_events(t, contact))


def walk_gaits(reference: Motion, *, seconds: float) -> tuple[Motion, Motion, dict]:
    """The clean and the scuffing sample walks of ``seconds`` from a treadmill reference.

    Whole strides looped, walked overground, landings planted; one stride more is
    made first and dropped, so the clip's first landing is planted as well. The
    scuffing walk and its defect report come from ``scuffing_gait``.
    """
    looped = with_overground(looped_gait(reference, seconds=seconds + MAX_STRIDE_S))
    stride_s = looped.source["stride_s"]
    if stride_s > MAX_STRIDE_S:
        raise ValueError(f"a stride of {stride_s:.2f} s is too slow for a walk")
    clean = excerpt(planted_landings(looped), start_s=stride_s, seconds=seconds)
    scuff, report = scuffing_gait(clean)
    return clean, scuff, report


def swing_intervals(motion: Motion, side: str) -> list[tuple[int, int]]:
    """Frame ranges ``[i0, i1)`` where the foot of ``side`` is off the ground."""
    c = motion.contact[:, "lr".index(side)]
    d = np.diff(np.r_[1, c, 1])
    return list(zip(np.flatnonzero(d == -1), np.flatnonzero(d == 1), strict=True))


def _reduced_knee_swing(
    motion: Motion, side: str, i0: int, i1: int, reduction: float
) -> tuple[float, np.ndarray]:
    """Angles of frames ``[i0, i1)`` with the swing knee's flexion scaled by
    ``1 - reduction * sin^2(pi s)`` (the foot keeps its angle to the shank), and the
    lowest toe height they give."""
    th, sh, ft = (_seg(f"{k}_{side}") for k in ("thigh", "shank", "foot"))
    trial = motion.angles_rad[i0:i1].copy()
    s = np.linspace(0, 1, i1 - i0 + 2)[1:-1]
    flex = trial[:, th] - trial[:, sh]
    new_shank = trial[:, th] - flex * (1 - reduction * np.sin(np.pi * s) ** 2)
    trial[:, ft] += new_shank - trial[:, sh]
    trial[:, sh] = new_shank
    pts = forward_kinematics(trial, motion.hip_xy_m[i0:i1], motion.skeleton)
    return float(pts[f"toe_{side}"][:, 1].min()), trial


def scuffing_gait(motion: Motion, *, depth_m: float = SCUFF_DEPTH_M) -> tuple[Motion, dict]:
    """Reduce swing-knee flexion until every swing toe dips ``depth_m`` below the ground.

    Knee flexion over a swing ``[t0, t1]`` is scaled by ``1 - a * sin^2(pi s)``
    (s the swing's normalised time); the foot keeps its angle to the shank; ``a``
    is found per swing by bisection. Contacts and phases are those of the original.
    """
    angles = motion.angles_rad.copy()
    report = []
    for side in "lr":
        for i0, i1 in swing_intervals(motion, side):
            if i0 == 0 or i1 >= motion.n_frames:
                continue  # swings cut by the clip's ends
            lo, hi = 0.0, 1.0
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                low, _ = _reduced_knee_swing(motion, side, i0, i1, mid)
                lo, hi = (mid, hi) if low > -depth_m else (lo, mid)
            low, angles[i0:i1] = _reduced_knee_swing(motion, side, i0, i1, hi)
            report.append(
                {
                    "side": side,
                    "t0_s": float(motion.time_s[i0]),
                    "t1_s": float(motion.time_s[i1 - 1]),
                    "knee_reduction": hi,
                    "min_toe_y_m": low,
                }
            )
    defect = {**motion.source, "defect": "reduced swing-knee flexion"}
    return motion.with_(angles_rad=angles, source=defect), {"swings": report}
