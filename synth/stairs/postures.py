"""The key postures of ``rotosynth stairs`` (``synth.stairs.climb``): where each foot stands on
the stairs, and the whole figure's posture at lift-off, over each nosing and at each
landing, from the stair geometry and the figure's segment lengths."""

from __future__ import annotations

import numpy as np

from pipeline.core.skeleton import SEGMENTS, Skeleton

from .geometry import (
    MIN_BEARING_FRACTION,
    MIN_GOING_FOOT_FRACTION,
    TOE_GAP_M,
    StairSpec,
    nosings,
    nosings_between,
    places,
)
from .kinematics import (
    Posture,
    StairsInfeasible,
    ankle_from_point,
    ankle_of,
    leg_angles,
    pivot_on_point,
    posture,
)

LANDING_DROP_M = 0.015  # the swing foot's last approach to its tread, from above
POSTURE_RAISE_DEG = 40.0  # key postures raise a trailing heel at most this much
TOUCHDOWN_DEG = 15.0  # down: the foot's plantarflexion at touch-down, forefoot first (stair
# descent lands on the forefoot with the ankle some 15-20 deg plantarflexed)
HEEL_PAST_M = 0.01  # down: over a nosing, the swing heel this far past it


class StairPostures:
    """The stairs' foot places and key postures for one figure (see ``synth.stairs.climb``)."""

    def __init__(self, spec: StairSpec, skeleton: Skeleton) -> None:
        self.spec, self.sk = spec, skeleton
        self.leg_m = skeleton.length("thigh_l") + skeleton.length("shank_l")
        self.reach_m = 0.985 * self.leg_m
        self.foot_m = skeleton.length("foot_l")
        # on a going shorter than the foot the heel stands over the nosing (down: the
        # toes over the edge); the ball of the foot and enough of it must bear
        bearing = min(self.foot_m, spec.going_m - TOE_GAP_M)
        shortest = MIN_GOING_FOOT_FRACTION * self.foot_m
        if spec.going_m < shortest or bearing < MIN_BEARING_FRACTION * self.foot_m:
            raise StairsInfeasible(
                f"the foot ({self.foot_m:.3f} m heel to toe) does not fit on a "
                f"{spec.going_m:.3f} m going: it needs at least {shortest:.3f} m "
                f"({MIN_GOING_FOOT_FRACTION:g} of the foot: the ball on the tread, the "
                + ("toes over the edge)" if spec.down else "heel over the nosing)")
            )
        self.treads = spec.treads()
        self.places = places(spec, self.foot_m)

    # -- geometry ---------------------------------------------------------------------
    def slot(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Heel and toe ``(2,)`` of a foot placed flat on place ``j`` (walk order)."""
        p = self.places[j]
        return p.heel, p.toe

    def flat_ankle(self, j: int) -> np.ndarray:
        return self.places[j].heel + np.asarray(self.sk.ankle_in_foot_m)

    def _along(self, j: int) -> float | None:
        """The sole point a foot on place ``j`` bears and pivots on (None: the toe)."""
        p = self.places[j]
        return None if p.along_m == p.foot_m else p.along_m

    # -- key postures -----------------------------------------------------------------
    def standing(self, j: int, stance: str) -> Posture:
        ankle = self.flat_ankle(j)
        dx = 0.02
        hip = ankle + np.array([dx, np.sqrt((0.97 * self.leg_m) ** 2 - dx**2)])
        return posture(hip, {"l": (ankle, 0.0), "r": (ankle, 0.0)}, self.sk, stance)

    def _with_trailing(self, hip_of, stance, st_ankle, trailing, tr_slot, *, where: str):
        """Hip as high as the trailing foot (pivoting on its sole point) allows."""
        point, along = self.places[tr_slot].pivot, self._along(tr_slot)
        for height in np.arange(0.97, 0.70, -0.01) * self.leg_m:
            hip = hip_of(height)
            if np.linalg.norm(hip - st_ankle) > self.reach_m:
                continue
            try:
                phi = float(
                    pivot_on_point(
                        hip,
                        point,
                        self.sk,
                        trailing,
                        self.reach_m,
                        along_m=along,
                        max_raise_deg=POSTURE_RAISE_DEG,
                    )[0]
                )
            except StairsInfeasible:
                continue
            ankle = ankle_from_point(point, phi, self.sk, trailing, along)
            feet = {stance: (st_ankle, 0.0), trailing: (ankle, phi)}
            return posture(hip, feet, self.sk, stance)
        t = trailing
        raise StairsInfeasible(
            f"{where}: no posture reaches both treads (rise {self.spec.rise_m} m, going "
            f"{self.spec.going_m} m) for this figure: thigh_{t}, shank_{t} reach at most "
            f"{self.reach_m:.3f} m hip to ankle (0.985 of the leg) with the hip 0.70 to "
            f"0.97 of the leg above the stance ankle and foot_{t}'s heel raised at most "
            f"{POSTURE_RAISE_DEG:g} deg"
        )

    def liftoff(self, stance: str, st_slot: int, swing: str, sw_slot: int, *, where="") -> Posture:
        a = self.flat_ankle(st_slot)
        return self._with_trailing(
            lambda h: a + np.array([-0.03, h]), stance, a, swing, sw_slot, where=where
        )

    def _over_ankle(self, stance, st_slot, swing, ankle, hip_dx_m) -> Posture:
        """Swing foot flat with its ankle at ``ankle``; the hip ``hip_dx_m`` ahead of the
        stance ankle, as high as the swing foot allows."""
        a = self.flat_ankle(st_slot)
        for height in np.arange(0.97, 0.80, -0.01) * self.leg_m:
            hip = a + np.array([hip_dx_m, np.sqrt(height**2 - hip_dx_m**2)])
            if np.linalg.norm(hip - ankle) <= self.reach_m:
                return posture(hip, {stance: (a, 0.0), swing: (ankle, 0.0)}, self.sk, stance)
        raise StairsInfeasible(
            f"the {swing} swing foot cannot reach over the nosing: thigh_{swing}, "
            f"shank_{swing} reach at most {self.reach_m:.3f} m hip to ankle"
        )

    def _over_point(self, swing: str, nosing: np.ndarray) -> np.ndarray:
        """The swing ankle over ``nosing``, foot flat: up, the toe 2 cm short of it; down,
        the heel ``HEEL_PAST_M`` past it; the sole ``nosing_clearance_m`` above it."""
        clear = self.spec.nosing_clearance_m
        if self.spec.down:
            heel = nosing + np.array([HEEL_PAST_M, clear])
            return heel + np.asarray(self.sk.ankle_in_foot_m)
        toe = nosing + np.array([-0.02, clear])
        return ankle_from_point(toe, 0.0, self.sk, swing)

    def over(
        self, stance: str, st_slot: int, swing: str, nosing: np.ndarray, *, hip_dx_m: float
    ) -> Posture:
        """The swing foot over ``nosing`` (:meth:`_over_point`), the hip ``hip_dx_m`` ahead
        of the stance ankle, as high as the swing foot allows."""
        ankle = self._over_point(swing, nosing)
        return self._over_ankle(stance, st_slot, swing, ankle, hip_dx_m)

    def over_with_hip(
        self, hip, stance: str, st_slot: int, swing: str, nosing: np.ndarray
    ) -> Posture:
        """As :meth:`over`, with the hip given when both feet reach from it (else
        :meth:`over`'s own choice, the hip behind the stance ankle)."""
        a = self.flat_ankle(st_slot)
        ankle = self._over_point(swing, nosing)
        reach = max(np.linalg.norm(hip - ankle), np.linalg.norm(hip - a))
        if reach <= self.reach_m:
            return posture(hip, {stance: (a, 0.0), swing: (ankle, 0.0)}, self.sk, stance)
        return self.over(stance, st_slot, swing, nosing, hip_dx_m=-0.03)

    def landing(self, stance: str, st_slot: int, swing: str, sw_slot: int, *, where="") -> Posture:
        """Up: the swing foot flat on its place (the new stance), the old stance on its
        toe. Down: the swing foot toe-first on its place, the old stance flat."""
        a_old = self.flat_ankle(st_slot)
        if self.spec.down:
            p, along = self.places[sw_slot], self._along(sw_slot)
            phi = -np.radians(TOUCHDOWN_DEG)
            a_new = ankle_from_point(p.pivot, phi, self.sk, swing, along)
            x = 0.45 * a_old[0] + 0.55 * a_new[0]
            top = 0.97 * self.leg_m
            y = min(a[1] + np.sqrt(max(top**2 - (x - a[0]) ** 2, 0.0)) for a in (a_new, a_old))
            feet = {stance: (a_old, 0.0), swing: (a_new, phi)}
            return posture(np.array([x, y]), feet, self.sk, swing)
        a_new = self.flat_ankle(sw_slot)
        x = 0.45 * a_old[0] + 0.55 * a_new[0]
        return self._with_trailing(
            lambda h: np.array([x, a_new[1] + np.sqrt(max(h**2 - (x - a_new[0]) ** 2, 0))]),
            swing,
            a_new,
            stance,
            st_slot,
            where=where,
        )

    def above_landing(self, land: Posture, swing: str) -> Posture:
        """The landing posture with the swing foot still ``LANDING_DROP_M`` above where it
        lands, so that the foot comes down onto the tread from above."""
        ankle = ankle_of(land, self.sk, swing) + np.array([0.0, LANDING_DROP_M])
        th, sh = leg_angles(land.hip, ankle, self.sk, swing)
        angles = land.angles.copy()
        angles[SEGMENTS.index(f"thigh_{swing}")] = th
        angles[SEGMENTS.index(f"shank_{swing}")] = sh
        return Posture(land.hip.copy(), angles, "l" if swing == "r" else "r")

    def _vias(
        self, lift: Posture, st: str, sslot: int, sw: str, a: int, b: int
    ) -> tuple[list, float | None]:
        """The over-the-nosing postures of the swing from place ``a`` to ``b``; on a level
        stretch one over a point halfway, as over a nosing there (down onto a place whose
        toes overhang the edge ahead, far enough on for the toe to pass that edge). With
        them how far the first lifts the foot straight up (None: it does not)."""
        found = nosings_between(self.spec, self.places[a], self.places[b])
        pa, pb = self.places[a], self.places[b]
        down, g = self.spec.down, self.spec.going_m
        if not found:
            mid = 0.5 * (pa.heel + pb.heel) if down else 0.5 * (pa.toe + pb.toe)
            edges = [e for e in nosings(self.spec) if pa.toe[0] < e[0] <= pb.toe[0]]
            if down and edges:  # onto the landing's edge, the toes over it: the toe
                # passes the edge before the foot comes down, as the heel passes a nosing
                mid = np.array([max(mid[0], edges[0][0] - self.foot_m), mid[1]])
            found = [mid + np.array([0.0 if down else 0.02, 0.0])]
        elif (pb.heel[0] if down else pb.toe[0]) - found[-1][0] > g + (
            2 * HEEL_PAST_M if down else 0.0
        ):
            # onto a landing, more than a going past its nosing: over a point a going
            # short of the place too, as over a nosing there (down: past the nosing by
            # more than the heel passes it, else the nosing's via is that point)
            lead = (pb.heel if down else pb.toe) - np.array([g - (0.0 if down else 0.02), 0.0])
            found = [found[-1], lead]
        elif down and len(found) == 1 and found[0][0] - pa.toe[0] > g:
            # off a landing, the toe more than a going before its edge: over a point a
            # going short of the edge too, as over a nosing there
            found = [found[0] - np.array([g, 0.0]), found[0]]
        vias = [self.over(st, sslot, sw, found[-1], hip_dx_m=0.06)]
        if len(found) >= 2:  # the nosing passed first, the hip halfway up
            half = 0.5 * (lift.hip + vias[0].hip)
            vias.insert(0, self.over_with_hip(half, st, sslot, sw, found[-2]))
        toe = self.places[a].toe
        if self.spec.down and toe[0] < found[0][0]:
            # down from a tread the foot fits: the foot first lifted straight up, so that
            # its toe passes the edge in front of it as high as its heel passes it
            ankle = self.flat_ankle(a) + np.array([0.0, self.spec.nosing_clearance_m])
            vias.insert(0, self._over_ankle(st, sslot, sw, ankle, -0.03))
            return vias, self.spec.nosing_clearance_m
        return vias, None
