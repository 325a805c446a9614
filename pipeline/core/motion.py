"""The ``Motion`` type and the biped's forward and inverse kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from .skeleton import MARKERS, SEGMENT_POINTS, SEGMENTS, SIDES, Skeleton

PHASES = ("DS", "TO", "SS", "L")


@dataclass(frozen=True, eq=False)
class Motion:
    """A planar biped motion sampled at the frames of a clip.

    Parameters
    ----------
    time_s : (n_frames,) float, s
        Strictly increasing sample times.
    hip_xy_m : (n_frames, 2) float, m
        Hip position in the world frame (x forward, y up, ground at y = 0).
    angles_rad : (n_frames, 7) float, rad
        Segment angles in the order of ``SEGMENTS``, unwrapped in time.
    skeleton : Skeleton
        Segment lengths and the ankle's place in the foot.
    contact : (n_frames, 2) int
        1 where the left / right foot is on the ground.
    phase : (n_frames,) str
        ``DS``, ``TO``, ``SS`` or ``L`` (of the swing leg), or ``""`` where unknown.
    ground_height_m, events, source, stairs, extra
        Sidecar metadata (``motion.json``).
    """

    time_s: np.ndarray
    hip_xy_m: np.ndarray
    angles_rad: np.ndarray
    skeleton: Skeleton
    contact: np.ndarray | None = None
    phase: np.ndarray | None = None
    ground_height_m: float = 0.0
    events: MappingProxyType = field(default_factory=dict)
    source: MappingProxyType = field(default_factory=dict)
    stairs: tuple = ()
    extra: MappingProxyType = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.time_s, dtype=float)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 2:
            raise ValueError("a motion needs at least two frames")
        hip = np.asarray(self.hip_xy_m, dtype=float)
        angles = np.asarray(self.angles_rad, dtype=float)
        if hip.shape != (n, 2):
            raise ValueError(f"hip_xy_m must be ({n}, 2), got {hip.shape}")
        if angles.shape != (n, len(SEGMENTS)):
            raise ValueError(f"angles_rad must be ({n}, {len(SEGMENTS)}), got {angles.shape}")
        for name, arr in (("time_s", t), ("hip_xy_m", hip), ("angles_rad", angles)):
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr.reshape(n, -1)))[0, 0])
                raise ValueError(f"{name} holds a NaN or infinity at frame {bad}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("time_s must be strictly increasing")
        contact = (
            np.zeros((n, 2), dtype=np.int8)
            if self.contact is None
            else np.asarray(self.contact).astype(np.int8)
        )
        if contact.shape != (n, 2):
            raise ValueError(f"contact must be ({n}, 2), got {contact.shape}")
        phase = (
            np.full(n, "", dtype="<U2")
            if self.phase is None
            else np.asarray(self.phase, dtype="<U2")
        )
        if phase.shape != (n,) or not set(np.unique(phase)) <= {*PHASES, ""}:
            raise ValueError(f"phase must be ({n},) of {', '.join(PHASES)} or empty")
        for name, arr in (
            ("time_s", t),
            ("hip_xy_m", hip),
            ("angles_rad", angles),
            ("contact", contact),
            ("phase", phase),
        ):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("events", "source", "extra"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))
        object.__setattr__(self, "stairs", tuple(dict(s) for s in self.stairs))

    @property
    def n_frames(self) -> int:
        return self.time_s.shape[0]

    @property
    def fps(self) -> float:
        """Frame rate from the median sample interval."""
        return float(1.0 / np.median(np.diff(self.time_s)))

    def angle(self, segment: str) -> np.ndarray:
        """Angle of one segment over time, ``(n_frames,)`` rad."""
        return self.angles_rad[:, SEGMENTS.index(segment)]

    def points(self) -> dict[str, np.ndarray]:
        """Every joint and marker point, ``name -> (n_frames, 2)`` m."""
        return forward_kinematics(self.angles_rad, self.hip_xy_m, self.skeleton)

    def frames(self, start: int, stop: int) -> Motion:
        """The frames ``start:stop`` (times kept), with the events inside them."""
        t = self.time_s[start:stop]
        events = {k: [x for x in v if t[0] <= x <= t[-1]] for k, v in self.events.items()}
        return replace(
            self,
            time_s=t,
            hip_xy_m=self.hip_xy_m[start:stop],
            angles_rad=self.angles_rad[start:stop],
            contact=self.contact[start:stop],
            phase=self.phase[start:stop],
            events=events,
        )

    def with_(self, **changes) -> Motion:
        """A copy with some fields replaced."""
        return replace(self, **changes)


def _rot(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.cos(angle), np.sin(angle)


def forward_kinematics(
    angles_rad: np.ndarray, hip_xy_m: np.ndarray, skeleton: Skeleton
) -> dict[str, np.ndarray]:
    """Joint and marker points of the biped.

    Parameters
    ----------
    angles_rad : (n_frames, 7) float, rad
        Segment angles in ``SEGMENTS`` order.
    hip_xy_m : (n_frames, 2) float, m
    skeleton : Skeleton

    Returns
    -------
    points : dict name -> (n_frames, 2) float, m
        ``hip``, ``shoulder`` and per side ``knee``, ``ankle``, ``heel``, ``toe``.
    """
    angles = np.asarray(angles_rad, dtype=float)
    hip = np.asarray(hip_xy_m, dtype=float)
    lengths = skeleton.segment_lengths_m
    ax, ay = skeleton.ankle_in_foot_m

    def along(origin: np.ndarray, segment: str) -> np.ndarray:
        c, s = _rot(angles[:, SEGMENTS.index(segment)])
        return origin + lengths[segment] * np.stack([c, s], axis=-1)

    points = {"hip": hip.copy(), "shoulder": along(hip, "trunk")}
    for side in SIDES:
        knee = along(hip, f"thigh_{side}")
        ankle = along(knee, f"shank_{side}")
        c, s = _rot(angles[:, SEGMENTS.index(f"foot_{side}")])
        # heel = ankle - R(foot) @ ankle_in_foot
        heel = ankle - np.stack([c * ax - s * ay, s * ax + c * ay], axis=-1)
        toe = along(heel, f"foot_{side}")
        points.update(
            {f"knee_{side}": knee, f"ankle_{side}": ankle, f"heel_{side}": heel, f"toe_{side}": toe}
        )
    return points


def segment_angles(points: dict[str, np.ndarray]) -> np.ndarray:
    """Segment angles from marker points, unwrapped in time.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
        At least the ten names of ``MARKERS``.

    Returns
    -------
    angles : (n_frames, 7) float, rad
    """
    columns = []
    for segment in SEGMENTS:
        a, b = SEGMENT_POINTS[segment]
        d = np.asarray(points[b], dtype=float) - np.asarray(points[a], dtype=float)
        columns.append(np.unwrap(np.arctan2(d[:, 1], d[:, 0])))
    return np.stack(columns, axis=-1)


def estimate_skeleton(points: dict[str, np.ndarray]) -> Skeleton:
    """Median segment lengths and ankle-in-foot position from marker points.

    Parameters
    ----------
    points : dict name -> (n_frames, 2) float, m
    """
    lengths = {}
    for segment in SEGMENTS:
        a, b = SEGMENT_POINTS[segment]
        lengths[segment] = float(np.nanmedian(np.linalg.norm(points[b] - points[a], axis=-1)))
    local = [
        ankle_in_foot_frame(*(np.asarray(points[f"{p}_{side}"]) for p in ("heel", "toe", "ankle")))
        for side in SIDES
    ]
    ankle_in_foot = np.nanmedian(np.concatenate(local), axis=0)
    return Skeleton(lengths, (float(ankle_in_foot[0]), float(ankle_in_foot[1])))


def ankle_in_foot_frame(heel: np.ndarray, toe: np.ndarray, ankle: np.ndarray) -> np.ndarray:
    """The ankle in the foot frame (origin at the heel, x along heel -> toe, y a quarter
    turn counter-clockwise from it), ``(n_frames, 2)``, in the points' own units.

    ``heel``, ``toe``, ``ankle``: (n_frames, 2) float; NaN where not known.
    """
    axis = toe - heel
    with np.errstate(invalid="ignore", divide="ignore"):  # a foot of no length: NaN
        axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    normal = np.stack([-axis[:, 1], axis[:, 0]], axis=-1)
    rel = ankle - heel
    return np.stack([np.sum(rel * axis, -1), np.sum(rel * normal, -1)], axis=-1)


def inverse_kinematics(
    points: dict[str, np.ndarray], *, skeleton: Skeleton | None = None
) -> tuple[np.ndarray, np.ndarray, Skeleton]:
    """Hip position, segment angles and skeleton from marker points.

    Returns
    -------
    hip_xy_m : (n_frames, 2) float, m
    angles_rad : (n_frames, 7) float, rad
    skeleton : Skeleton
        ``skeleton`` if given, else estimated with :func:`estimate_skeleton`.
    """
    missing = [m for m in MARKERS if m not in points]
    if missing:
        raise ValueError(f"marker points missing: {', '.join(missing)}")
    skeleton = skeleton or estimate_skeleton(points)
    return np.asarray(points["hip"], dtype=float).copy(), segment_angles(points), skeleton


def clinical_angles_deg(motion: Motion) -> dict[str, np.ndarray]:
    """Hip and knee flexion and ankle dorsiflexion per side, degrees, ``(n_frames,)`` each.

    Hip flexion is the thigh's angle forward of the trunk's downward line; knee
    flexion the shank's backward rotation from the thigh; ankle dorsiflexion the
    heel -> toe line's rotation from perpendicular to the shank (toe up positive).
    """
    trunk = motion.angle("trunk")
    out = {}
    for side in SIDES:
        thigh, shank, foot = (motion.angle(f"{k}_{side}") for k in ("thigh", "shank", "foot"))
        out[f"hip_flexion_{side}"] = np.degrees(thigh - trunk + np.pi)
        out[f"knee_flexion_{side}"] = np.degrees(thigh - shank)
        out[f"ankle_dorsiflexion_{side}"] = np.degrees(foot - shank - np.pi / 2)
    return {k: _wrap_deg(v) for k, v in out.items()}


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def leg_ik(
    hip_xy: np.ndarray, ankle_xy: np.ndarray, thigh_m: float, shank_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Thigh and shank angles ``(n_frames,)`` rad placing the ankle at ``ankle_xy``.

    Two-link inverse kinematics with the knee in front of the hip-ankle line
    (flexion positive, walking towards +x); an ankle out of reach gets a straight
    leg pointing at it.
    """
    d = ankle_xy - hip_xy
    reach = np.linalg.norm(d, axis=-1)
    direction = np.arctan2(d[:, 1], d[:, 0])
    cos_a = (thigh_m**2 + reach**2 - shank_m**2) / (2 * thigh_m * np.maximum(reach, 1e-9))
    thigh = direction + np.arccos(np.clip(cos_a, -1.0, 1.0))
    knee = hip_xy + thigh_m * np.stack([np.cos(thigh), np.sin(thigh)], axis=-1)
    k2a = ankle_xy - knee
    shank = np.arctan2(k2a[:, 1], k2a[:, 0])
    return np.unwrap(thigh), np.unwrap(shank)
