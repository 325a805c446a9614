"""From marker pixels to the world: the picture's geometry (undistorted, the far leg
brought into the near plane), the ground and scale, the span of frames with the whole
body in view, and the motion with its contacts, phases and events."""

from __future__ import annotations

import numpy as np

from ..core.errors import BadInput
from ..core.filters import lowpass_record, zero_lag_lowpass_at
from ..core.motion import Motion, estimate_skeleton, segment_angles
from ..core.phases import ContactRule, gait_events, gait_phases
from ..core.resample import fill_gaps as fill_series
from ..core.skeleton import MARKERS, Skeleton
from ..formats.calibration_io import Lens
from ..formats.markers_io import MISSING
from .calibrate import faced_pixels, faced_principal_px, undistort_pixels
from .config import TrackConfig
from .parallax import bring_into_near_plane
from .postprocess import ground_line, to_world


def geometry_px(
    uv: np.ndarray, *, lens: Lens | None, parallax, far: str, video_meta: dict
) -> np.ndarray:
    """Marker pixels ``(n, 10, 2)`` as a pinhole camera with both legs in the near
    plane sees them: undistorted by ``lens`` and turned to face the walking plane by its
    ``facing_rotation`` (where it gives one), then, with ``parallax`` (camera
    distance, leg separation, m), the ``far`` leg's markers brought into the near
    plane about the principal point (the calibration's, else the image centre)."""
    # world geometry uses undistorted pixels (markers.csv keeps the source frame's)
    uv_geo = undistort_pixels(uv, lens) if lens is not None else uv
    facing = lens.facing_rotation if lens is not None else None
    if facing is not None:
        uv_geo = faced_pixels(uv_geo, lens.camera_matrix_px, facing)
    if parallax is None:
        return uv_geo
    if facing is not None:
        principal = faced_principal_px(lens.camera_matrix_px, facing)
    elif lens is not None:
        principal = lens.principal_px
    else:
        principal = ((video_meta["width"] - 1) / 2.0, (video_meta["height"] - 1) / 2.0)
    return bring_into_near_plane(
        uv_geo,
        far=far,
        camera_distance_m=parallax[0],
        leg_separation_m=parallax[1],
        principal_px=principal,
    )


#: the fewest frames of a whole body in view that make a motion (a stride's tenth)
MIN_IN_VIEW_FRAMES = 8
#: a marker first (or last) placed this share of the picture's width from its side
#: border was outside the picture before (or after), not hidden by the other leg
EDGE_SHARE = 0.125


def in_view_span(video, status: np.ndarray, uv: np.ndarray, *, width: int) -> tuple[int, int]:
    """The frames ``a:b`` with the whole body in the picture: from the first frame with
    every marker placed (seen, or filled between sightings) that walked in across a
    side border (first placed within :data:`EDGE_SHARE` of it) to the last of those
    that walk out. A marker hidden at the clip's start or end by the other leg, first
    placed inside the picture, does not shorten the span. ``BadInput`` when it holds
    too few frames."""
    n = len(status)
    a, b = 0, n
    near_edge = EDGE_SHARE * width

    def at_side_border(frame: int, i: int) -> bool:
        return not near_edge <= uv[frame, i, 0] <= width - 1 - near_edge

    for i in range(status.shape[1]):
        placed = np.flatnonzero(status[:, i] != MISSING)
        if not placed.size:
            continue
        first, last = int(placed[0]), int(placed[-1])
        if first > 0 and at_side_border(first, i):  # walked in
            a = max(a, first)
        if last < n - 1 and at_side_border(last, i):  # walks out
            b = min(b, last + 1)
    if b - a < MIN_IN_VIEW_FRAMES:
        raise BadInput(
            f"{video}: the whole body (all {len(MARKERS)} markers) is in the picture in "
            f"only {max(b - a, 0)} of {n} frames (at least {MIN_IN_VIEW_FRAMES} needed)"
        )
    return a, b


def world_frame(uv_geo: np.ndarray, *, height_m, px_per_m) -> tuple[np.ndarray, dict]:
    """Undistorted marker pixels ``(n, 10, 2)`` -> world points ``(n, 10, 2)`` m and the
    frame they were put in: ``px_per_m``, ``mirrored`` (walking right to left),
    ``ground`` (the floor's line in the image), ``skeleton_px``, ``from``."""
    pts_px = {m: uv_geo[:, i] for i, m in enumerate(MARKERS)}
    # walking direction from the feet: toe ahead of heel
    feet = [pts_px[f"toe_{s}"][:, 0] - pts_px[f"heel_{s}"][:, 0] for s in "lr"]
    mirrored = bool(np.nanmedian(np.concatenate(feet)) < 0)
    ground = ground_line(
        np.stack([pts_px[f"{p}_{s}"][:, 1] for p in ("heel", "toe") for s in "lr"]),
        np.stack([pts_px[f"{p}_{s}"][:, 0] for p in ("heel", "toe") for s in "lr"]),
        kinds=(0, 0, 1, 1),  # heels rest alike, and toes
        belt_kind=1,  # on a treadmill the toes give the floor's tilt
    )
    flat = to_world(uv_geo, px_per_m=1.0, ground=ground, mirrored=mirrored)
    sk_px = estimate_skeleton({m: _fill_nan(flat[:, i]) for i, m in enumerate(MARKERS)})
    # scale: given, or from the subject's height and the segments' median lengths in px
    if px_per_m is None:
        if height_m is None:
            raise BadInput("give the subject's height (--height-m) or a calibration file")
        px_per_m = sk_px.height_m / height_m
    frame = {
        "px_per_m": px_per_m,
        "mirrored": mirrored,
        "ground": ground,
        "skeleton_px": sk_px,
        "from": "height" if height_m is not None else "calibration",
    }
    return flat / px_per_m, frame


def tracked_motion(video, xy: np.ndarray, time_s: np.ndarray, config: TrackConfig, frame) -> Motion:
    """World points ``(n, 10, 2)`` m -> the motion: smoothed angles and hip, the skeleton,
    contacts, phases and events."""
    points = {m: _fill_nan(xy[:, i]) for i, m in enumerate(MARKERS)}
    angles = segment_angles(points)
    hip = points["hip"]
    smoothing = None
    if len(time_s) > 15:
        angles = zero_lag_lowpass_at(angles, time_s=time_s, cutoff_hz=config.cutoff_hz)
        hip = zero_lag_lowpass_at(hip, time_s=time_s, cutoff_hz=config.cutoff_hz)
        # recorded so identification can filter its regressors the same way
        smoothing = lowpass_record(config.cutoff_hz)
    px_per_m, sk_px = frame["px_per_m"], frame["skeleton_px"]
    skeleton = Skeleton(
        {k: v / px_per_m for k, v in sk_px.segment_lengths_m.items()},
        tuple(v / px_per_m for v in sk_px.ankle_in_foot_m),
    )
    motion = Motion(time_s=time_s, hip_xy_m=hip, angles_rad=angles, skeleton=skeleton)
    # each sole point's contact from its own resting height (markers sit at different
    # heights on the shoe; the far foot rests higher in the image), and only while still
    rule = ContactRule(
        threshold_m=config.contact_threshold_m, heel_threshold_m=config.heel_contact_threshold_m
    )
    contact, phase = gait_phases(motion.points(), motion.time_s, rule=rule)
    calibration = {
        "px_per_m": px_per_m,
        "ground_v_px": list(frame["ground"]),
        "from": frame["from"],
    }
    return motion.with_(
        contact=contact,
        phase=phase,
        events=gait_events(motion.time_s, contact),
        source={"kind": "video", "path": str(video), "mirrored": frame["mirrored"]},
        extra={"calibration": calibration, **({"filter": smoothing} if smoothing else {})},
    )


def _fill_nan(p: np.ndarray) -> np.ndarray:
    """Linear interpolation across NaN runs (long gaps), nearest at the ends."""
    return np.nan_to_num(fill_series(p, np.arange(len(p)), kind="linear", min_known=1).values)
