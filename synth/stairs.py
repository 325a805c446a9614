"""Direct synthesis of stair climbing (the paper's Fig. 3): postures from the stair
geometry, every phase's TPBVP solved by the learner on model (3) with gravity.

The climb is step over step: the feet start side by side on the ground before the
first riser, the leading foot lands on tread 1, the other on tread 2, … and a last
step brings the trailing foot beside the leading one on tread N. Each swing has
three key postures, chosen from the geometry:

* **lift-off**: the stance foot flat on its tread, the swing foot pivoting on its toe;
* **over the nosing**: the swing toe ``nosing_clearance_m`` above and just short of the
  nosing of the tread it lands on (swing foot flat, knee flexed), stance leg upright;
* **landing**: the swing foot flat in the middle of its tread, the stance foot on its
  toe (heel raised), the hip between the feet;

then double support shifts the hip over the new stance foot (the trailing foot
pivoting on its toe) to the next lift-off. In single support the chain is rooted at
the stance toe and every angle is a DOF of the learner (energy-efficient
bang-slope-bang controls at the phase's prescribed time, all DOFs synchronised,
boundary velocities from the key postures); in double support the leading leg and
the trunk are learned and the trailing leg follows by inverse kinematics, so both
feet stay exactly where they stand.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from pipeline.motion import Motion, leg_ik
from pipeline.phases import gait_events
from pipeline.skeleton import ANTHROPOMETRY, SEGMENTS, Skeleton

from .anthropometry import GRAVITY_MPS2
from .learner import DofGoal, Infeasible, Movement, solve_energy_optimal
from .model import ReducedModel

TRUNK_UPRIGHT_RAD = np.pi / 2 - 0.08  # a slight forward lean while climbing
LANDING_DROP_M = 0.015  # the swing foot's last approach to its tread, from above
POSTURE_RAISE_DEG = 40.0  # key postures raise a trailing heel at most this much
FIT_MARGIN_M = 0.004  # a foot this much shorter than the going stands on it whole
TOE_GAP_M = 0.02  # on a shorter going, the toe this far short of the next riser
MIN_BEARING_FRACTION = 0.5  # of the foot on its tread (the ball of the foot, with room)
U_MAX_RADPS2 = 4000.0  # bound of every learned control (energy-optimal solves stay below)


class StairsInfeasible(ValueError):
    """The stairs cannot be climbed by this figure (one line, for the CLI)."""


@dataclass(frozen=True)
class StairSpec:
    """The staircase and the climb's timing.

    ``first_riser_x_m``: where tread 1 begins; ``landing_m``: depth of the top tread.
    """

    rise_m: float
    going_m: float
    steps: int
    first_riser_x_m: float = 0.6
    landing_m: float = 0.8
    nosing_clearance_m: float = 0.045
    swing_s: float = 0.62
    double_support_s: float = 0.22
    fps: float = 60.0

    def __post_init__(self) -> None:
        if not 0.05 <= self.rise_m <= 0.25:
            raise ValueError(f"rise must be 0.05 to 0.25 m, got {self.rise_m}")
        if not 0.15 <= self.going_m <= 0.6:
            raise ValueError(f"going must be 0.15 to 0.6 m, got {self.going_m}")
        if not 1 <= self.steps <= 40:
            raise ValueError(f"steps must be 1 to 40, got {self.steps}")

    def treads(self) -> list[dict]:
        """Tread ``k`` (1..steps): ``x0_m`` (its nosing), ``x1_m``, ``height_m``."""
        out = []
        for k in range(1, self.steps + 1):
            x0 = self.first_riser_x_m + (k - 1) * self.going_m
            depth = self.landing_m if k == self.steps else self.going_m
            out.append({"x0_m": x0, "x1_m": x0 + depth, "height_m": k * self.rise_m})
        return out


def _ankle_from_toe(toe, foot_rad, skeleton: Skeleton, side: str):
    ax, ay = skeleton.ankle_in_foot_m
    lx = skeleton.length(f"foot_{side}") - ax
    c, s = np.cos(foot_rad), np.sin(foot_rad)
    return toe - np.stack([c * lx + s * ay, s * lx - c * ay], axis=-1)


def _pivot_on_toe(
    hip, toe, skeleton: Skeleton, side: str, reach_m: float, *, max_raise_deg: float = 75.0
) -> np.ndarray:
    """The least heel raise that brings the ankle of a foot pivoting on ``toe`` within
    ``reach_m`` of ``hip``: the foot angle, rad, ``(n,)`` (≤ 0: heel above toe);
    ``StairsInfeasible`` if none does."""
    grid = -np.radians(np.arange(0.0, max_raise_deg, 0.25))
    hip, toe = np.atleast_2d(hip), np.atleast_2d(toe)
    out = np.empty(len(hip))
    for i in range(len(hip)):
        ankles = _ankle_from_toe(np.broadcast_to(toe[i], (len(grid), 2)), grid, skeleton, side)
        ok = np.flatnonzero(np.linalg.norm(ankles - hip[i], axis=-1) <= reach_m)
        if not ok.size:
            raise StairsInfeasible("the trailing foot cannot reach its tread: steps too high")
        k = ok[0]
        if k == 0 or k == len(grid) - 1:
            out[i] = grid[k]
            continue
        # refine between the last unreachable and the first reachable angle
        lo, hi = grid[k - 1], grid[k]
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            a = _ankle_from_toe(toe[i][None], np.array([mid]), skeleton, side)[0]
            lo, hi = (mid, hi) if np.linalg.norm(a - hip[i]) > reach_m else (lo, mid)
        out[i] = hi
    return out


@dataclass
class _Posture:
    """A key posture: hip ``(2,)`` and the seven segment angles ``(7,)``."""

    hip: np.ndarray
    angles: np.ndarray
    stance: str  # the side whose foot roots the chain ("l" / "r")


def _leg_angles(hip, ankle, skeleton: Skeleton, side: str) -> tuple[float, float]:
    th, sh = leg_ik(
        hip[None], ankle[None], skeleton.length(f"thigh_{side}"), skeleton.length(f"shank_{side}")
    )
    return float(th[0]), float(sh[0])


def _posture(hip, feet: dict, skeleton: Skeleton, stance: str) -> _Posture:
    """``feet``: side -> (ankle (2,), foot angle); hip placed; trunk slightly leaning."""
    angles = np.zeros(len(SEGMENTS))
    angles[SEGMENTS.index("trunk")] = TRUNK_UPRIGHT_RAD
    for side, (ankle, foot) in feet.items():
        th, sh = _leg_angles(np.asarray(hip), np.asarray(ankle), skeleton, side)
        angles[SEGMENTS.index(f"thigh_{side}")] = th
        angles[SEGMENTS.index(f"shank_{side}")] = sh
        angles[SEGMENTS.index(f"foot_{side}")] = foot
    return _Posture(np.asarray(hip, float), angles, stance)


def identified_swing_terms(doc: dict) -> dict[str, list[tuple[str, float]]]:
    """From an identification ``model.json`` document, per DOF the ``f`` terms of its first
    SS model that model (3) can use: no accelerations (``_ddot``), no controls. SS models
    the identification refused (``"identified": false``) are skipped; a DOF left
    without one takes the Winter gravity default (:func:`_gravity_model`).

    Raises ``ValueError`` when the document holds no identified SS model.
    """
    from pipeline.model_io import check_model, pick_phase
    from pipeline.terms import hip_at_rest, parse_term

    check_model(doc)
    out = {}
    for dof, entry in doc["dofs"].items():
        # the swing leg's model where the legs have roles, else the one SS model
        ss = pick_phase(entry["phases"], phase="SS", role="swing")
        if ss is None:
            continue
        terms = []
        for text, coef in ss["rhs"]:
            term = parse_term(hip_at_rest(text))  # model (3) has no hip
            if any(v.endswith("_ddot") or v.startswith("u_") for v in term.variables):
                continue
            terms.append((term.text, -float(coef)))  # q_ddot = u - f
        out[dof] = terms
    if not out:
        raise ValueError("the model holds no identified SS (single-support) models")
    return out


def _gravity_model(
    dofs: tuple[str, ...], skeleton: Skeleton, pivots: dict, identified: dict | None = None
) -> ReducedModel:
    """Model (3) of ``dofs`` with Winter gravity: ``f = ±c cos(q)`` about each segment's
    pivot (``pivots[dof]``: "proximal" for a free segment, "distal" for a stance segment
    turning about its lower end, None for none). ``identified``: identified ``f`` terms
    (:func:`identified_swing_terms`) used instead for free segments whose terms read
    only ``dofs``."""
    from pipeline.terms import parse_term

    names = set(dofs) | {f"{d}_dot" for d in dofs}
    f = {}
    for dof in dofs:
        terms = (identified or {}).get(dof)
        if (
            pivots.get(dof) == "proximal"
            and terms is not None
            and all(parse_term(t).variables <= names for t, _ in terms)
        ):
            f[dof] = list(terms)
            continue
        kind = dof.split("_")[0]
        length = skeleton.length(dof)
        lc = ANTHROPOMETRY[kind]["com_from_proximal"] * length
        rg = ANTHROPOMETRY[kind]["gyration_about_com"] * length
        pivot = pivots.get(dof)
        if pivot is None:
            f[dof] = []
        elif pivot == "proximal":
            f[dof] = [(f"cos({dof})", GRAVITY_MPS2 * lc / (lc**2 + rg**2))]
        else:
            ld = length - lc
            f[dof] = [(f"cos({dof})", -GRAVITY_MPS2 * ld / (ld**2 + rg**2))]
    return ReducedModel.from_terms(f)


@dataclass
class _Key:
    """A key posture at a time, and how the interval that starts at it is driven."""

    t_s: float
    posture: _Posture
    mode: str  # "SS" (rooted at the stance toe, all angles learned) or "DS"
    swing: str | None  # the swing (SS) or trailing (DS) side of the interval
    stance_toe: np.ndarray | None = None  # root of the interval
    trailing_toe: np.ndarray | None = None  # DS: the pivoting foot's toe
    learn_stance_foot: bool = False
    landing: str | None = None  # the side landing: at this key its foot drops / has landed


class StairClimb:
    """Plan and solve a stair climb; see the module doc. ``solve()`` returns a Motion."""

    def __init__(self, spec: StairSpec, skeleton: Skeleton, identified: dict | None = None) -> None:
        self.spec, self.sk, self.identified = spec, skeleton, identified
        self.leg_m = skeleton.length("thigh_l") + skeleton.length("shank_l")
        self.reach_m = 0.985 * self.leg_m
        self.foot_m = skeleton.length("foot_l")
        # on a going shorter than the foot the heel stands over the nosing, the toe
        # TOE_GAP_M short of the next riser; enough of the foot must bear on the tread
        bearing = min(self.foot_m, spec.going_m - TOE_GAP_M)
        if bearing < MIN_BEARING_FRACTION * self.foot_m:
            raise StairsInfeasible(
                f"the foot ({self.foot_m:.3f} m heel to toe) does not fit on a "
                f"{spec.going_m:.3f} m going: {bearing:.3f} m of it would bear on the tread "
                f"with the heel over the nosing (needs {MIN_BEARING_FRACTION:.0%} of the foot)"
            )
        self.treads = spec.treads()

    # -- geometry ---------------------------------------------------------------------
    def slot(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Heel and toe ``(2,)`` of a foot placed flat on slot ``j`` (0: the ground)."""
        if j == 0:
            heel = np.array([self.spec.first_riser_x_m - self.foot_m - 0.06, 0.0])
        else:
            # placed as on a tread of one going (the top landing too)
            tread, going = self.treads[j - 1], self.spec.going_m
            if going - self.foot_m >= FIT_MARGIN_M:  # the foot fits: centred on the going
                heel = np.array([tread["x0_m"] + 0.5 * (going - self.foot_m), tread["height_m"]])
            else:  # the toe short of the next riser, the heel over the nosing
                heel = np.array(
                    [tread["x0_m"] + going - TOE_GAP_M - self.foot_m, tread["height_m"]]
                )
        return heel, heel + np.array([self.foot_m, 0.0])

    def flat_ankle(self, j: int) -> np.ndarray:
        heel, _ = self.slot(j)
        return heel + np.asarray(self.sk.ankle_in_foot_m)

    def nosing(self, j: int) -> np.ndarray:
        tread = self.treads[j - 1]
        return np.array([tread["x0_m"], tread["height_m"]])

    # -- key postures -----------------------------------------------------------------
    def standing(self, j: int, stance: str) -> _Posture:
        ankle = self.flat_ankle(j)
        dx = 0.02
        hip = ankle + np.array([dx, np.sqrt((0.97 * self.leg_m) ** 2 - dx**2)])
        return _posture(hip, {"l": (ankle, 0.0), "r": (ankle, 0.0)}, self.sk, stance)

    def _with_trailing(self, hip_of, stance, st_ankle, trailing, tr_slot):
        """Hip as high as the trailing foot (pivoting on its toe) allows."""
        _, toe = self.slot(tr_slot)
        for height in np.arange(0.97, 0.70, -0.01) * self.leg_m:
            hip = hip_of(height)
            if np.linalg.norm(hip - st_ankle) > self.reach_m:
                continue
            try:
                phi = float(
                    _pivot_on_toe(
                        hip, toe, self.sk, trailing, self.reach_m, max_raise_deg=POSTURE_RAISE_DEG
                    )[0]
                )
            except StairsInfeasible:
                continue
            ankle = _ankle_from_toe(toe[None], np.array([phi]), self.sk, trailing)[0]
            feet = {stance: (st_ankle, 0.0), trailing: (ankle, phi)}
            return _posture(hip, feet, self.sk, stance)
        raise StairsInfeasible(
            f"no posture reaches both treads (rise {self.spec.rise_m} m, going "
            f"{self.spec.going_m} m) for this figure"
        )

    def liftoff(self, stance: str, st_slot: int, swing: str, sw_slot: int) -> _Posture:
        a = self.flat_ankle(st_slot)
        return self._with_trailing(lambda h: a + np.array([-0.03, h]), stance, a, swing, sw_slot)

    def over(
        self, stance: str, st_slot: int, swing: str, nosing: np.ndarray, *, hip_dx_m: float
    ) -> _Posture:
        """Swing foot flat, its toe ``nosing_clearance_m`` above and 2 cm short of ``nosing``;
        the hip ``hip_dx_m`` ahead of the stance ankle, as high as the swing foot allows."""
        a = self.flat_ankle(st_slot)
        toe = nosing + np.array([-0.02, self.spec.nosing_clearance_m])
        ankle = _ankle_from_toe(toe[None], np.array([0.0]), self.sk, swing)[0]
        for height in np.arange(0.97, 0.80, -0.01) * self.leg_m:
            hip = a + np.array([hip_dx_m, np.sqrt(height**2 - hip_dx_m**2)])
            if np.linalg.norm(hip - ankle) <= self.reach_m:
                return _posture(hip, {stance: (a, 0.0), swing: (ankle, 0.0)}, self.sk, stance)
        raise StairsInfeasible("the swing foot cannot reach over the nosing")

    def over_with_hip(
        self, hip, stance: str, st_slot: int, swing: str, nosing: np.ndarray
    ) -> _Posture:
        """As :meth:`over`, with the hip given when both feet reach from it (else
        :meth:`over`'s own choice, the hip behind the stance ankle)."""
        a = self.flat_ankle(st_slot)
        toe = nosing + np.array([-0.02, self.spec.nosing_clearance_m])
        ankle = _ankle_from_toe(toe[None], np.array([0.0]), self.sk, swing)[0]
        reach = max(np.linalg.norm(hip - ankle), np.linalg.norm(hip - a))
        if reach <= self.reach_m:
            return _posture(hip, {stance: (a, 0.0), swing: (ankle, 0.0)}, self.sk, stance)
        return self.over(stance, st_slot, swing, nosing, hip_dx_m=-0.03)

    def landing(self, stance: str, st_slot: int, swing: str, sw_slot: int) -> _Posture:
        """Swing foot flat on its slot (the new stance), the old stance on its toe."""
        a_new, a_old = self.flat_ankle(sw_slot), self.flat_ankle(st_slot)
        x = 0.45 * a_old[0] + 0.55 * a_new[0]
        return self._with_trailing(
            lambda h: np.array([x, a_new[1] + np.sqrt(max(h**2 - (x - a_new[0]) ** 2, 0))]),
            swing,
            a_new,
            stance,
            st_slot,
        )

    def above_landing(self, land: _Posture, swing: str, slot: int) -> _Posture:
        """The landing posture with the swing foot still ``LANDING_DROP_M`` above its tread,
        so that the foot comes down onto the tread from above."""
        ankle = self.flat_ankle(slot) + np.array([0.0, LANDING_DROP_M])
        th, sh = _leg_angles(land.hip, ankle, self.sk, swing)
        angles = land.angles.copy()
        angles[SEGMENTS.index(f"thigh_{swing}")] = th
        angles[SEGMENTS.index(f"shank_{swing}")] = sh
        return _Posture(land.hip.copy(), angles, "l" if swing == "r" else "r")

    def plan(self) -> list[_Key]:
        """The key postures of the climb, in time order."""
        spec, n = self.spec, self.spec.steps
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
        keys.append(
            _Key(t, first, "DS", "l", stance_toe=self.slot(0)[1], trailing_toe=self.slot(0)[1])
        )
        t += 1.5 * spec.double_support_s
        for i, (sw, a, b, st, sslot) in enumerate(swings):
            lift = self.liftoff(st, sslot, sw, a)
            nosings = [self.nosing(b)] if b - a == 1 else [self.nosing(b - 1), self.nosing(b)]
            vias = [self.over(st, sslot, sw, nosings[-1], hip_dx_m=0.06)]
            if len(nosings) == 2:  # the nosing passed first, the hip halfway up
                half = 0.5 * (lift.hip + vias[0].hip)
                vias.insert(0, self.over_with_hip(half, st, sslot, sw, nosings[0]))
            land = self.landing(st, sslot, sw, b)
            vias.append(self.above_landing(land, sw, b))
            toe = self.slot(sslot)[1]
            keys.append(_Key(t, lift, "SS", sw, stance_toe=toe))
            parts = [0.5, 0.35, 0.15] if len(vias) == 2 else [0.34, 0.3, 0.23, 0.13]
            for via, frac in zip(vias, parts[:-1], strict=True):
                t += frac * spec.swing_s
                keys.append(_Key(t, via, "SS", sw, stance_toe=toe))
            keys[-1].landing = sw
            # the stance heel rises from the last nosing on
            keys[-2].learn_stance_foot = keys[-1].learn_stance_foot = True
            t += parts[-1] * spec.swing_s
            # double support: the new stance (sw) leads, the old one trails on its toe
            keys.append(_Key(t, land, "DS", st, stance_toe=self.slot(b)[1], trailing_toe=toe))
            keys[-1].landing = sw
            t += spec.double_support_s * (1.5 if i == len(swings) - 1 else 1.0)
        last = self.standing(n, swings[-1][0])
        keys.append(_Key(t, last, "end", None))
        return keys

    # -- solving ----------------------------------------------------------------------
    def solve(self) -> tuple[Motion, dict]:
        """The climb as a Motion (stairs in its sidecar) and solve statistics."""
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
                pivots = {
                    "trunk": "proximal",
                    f"thigh_{stance}": "distal",
                    f"shank_{stance}": "distal",
                }
            cols = [SEGMENTS.index(d) for d in learned]
            model = _gravity_model(tuple(learned), self.sk, pivots, self.identified)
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
            ankle = _ankle_from_toe(
                np.broadcast_to(a.stance_toe, (n + 1, 2)), foot, self.sk, stance
            )
            hip = ankle - self._leg_vector(ang, stance)
            if a.mode == "DS":
                trailing = a.swing
                toe = np.broadcast_to(a.trailing_toe, (n + 1, 2))
                phi = _pivot_on_toe(hip, toe, self.sk, trailing, self.reach_m)
                a_tr = _ankle_from_toe(toe, phi, self.sk, trailing)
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
        stance, toe = root.posture.stance, root.stance_toe
        side = k.landing

        def hip_of(angles):
            foot = angles[SEGMENTS.index(f"foot_{stance}")]
            ankle = _ankle_from_toe(toe[None], np.array([foot]), self.sk, stance)[0]
            return ankle - self._leg_vector(angles[None], stance)[0]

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

    def _leg_vector(self, ang: np.ndarray, side: str) -> np.ndarray:
        """Hip → ankle of ``side``, ``(n, 2)`` m."""
        th = ang[:, SEGMENTS.index(f"thigh_{side}")]
        sh = ang[:, SEGMENTS.index(f"shank_{side}")]
        lt, ls = self.sk.length(f"thigh_{side}"), self.sk.length(f"shank_{side}")
        return np.stack(
            [lt * np.cos(th) + ls * np.cos(sh), lt * np.sin(th) + ls * np.sin(sh)], axis=-1
        )


def climb_stairs(
    spec: StairSpec, *, skeleton: Skeleton | None = None, identified: dict | None = None
) -> tuple[Motion, dict]:
    """Synthesise climbing ``spec``'s stairs; returns the motion and solve statistics.

    ``identified``: per DOF identified ``f`` terms (:func:`identified_swing_terms`) for the
    free (swing and trunk) segments; by default Winter's anthropometric gravity.

    Raises
    ------
    StairsInfeasible
        When the figure cannot climb these stairs (foot too long, steps too high).
    """
    return StairClimb(spec, skeleton or Skeleton.from_height(1.75), identified).solve()


__all__ = ["StairClimb", "StairSpec", "StairsInfeasible", "climb_stairs", "identified_swing_terms"]
