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
  (down: on the sole point it bears on); down from a tread the foot fits, the swing
  ankle at rest at lift-off (the foot flat, planted until then), then the swing foot
  lifted straight up ``nosing_clearance_m``, its ankle still rising straight up there
  (the velocities the learner's TPBVPs meet at those keys): a forward velocity
  there would carry the ankle back behind where it rose, the heel into the riser
  behind it (a going the foot just fits leaves it millimetres in front);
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

from pipeline.core.motion import Motion, leg_ik
from pipeline.core.phases import gait_events
from pipeline.core.skeleton import SEGMENTS, Skeleton
from pipeline.formats.model_io import ModelFile

from ..control.learner import DofGoal, Infeasible, Movement, solve_energy_optimal
from .geometry import MIN_BEARING_FRACTION, StairSpec
from .kinematics import (
    Posture,
    StairsInfeasible,
    ankle_from_point,
    leg_vector,
    pivot_on_point,
)
from .model import gravity_model, identified_swing_terms, stance_defaults, subject_terms
from .postures import LANDING_DROP_M, StairPostures

U_MAX_RADPS2 = 4000.0  # bound of every learned control (energy-optimal solves stay below)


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
    label: str = "the end"  # the phase the interval starting here belongs to
    lifted_m: float | None = None  # the swing foot lifted straight up this far to here


class StairClimb(StairPostures):
    """Plan and solve a walk up (or down) stairs; see the module doc. ``solve()`` returns
    a Motion and solve statistics. ``subject``: the free segments' terms
    (:func:`synth.stairs.model.subject_terms`); None: Winter's gravity."""

    def __init__(self, spec: StairSpec, skeleton: Skeleton, subject: dict | None = None) -> None:
        super().__init__(spec, skeleton)
        self.subject = subject

    def _swings(self) -> list[tuple]:
        """``(swing side, from place, to place, stance side, stance place)`` per swing."""
        n = len(self.places) - 1
        swings = [("l", 0, 1, "r", 0)]
        for k in range(2, n + 1):
            side = "r" if k % 2 == 0 else "l"
            swings.append((side, k - 2, k, "l" if side == "r" else "r", k - 1))
        last_side, last_slot = swings[-1][0], swings[-1][2]
        swings.append(("l" if last_side == "r" else "r", n - 1, n, last_side, last_slot))
        return swings

    def plan(self) -> list[_Key]:
        """The key postures of the walk, in time order."""
        spec, down = self.spec, self.spec.down
        swings = self._swings()
        p0 = self.places[0]
        first = self.standing(0, "r")
        start = {"stance_toe": p0.pivot, "trailing_toe": p0.pivot}
        start |= {"stance_along_m": self._along(0), "trailing_along_m": self._along(0)}
        keys = [_Key(0.0, first, "DS", "l", label="DS before step 1", **start)]
        t = 1.5 * spec.double_support_s
        parts = {2: [0.5, 0.35, 0.15], 3: [0.34, 0.3, 0.23, 0.13], 4: [0.2, 0.24, 0.24, 0.2, 0.12]}
        for i, (sw, a, b, st, sslot) in enumerate(swings):
            step = f"step {i + 1} (the {sw} swing)"
            lift = self.liftoff(st, sslot, sw, a, where=f"lift-off of {step}")
            vias, lifted_m = self._vias(lift, st, sslot, sw, a, b)
            land = self.landing(st, sslot, sw, b, where=f"landing of {step}")
            vias.append(self.above_landing(land, sw))
            ps = self.places[sslot]
            root = {"stance_toe": ps.pivot, "stance_along_m": self._along(sslot)}
            keys.append(_Key(t, lift, "SS", sw, label=f"SS of {step}", **root))
            share = parts[len(vias)]
            for j, (via, frac) in enumerate(zip(vias, share[:-1], strict=True)):
                t += frac * spec.swing_s
                keys.append(_Key(t, via, "SS", sw, label=f"SS of {step}", **root))
                keys[-1].lifted_m = lifted_m if j == 0 else None
            keys[-1].landing = sw
            if not down:  # up, the stance heel rises from the last nosing on
                keys[-2].learn_stance_foot = keys[-1].learn_stance_foot = True
            t += share[-1] * spec.swing_s
            # double support: the new stance (sw) leads, the old one trails on its toe
            # (down: the new stance heel comes down about the point it landed on)
            pb = self.places[b]
            ds = {"stance_toe": pb.pivot, "trailing_toe": ps.pivot, "learn_stance_foot": down}
            ds |= {"stance_along_m": self._along(b), "trailing_along_m": self._along(sslot)}
            keys.append(_Key(t, land, "DS", st, landing=sw, label=f"DS after {step}", **ds))
            t += spec.double_support_s * (1.5 if i == len(swings) - 1 else 1.0)
        keys.append(_Key(t, self.standing(len(self.places) - 1, swings[-1][0]), "end", None))
        return keys

    # -- solving ----------------------------------------------------------------------
    def _boundary(self, keys: list[_Key]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Key times ``(n_keys,)`` s on the frame grid, angles and velocities
        ``(n_keys, 7)`` rad, rad/s at the keys."""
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
            elif k.lifted_m is not None:  # lifted straight up: still rising, not yet on
                rise = np.array([0.0, k.lifted_m / (times[i] - times[i - 1])])
                self._foot_velocity(keys, q, v, i, k.swing, rise)
            elif keys[min(i + 1, len(keys) - 1)].lifted_m is not None:  # it lifts off flat
                self._foot_velocity(keys, q, v, i, k.swing, np.zeros(2))
            if k.mode in ("SS", "DS") and not k.learn_stance_foot:  # a planted, flat foot
                v[i, SEGMENTS.index(f"foot_{k.posture.stance}")] = 0.0
        return times, q, v

    def _learned(self, a: _Key) -> tuple[list[str], dict]:
        """The DOFs learned over the interval starting at ``a`` and their pivots."""
        stance = a.posture.stance
        if a.mode == "SS":
            learned = [d for d in SEGMENTS if d != f"foot_{stance}" or a.learn_stance_foot]
            pivots = {d: "proximal" for d in learned}
            for k in ("thigh", "shank"):
                pivots[f"{k}_{stance}"] = "distal"
            pivots[f"foot_{stance}"] = None
            return learned, pivots
        learned = ["trunk", f"thigh_{stance}", f"shank_{stance}"]
        learned += [f"foot_{stance}"] if a.learn_stance_foot else []
        pivots = {"trunk": "proximal", f"thigh_{stance}": "distal", f"shank_{stance}": "distal"}
        pivots[f"foot_{stance}"] = None
        return learned, pivots

    def _interval(self, a: _Key, b: _Key, qa, qb, va, vb):
        """The frames ``(n + 1, 7)`` angles and ``(n + 1, 2)`` hip from key ``a`` to ``b``
        and the learner's solution."""
        n = round((b.t_s - a.t_s) * self.spec.fps)
        stance = a.posture.stance
        learned, pivots = self._learned(a)
        cols = [SEGMENTS.index(d) for d in learned]
        model = gravity_model(tuple(learned), self.sk, pivots, self.subject)
        goals = tuple(DofGoal(qa[c], qb[c], va[c], vb[c], u_max=U_MAX_RADPS2) for c in cols)
        try:
            sol = solve_energy_optimal(Movement(model, goals), n / self.spec.fps)
        except Infeasible as exc:
            raise StairsInfeasible(
                f"{a.label} ({a.t_s:.2f}-{b.t_s:.2f} s): {exc}; the controls are bounded "
                f"by |u| <= {U_MAX_RADPS2:g} rad/s^2"
            ) from None
        _, qs, _, _ = sol.sample(n + 1)
        ang = np.repeat(qa[None], n + 1, axis=0)
        ang[:, cols] = qs
        foot = ang[:, SEGMENTS.index(f"foot_{stance}")]
        root = np.broadcast_to(a.stance_toe, (n + 1, 2))
        ankle = ankle_from_point(root, foot, self.sk, stance, a.stance_along_m)
        hip = ankle - leg_vector(ang, self.sk, stance)
        if a.mode == "DS":
            self._trailing_ik(a, hip, ang)
        return ang, hip, sol

    def _trailing_ik(self, a: _Key, hip: np.ndarray, ang: np.ndarray) -> None:
        """Double support: the trailing leg in ``ang`` follows the hip, its foot pivoting
        on its sole point."""
        trailing, n1 = a.swing, len(hip)
        toe = np.broadcast_to(a.trailing_toe, (n1, 2))
        along = a.trailing_along_m
        phi = pivot_on_point(hip, toe, self.sk, trailing, self.reach_m, along_m=along)
        a_tr = ankle_from_point(toe, phi, self.sk, trailing, along)
        lengths = (self.sk.length(f"thigh_{trailing}"), self.sk.length(f"shank_{trailing}"))
        th, sh = leg_ik(hip, a_tr, *lengths)
        ang[:, SEGMENTS.index(f"thigh_{trailing}")] = th
        ang[:, SEGMENTS.index(f"shank_{trailing}")] = sh
        ang[:, SEGMENTS.index(f"foot_{trailing}")] = phi

    def solve(self) -> tuple[Motion, dict]:
        """The walk as a Motion (stairs in its sidecar) and solve statistics."""
        started = time.perf_counter()
        keys = self.plan()
        times, q, v = self._boundary(keys)
        frames_q, frames_hip, contact, phase = [], [], [], []
        energy = 0.0
        for i, (a, b) in enumerate(itertools.pairwise(keys)):
            ang, hip, sol = self._interval(a, b, q[i], q[i + 1], v[i], v[i + 1])
            energy += sol.energy
            m = len(ang) if i == len(keys) - 2 else len(ang) - 1
            frames_q.append(ang[:m])
            frames_hip.append(hip[:m])
            c = np.ones((m, 2), int)
            if a.mode == "SS":
                c[:, "lr".index("l" if a.posture.stance == "r" else "r")] = 0
            contact.append(c)
            phase += ["SS" if a.mode == "SS" else "DS"] * m
        angles = np.concatenate(frames_q)
        contact = np.concatenate(contact)
        t = np.arange(len(angles)) / self.spec.fps
        motion = Motion(
            time_s=t,
            hip_xy_m=np.concatenate(frames_hip),
            angles_rad=np.unwrap(angles, axis=0),
            skeleton=self.sk,
            contact=contact,
            phase=np.array(phase, dtype=object),
            events=gait_events(t, contact),
            source={"kind": "stairs", "spec": dict(self.spec.__dict__)},
            stairs=tuple(self.treads),
        )
        stats = {
            "phases_solved": len(keys) - 1,
            "energy": energy,
            "solve_time_s": time.perf_counter() - started,
            "key_times_s": times.tolist(),
            "model_terms": self.model_listing(),
        }
        return motion, stats

    def model_listing(self) -> dict:
        """Which terms of model (3) came from the subject and which from defaults, and why."""
        if self.subject is None:
            return {"from": "Winter's anthropometric gravity (no --model)", "terms": []}
        terms = [c.as_json() for choices in self.subject.values() for c in choices]
        return {
            "from": "the subject's identified SS swing terms where they extend, else Winter",
            "subject": [t for t in terms if t["source"] == "subject"],
            "default": [t for t in terms if t["source"] == "default"] + stance_defaults(),
            "unused": [t for t in terms if t["source"] == "unused"],
        }

    def _landing_velocity(self, keys, times, q, v, i) -> None:
        """Swing-leg velocities at key ``i`` that bring its foot straight down onto its
        tread (and at rest when it lands), given how the stance chain moves the hip."""
        k = keys[i]
        want = (
            np.zeros(2)
            if k.mode == "DS"
            else np.array([0.0, -LANDING_DROP_M / (times[i + 1] - times[i])])
        )
        self._foot_velocity(keys, q, v, i, k.landing, want)

    def _foot_velocity(self, keys, q, v, i, side: str, want: np.ndarray) -> None:
        """Set ``side``'s thigh and shank velocities at key ``i`` so that its ankle moves
        at ``want`` ``(2,)`` m/s, given how the stance chain moves the hip; its foot
        angle at rest."""
        k = keys[i]
        root = keys[i] if k.mode == "SS" else keys[i - 1]  # the chain carrying the hip
        stance, toe, along = root.posture.stance, root.stance_toe, root.stance_along_m

        def hip_of(angles):
            foot = angles[SEGMENTS.index(f"foot_{stance}")]
            ankle = ankle_from_point(toe, foot, self.sk, stance, along)
            return ankle - leg_vector(angles[None], self.sk, stance)[0]

        eps = 1e-6
        hip_vel = (hip_of(q[i] + eps * v[i]) - hip_of(q[i] - eps * v[i])) / (2 * eps)
        th, sh = (q[i, SEGMENTS.index(f"{p}_{side}")] for p in ("thigh", "shank"))
        lt, ls = self.sk.length(f"thigh_{side}"), self.sk.length(f"shank_{side}")
        jac = np.array([[-lt * np.sin(th), -ls * np.sin(sh)], [lt * np.cos(th), ls * np.cos(sh)]])
        omega = np.linalg.solve(jac, want - hip_vel)
        v[i, SEGMENTS.index(f"thigh_{side}")] = omega[0]
        v[i, SEGMENTS.index(f"shank_{side}")] = omega[1]
        v[i, SEGMENTS.index(f"foot_{side}")] = 0.0


def climb_stairs(
    spec: StairSpec, *, skeleton: Skeleton | None = None, model: ModelFile | None = None
) -> tuple[Motion, dict]:
    """Synthesise walking up (or, ``spec.down``, down) ``spec``'s stairs; returns the
    motion and solve statistics (``model_terms``: which terms came from where).

    ``model``: a checked ``model.json`` document; its terms that extend to stair postures
    drive the free segments (:func:`synth.stairs.model.subject_terms`); by default, and
    elsewhere, Winter's anthropometric gravity.

    Raises
    ------
    StairsInfeasible
        When the figure cannot walk these stairs (foot too long, steps too high); the
        message names the phase, the DOFs and the bound.
    """
    sk = skeleton or Skeleton.from_height(1.75)
    subject = subject_terms(model, sk) if model is not None else None
    return StairClimb(spec, sk, subject).solve()


__all__ = [
    "MIN_BEARING_FRACTION",
    "StairClimb",
    "StairSpec",
    "StairsInfeasible",
    "climb_stairs",
    "identified_swing_terms",
]
