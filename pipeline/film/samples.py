"""Make the committed sample videos and their truth (``python -m pipeline.film.samples``).

* ``walk_scuff.mp4``: the OpenSim trial's gait, looped over whole strides to
  ``WALK_SECONDS``, walked overground, each landing heel brought down where it
  stops (``sample_gaits.planted_landings``), with the swing knee's flexion reduced
  (a smooth bump over each swing) until the swing toe dips 1.6 cm (>= 1.5 cm) below the
  ground in mid-swing on every step (the paper's Fig. 2a defect).
* ``walk_clean.mp4``: the same gait without the defect, walking right to left.
* ``swing_known.mp4``: one leg swinging from a fixed hip, simulated from the known
  reduced model ``SWING_MODEL`` driven by bang-bang / bang-pause-bang controls;
  ``swing_known_model.json`` (true terms, model.json layout) and
  ``swing_known_control.csv`` beside it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..core.phases import SOLE_HEIGHT_RULE
from ..core.rk4 import rk4_step
from ..core.skeleton import SEGMENTS, Skeleton
from ..core.terms import parse_term
from ..exchange.reference import reference_motion
from ..formats.atomic import write_text_atomic
from ..formats.csvtable import format_rows
from ..formats.trc import read_trc
from .filming import FilmOptions, film_motion
from .sample_gaits import (
    SCUFF_DEPTH_M,
    looped_gait,
    planted_landings,
    scuffing_gait,
    walk_gaits,
    with_overground,
)

__all__ = [
    "SCUFF_DEPTH_M",
    "SWING_MODEL",
    "looped_gait",
    "make_samples",
    "planted_landings",
    "scuffing_gait",
    "simulate_swing",
    "swing_motion",
    "walk_gaits",
    "with_overground",
]

SHARED_TRC = Path(__file__).resolve().parents[1].parent / "shared/data/opensim_subject01_walk1.trc"
WALK_SECONDS = 4.5
SWING_BLOCK_M = 0.15


# The known reduced model of swing_known: rhs of q_ddot in the term language (DESIGN.md).
SWING_MODEL = {
    "thigh_r": [
        ["cos(thigh_r)", -9.0],
        ["thigh_r_dot", -1.2],
        ["sin(thigh_r - shank_r)*shank_r_dot**2", -0.35],
        ["u_thigh_r", 1.0],
    ],
    "shank_r": [["cos(shank_r)", -16.0], ["shank_r_dot", -0.9], ["u_shank_r", 1.0]],
}
# Controls: (t0_s, t1_s, level) pieces: bang-bang pulses on the thigh; piecewise-constant
# levels on the shank that keep the knee between 0 and ~45 degrees of flexion.
SWING_CONTROLS = {
    "thigh_r": [
        (0.0, 0.35, 7.0),
        (0.35, 0.7, -7.0),
        (0.7, 1.2, 0.0),
        (1.2, 1.5, -6.0),
        (1.5, 1.8, 6.0),
        (1.8, 2.4, 0.0),
        (2.4, 2.8, 8.0),
        (2.8, 3.2, -8.0),
        (3.2, 4.0, 0.0),
    ],
    "shank_r": [
        (0.0, 0.25, -5.0),
        (0.25, 0.55, 1.0),
        (0.55, 0.8, -10.0),
        (0.8, 1.4, -13.0),
        (1.4, 1.65, -4.0),
        (1.65, 1.9, -11.0),
        (1.9, 2.15, -13.0),
        (2.15, 2.6, 0.0),
        (2.6, 2.9, 1.0),
        (2.9, 3.1, -7.0),
        (3.1, 3.4, -9.0),
        (3.4, 4.0, -9.0),
    ],
}


def control_at(pieces, t: np.ndarray) -> np.ndarray:
    u = np.zeros_like(t, dtype=float)
    for t0, t1, level in pieces:
        u[(t >= t0) & (t < t1)] = level
    return u


def simulate_swing(
    *, seconds: float = 4.0, fps: float = 60.0, substeps: int = 40
) -> tuple[np.ndarray, np.ndarray, dict]:
    """RK4 simulation of ``SWING_MODEL`` from rest hanging down.

    Returns times ``(n,)`` s, states ``(n, 2, 2)`` (dof, [q, q_dot]) and controls.
    """
    dt = 1.0 / fps / substeps
    dofs = ("thigh_r", "shank_r")
    names = (*dofs, *(f"{d}_dot" for d in dofs))
    rhs = {d: [(parse_term(text), float(c)) for text, c in SWING_MODEL[d]] for d in dofs}

    def rate(y, t):  # q_dot, and q_ddot = sum(coef * term) of SWING_MODEL under the controls
        values = dict(zip(names, y, strict=True))
        values |= {f"u_{d}": control_at(SWING_CONTROLS[d], np.array([t]))[0] for d in dofs}
        acc = [sum((c * term(values) for term, c in rhs[d]), 0.0) for d in dofs]
        return np.array([*y[2:], *acc], dtype=float)

    n = round(seconds * fps) + 1
    states = np.zeros((n, 2, 2))
    y = np.array([-np.pi / 2, -np.pi / 2, 0.0, 0.0])  # from rest, hanging down
    t = 0.0
    for i in range(n):
        states[i] = y.reshape(2, 2).T
        for _ in range(substeps):
            y = rk4_step(rate, y, t, dt)
            t += dt
    times = np.arange(n) / fps
    controls = {k: control_at(SWING_CONTROLS[k], times) for k in SWING_MODEL}
    return times, states, controls


def swing_motion(skeleton: Skeleton) -> tuple[Motion, dict]:
    """The simulated swing as a ``Motion``: trunk upright, left leg standing, right swinging."""
    times, states, controls = simulate_swing()
    n = len(times)
    angles = np.zeros((n, len(SEGMENTS)))
    angles[:, SEGMENTS.index("trunk")] = np.pi / 2
    angles[:, SEGMENTS.index("thigh_l")] = angles[:, SEGMENTS.index("shank_l")] = -np.pi / 2
    angles[:, SEGMENTS.index("thigh_r")] = states[:, 0, 0]
    angles[:, SEGMENTS.index("shank_r")] = states[:, 1, 0]
    angles[:, SEGMENTS.index("foot_r")] = states[:, 1, 0] + np.pi / 2
    # the standing foot is on a block so the swinging foot hangs free
    stand = skeleton.length("thigh_l") + skeleton.length("shank_l") + skeleton.ankle_in_foot_m[1]
    hip = np.tile([0.0, stand + SWING_BLOCK_M], (n, 1))
    contact = np.tile([1, 0], (n, 1))
    heel_x = -skeleton.ankle_in_foot_m[0]
    block = {
        "x0_m": heel_x - 0.08,
        "x1_m": heel_x + skeleton.length("foot_l") + 0.04,
        "height_m": SWING_BLOCK_M,
    }
    motion = Motion(
        time_s=times,
        hip_xy_m=hip,
        angles_rad=angles,
        skeleton=skeleton,
        contact=contact,
        phase=np.full(n, "SS"),
        stairs=(block,),
        source={"kind": "simulated", "model": "swing_known_model.json"},
    )
    return motion, controls


def swing_model_doc() -> dict:
    """The true model in ``model.json`` layout (one phase spanning the clip)."""
    return {
        "dofs": {
            dof: {
                "phases": [
                    {
                        "phase": "SS",
                        "t0_s": 0.0,
                        "t1_s": 4.0,
                        "rhs": rhs,
                        "coef_std": [0.0] * len(rhs),
                        "control": {
                            "kind": "piecewise_constant",
                            "levels": [list(p) for p in SWING_CONTROLS[dof]],
                        },
                    }
                ]
            }
            for dof, rhs in SWING_MODEL.items()
        },
        "derivative": {"method": "exact (simulation)", "params": {}},
        "source": "pipeline.film.samples.SWING_MODEL",
    }


def make_samples(out_dir: Path, trc_path: Path = SHARED_TRC, *, quiet: bool = False) -> dict:
    """Write every sample video with its truth into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    # the samples' stride is cut at the heel strikes of the height-alone rule
    reference = reference_motion(
        read_trc(trc_path), source_path="opensim_subject01_walk1.trc", rule=SOLE_HEIGHT_RULE
    )
    clean, scuff, scuff_report = walk_gaits(reference, seconds=WALK_SECONDS)
    films = {}
    films["walk_scuff"] = film_motion(
        scuff, out_dir / "walk_scuff.mp4", options=FilmOptions(direction="ltr", seed=1)
    )
    films["walk_clean"] = film_motion(
        clean, out_dir / "walk_clean.mp4", options=FilmOptions(direction="rtl", seed=2)
    )
    swing, controls = swing_motion(clean.skeleton)
    films["swing_known"] = film_motion(
        swing, out_dir / "swing_known.mp4", options=FilmOptions(seed=3)
    )
    write_text_atomic(
        out_dir / "swing_known_model.json", json.dumps(swing_model_doc(), indent=2) + "\n"
    )
    header = ["time_s", *(f"u_{k}" for k in controls)]
    write_text_atomic(
        out_dir / "swing_known_control.csv",
        format_rows(header, [swing.time_s, *controls.values()], [".6f"] + [".6f"] * len(controls)),
    )
    write_text_atomic(out_dir / "walk_scuff_defect.json", json.dumps(scuff_report, indent=2) + "\n")
    if not quiet:
        for name, info in films.items():
            print(
                f"{name}: {info['frames']} frames, {info['px_per_m']:.1f} px/m, "
                f"{100 * info['visible_fraction']:.1f}% of markers visible"
            )
    return films


if __name__ == "__main__":
    target = (
        Path(sys.argv[1])
        if len(sys.argv) > 1
        else Path(__file__).resolve().parents[1] / "sample_videos"
    )
    make_samples(target)
