"""Direct synthesis of walking up or down stairs (the paper's Fig. 3 and its "similar
tasks"): postures from the stair geometry, every phase's TPBVP solved by the learner on
model (3) with gravity.

The walk is step over step: up, the feet start side by side on the ground before the
first riser, the leading foot lands on tread 1, the other on tread 2, … and a last step
brings the trailing foot beside the leading one on the top landing; down, the same
from the top landing's edge to the ground. On a going shorter than the foot the foot
stands as people stand on such stairs: up, the heel over the nosing and the ball and
toe on the tread (the toe ``TOE_GAP_M`` short of the next riser); down, the heel just in
front of the riser behind and the toes over the edge, the foot bearing on its ball
inside the nosing. A flat landing (``landing_after``) holds several places, one per
going. Each swing has these key postures, chosen from the geometry:

* **lift-off**: the stance foot flat on its tread, the swing foot pivoting on its toe
  (down: on the sole point it bears on);
* **over each nosing** it passes: up, the swing toe ``nosing_clearance_m`` above and 2 cm
  short of the nosing (swing foot flat, knee flexed), the stance leg upright; down, the
  whole swing foot past the nosing, its sole ``nosing_clearance_m`` above it;
* **landing**: up, the swing foot flat on its tread, the stance foot on its toe (heel
  raised); down, the swing foot toe-first (plantarflexed ``TOUCHDOWN_DEG``) on the
  tread below, the stance knee bent; the hip between the feet; it is reached from
  ``LANDING_DROP_M`` above, straight down;

then double support shifts the hip over the new stance foot (the trailing foot
pivoting on its toe) to the next lift-off; down, the new stance heel comes down about
the point it landed on meanwhile. In single support the chain is rooted at the stance
foot and every angle is a DOF of the learner (energy-efficient bang-slope-bang
controls at the phase's prescribed time, all DOFs synchronised, boundary velocities
from the key postures); in double support the leading leg and the trunk are learned
and the trailing leg follows by inverse kinematics, so both feet stay exactly where
they stand.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from pipeline.motion import Motion, leg_ik
from pipeline.phases import gait_events
from pipeline.skeleton import SEGMENTS, Skeleton

from .learner import DofGoal, Infeasible, Movement, solve_energy_optimal
from .stairs_geometry import (
    MIN_BEARING_FRACTION,
    MIN_GOING_FOOT_FRACTION,
    TOE_GAP_M,
    StairSpec,
    nosings_between,
    places,
)
from .stairs_kin import (
    Posture,
    StairsInfeasible,
    ankle_from_point,
    ankle_of,
    leg_angles,
    leg_vector,
    pivot_on_point,
    posture,
)
from .stairs_model import gravity_model, identified_swing_terms

LANDING_DROP_M = 0.015  # the swing foot's last approach to its tread, from above
POSTURE_RAISE_DEG = 40.0  # key postures raise a trailing heel at most this much
U_MAX_RADPS2 = 4000.0  # bound of every learned control (energy-optimal solves stay below)
TOUCHDOWN_DEG = 15.0  # down: the foot's plantarflexion at touch-down, forefoot first (stair
# descent lands on the forefoot with the ankle some 15-20 deg plantarflexed)
HEEL_PAST_M = 0.01  # down: over a nosing, the swing heel this far past it


@dataclass
class _Key:
    """A key posture at a time, and how the interval that starts at it is driven."""

    t_s: float
    posture: Posture
    mode: str  # "SS" (rooted at the stance foot, all angles learned) or "DS"
    swing: str | None  # the swing (SS) or trailing (DS) side of the interval
    stance_toe: np.ndarray | None = None  # root of the interval: a stance sole point
    trailing_toe: np.ndarray | None = None  # DS: the pivoting foot's sole point
    learn_stance_foot: bool = False
    landing: str | None = None  # the side landing: at this key its foot drops / has landed
    stance_along_m: float | None = None  # the root's distance from the heel (None: toe)
    trailing_along_m: float | None = None


class StairClimb:
    """Plan and solve a walk up (or down) stairs; see the module doc. ``solve()`` returns
    a Motion and solve statistics."""

    def __init__(self, spec: StairSpec, skeleton: Skeleton, identified: dict | None = None) -> None:
        self.spec, self.sk, self.identified = spec, skeleton, identified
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

    def _with_trailing(self, hip_of, stance, st_ankle, trailing, tr_slot):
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
        raise StairsInfeasible(
            f"no posture reaches both treads (rise {self.spec.rise_m} m, going "
            f"{self.spec.going_m} m) for this figure"
        )

    def liftoff(self, stance: str, st_slot: int, swing: str, sw_slot: int) -> Posture:
        a = self.flat_ankle(st_slot)
        return self._with_trailing(lambda h: a + np.array([-0.03, h]), stance, a, swing, sw_slot)

    def _over_ankle(self, stance, st_slot, swing, ankle, hip_dx_m) -> Posture:
        """Swing foot flat with its ankle at ``ankle``; the hip ``hip_dx_m`` ahead of the
        stance ankle, as high as the swing foot allows."""
        a = self.flat_ankle(st_slot)
        for height in np.arange(0.97, 0.80, -0.01) * self.leg_m:
            hip = a + np.array([hip_dx_m, np.sqrt(height**2 - hip_dx_m**2)])
            if np.linalg.norm(hip - ankle) <= self.reach_m:
                return posture(hip, {stance: (a, 0.0), swing: (ankle, 0.0)}, self.sk, stance)
        raise StairsInfeasible("the swing foot cannot reach over the nosing")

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

    def landing(self, stance: str, st_slot: int, swing: str, sw_slot: int) -> Posture:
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

    def _vias(self, lift: Posture, st: str, sslot: int, sw: str, a: int, b: int) -> list:
        """The over-the-nosing postures of the swing from place ``a`` to ``b``; on a level
        stretch one over a point halfway, as over a nosing there."""
        found = nosings_between(self.spec, self.places[a], self.places[b])
        pa, pb = self.places[a], self.places[b]
        down, g = self.spec.down, self.spec.going_m
        if not found:
            mid = 0.5 * (pa.heel + pb.heel) if down else 0.5 * (pa.toe + pb.toe)
            found = [mid + np.array([0.0 if down else 0.02, 0.0])]
        elif (pb.heel[0] if down else pb.toe[0]) - found[-1][0] > g:
            # onto a landing, more than a going past its nosing: over a point a going
            # short of the place too, as over a nosing there
            lead = (pb.heel if down else pb.toe) - np.array([g - (0.0 if down else 0.02), 0.0])
            found = [found[-1], lead]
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
        return vias

    def plan(self) -> list[_Key]:
        """The key postures of the walk, in time order."""
        spec, n = self.spec, len(self.places) - 1
        down = spec.down
        swings = [("l", 0, 1, "r", 0)]
        for k in range(2, n + 1):
            side = "r" if k % 2 == 0 else "l"
            other = "l" if side == "r" else "r"
            swings.append((side, k - 2, k, other, k - 1))
        last_side, last_slot = swings[-1][0], swings[-1][2]
        trailing = "l" if last_side == "r" else "r"
        swings.append((trailing, n - 1, n, last_side, last_slot))
        keys: list[_Key] = []
        t = 0.0
        first = self.standing(0, "r")
        p0 = self.places[0]
        keys.append(
            _Key(
                t,
                first,
                "DS",
                "l",
                stance_toe=p0.pivot,
                trailing_toe=p0.pivot,
                stance_along_m=self._along(0),
                trailing_along_m=self._along(0),
            )
        )
        t += 1.5 * spec.double_support_s
        for i, (sw, a, b, st, sslot) in enumerate(swings):
            lift = self.liftoff(st, sslot, sw, a)
            vias = self._vias(lift, st, sslot, sw, a, b)
            land = self.landing(st, sslot, sw, b)
            vias.append(self.above_landing(land, sw))
            ps = self.places[sslot]
            root = {"stance_toe": ps.pivot, "stance_along_m": self._along(sslot)}
            keys.append(_Key(t, lift, "SS", sw, **root))
            parts = {
                2: [0.5, 0.35, 0.15],
                3: [0.34, 0.3, 0.23, 0.13],
                4: [0.2, 0.24, 0.24, 0.2, 0.12],
            }[len(vias)]
            for via, frac in zip(vias, parts[:-1], strict=True):
                t += frac * spec.swing_s
                keys.append(_Key(t, via, "SS", sw, **root))
            keys[-1].landing = sw
            if not down:  # up, the stance heel rises from the last nosing on
                keys[-2].learn_stance_foot = keys[-1].learn_stance_foot = True
            t += parts[-1] * spec.swing_s
            # double support: the new stance (sw) leads, the old one trails on its toe
            # (down: the new stance heel comes down about the point it landed on)
            pb = self.places[b]
            keys.append(
                _Key(
                    t,
                    land,
                    "DS",
                    st,
                    stance_toe=pb.pivot,
                    trailing_toe=ps.pivot,
                    learn_stance_foot=down,
                    stance_along_m=self._along(b),
                    trailing_along_m=self._along(sslot),
                )
            )
            keys[-1].landing = sw
            t += spec.double_support_s * (1.5 if i == len(swings) - 1 else 1.0)
        last = self.standing(n, swings[-1][0])
        keys.append(_Key(t, last, "end", None))
        return keys

    # -- solving ----------------------------------------------------------------------
    def solve(self) -> tuple[Motion, dict]:
        """The walk as a Motion (stairs in its sidecar) and solve statistics."""
        started = time.perf_counter()
        keys = self.plan()
        fps = self.spec.fps
        for k in keys:  # key times on the frame grid
            k.t_s = round(k.t_s * fps) / fps
        times = np.array([k.t_s for k in keys])
        q = np.stack([k.posture.angles for k in keys])
        v = np.zeros_like(q)
        v[1:-1] = (q[2:] - q[:-2]) / (times[2:] - times[:-2])[:, None]
        for i, k in enumerate(keys):
            if k.landing is not None:
                self._landing_velocity(keys, times, q, v, i)
            if k.mode in ("SS", "DS") and not k.learn_stance_foot:  # a planted, flat foot
                v[i, SEGMENTS.index(f"foot_{k.posture.stance}")] = 0.0
        frames_q, frames_hip, contact, phase = [], [], [], []
        solves, energy = 0, 0.0
        for i, (a, b) in enumerate(itertools.pairwise(keys)):
            n = round((b.t_s - a.t_s) * fps)
            T = n / fps
            stance = a.posture.stance
            other = "l" if stance == "r" else "r"
            if a.mode == "SS":
                learned = [d for d in SEGMENTS if d != f"foot_{stance}" or a.learn_stance_foot]
                pivots = {d: "proximal" for d in learned}
                for k in ("thigh", "shank"):
                    pivots[f"{k}_{stance}"] = "distal"
                pivots[f"foot_{stance}"] = None
            else:
                learned = ["trunk", f"thigh_{stance}", f"shank_{stance}"]
                learned += [f"foot_{stance}"] if a.learn_stance_foot else []
                pivots = {
                    "trunk": "proximal",
                    f"thigh_{stance}": "distal",
                    f"shank_{stance}": "distal",
                    f"foot_{stance}": None,
                }
            cols = [SEGMENTS.index(d) for d in learned]
            model = gravity_model(tuple(learned), self.sk, pivots, self.identified)
            goals = tuple(
                DofGoal(q[i, c], q[i + 1, c], v[i, c], v[i + 1, c], u_max=U_MAX_RADPS2)
                for c in cols
            )
            try:
                sol = solve_energy_optimal(Movement(model, goals), T)
            except Infeasible as exc:
                raise StairsInfeasible(f"phase at {a.t_s:.2f} s: {exc}") from None
            solves += 1
            energy += sol.energy
            _, qs, _, _ = sol.sample(n + 1)
            ang = np.repeat(q[i][None], n + 1, axis=0)
            ang[:, cols] = qs
            foot = ang[:, SEGMENTS.index(f"foot_{stance}")]
            ankle = ankle_from_point(
                np.broadcast_to(a.stance_toe, (n + 1, 2)), foot, self.sk, stance, a.stance_along_m
            )
            hip = ankle - leg_vector(ang, self.sk, stance)
            if a.mode == "DS":
                trailing = a.swing
                toe = np.broadcast_to(a.trailing_toe, (n + 1, 2))
                along = a.trailing_along_m
                phi = pivot_on_point(hip, toe, self.sk, trailing, self.reach_m, along_m=along)
                a_tr = ankle_from_point(toe, phi, self.sk, trailing, along)
                th, sh = leg_ik(
                    hip,
                    a_tr,
                    self.sk.length(f"thigh_{trailing}"),
                    self.sk.length(f"shank_{trailing}"),
                )
                ang[:, SEGMENTS.index(f"thigh_{trailing}")] = th
                ang[:, SEGMENTS.index(f"shank_{trailing}")] = sh
                ang[:, SEGMENTS.index(f"foot_{trailing}")] = phi
            last = i == len(keys) - 2
            m = n + 1 if last else n
            frames_q.append(ang[:m])
            frames_hip.append(hip[:m])
            c = np.ones((m, 2), int)
            if a.mode == "SS":
                c[:, "lr".index(other)] = 0
            contact.append(c)
            phase += ["SS" if a.mode == "SS" else "DS"] * m
        angles = np.concatenate(frames_q)
        hip = np.concatenate(frames_hip)
        contact = np.concatenate(contact)
        t = np.arange(len(angles)) / fps
        motion = Motion(
            time_s=t,
            hip_xy_m=hip,
            angles_rad=np.unwrap(angles, axis=0),
            skeleton=self.sk,
            contact=contact,
            phase=np.array(phase, dtype=object),
            events=gait_events(t, contact),
            source={"kind": "stairs", "spec": dict(self.spec.__dict__)},
            stairs=tuple(self.treads),
        )
        stats = {
            "phases_solved": solves,
            "energy": energy,
            "solve_time_s": time.perf_counter() - started,
            "key_times_s": times.tolist(),
        }
        return motion, stats

    def _landing_velocity(self, keys, times, q, v, i) -> None:
        """Swing-leg velocities at key ``i`` that bring its foot straight down onto its
        tread (and at rest when it lands), given how the stance chain moves the hip."""
        k = keys[i]
        root = keys[i] if k.mode == "SS" else keys[i - 1]  # the chain carrying the hip
        stance, toe, along = root.posture.stance, root.stance_toe, root.stance_along_m
        side = k.landing

        def hip_of(angles):
            foot = angles[SEGMENTS.index(f"foot_{stance}")]
            ankle = ankle_from_point(toe, foot, self.sk, stance, along)
            return ankle - leg_vector(angles[None], self.sk, stance)[0]

        eps = 1e-6
        hip_vel = (hip_of(q[i] + eps * v[i]) - hip_of(q[i] - eps * v[i])) / (2 * eps)
        want = (
            np.zeros(2)
            if k.mode == "DS"
            else np.array([0.0, -LANDING_DROP_M / (times[i + 1] - times[i])])
        )
        th, sh = (q[i, SEGMENTS.index(f"{p}_{side}")] for p in ("thigh", "shank"))
        lt, ls = self.sk.length(f"thigh_{side}"), self.sk.length(f"shank_{side}")
        jac = np.array([[-lt * np.sin(th), -ls * np.sin(sh)], [lt * np.cos(th), ls * np.cos(sh)]])
        omega = np.linalg.solve(jac, want - hip_vel)
        v[i, SEGMENTS.index(f"thigh_{side}")] = omega[0]
        v[i, SEGMENTS.index(f"shank_{side}")] = omega[1]
        v[i, SEGMENTS.index(f"foot_{side}")] = 0.0


def climb_stairs(
    spec: StairSpec, *, skeleton: Skeleton | None = None, identified: dict | None = None
) -> tuple[Motion, dict]:
    """Synthesise walking up (or, ``spec.down``, down) ``spec``'s stairs; returns the
    motion and solve statistics.

    ``identified``: per DOF identified ``f`` terms (:func:`identified_swing_terms`) for the
    free (swing and trunk) segments; by default Winter's anthropometric gravity.

    Raises
    ------
    StairsInfeasible
        When the figure cannot walk these stairs (foot too long, steps too high).
    """
    return StairClimb(spec, skeleton or Skeleton.from_height(1.75), identified).solve()


__all__ = [
    "MIN_BEARING_FRACTION",
    "StairClimb",
    "StairSpec",
    "StairsInfeasible",
    "climb_stairs",
    "identified_swing_terms",
]
