"""What an edit measured: per step and for the clip (``edit_report.json``), and a plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline import SEGMENTS, SIDES, Motion
from pipeline.core.phases import runs, stance_skate_m, swing_side

from ..control.primitives import knots_of
from .clearance import sole_heights_m
from .editing import EditResult

EDGE_FRAMES = 3


def sole_clearance_m(motion: Motion, side: str, frames) -> float:
    """Lowest height of the heel or toe of ``side`` over ``frames``, m."""
    low = sole_heights_m(motion.angles_rad, motion.hip_xy_m, motion.skeleton, side, frames)
    return float(low.min() - motion.ground_height_m)


def penetration_m(motion: Motion, a: int, b: int) -> float:
    """Deepest foot point below the ground over frames ``[a, b)``, m (0 if none)."""
    pts = motion.frames(a, b).points()
    low = min(pts[f"{p}_{s}"][:, 1].min() for p in ("heel", "toe") for s in SIDES)
    return float(max(0.0, motion.ground_height_m - low))


def skate_mm_per_frame(motion: Motion, a: int, b: int, *, worst: bool = False) -> float:
    """Mean (``worst``: largest) stance-foot slide over frames ``[a, b)``, mm per frame
    (0 with no stance)."""
    part = motion.frames(a, b)
    slides = stance_skate_m(part.points(), part.contact, ground_m=motion.ground_height_m)
    if not slides.size:
        return 0.0
    return float(1000 * (slides.max() if worst else slides.mean()))


def step_lengths_m(motion: Motion) -> list[float]:
    """Heel-to-heel distance at each heel strike, m."""
    pts = motion.points()
    out = []
    for side, other in (("l", "r"), ("r", "l")):
        for t_s in motion.events.get(f"heel_strike_{side}", []):
            k = int(np.argmin(np.abs(motion.time_s - t_s)))
            out.append(float(pts[f"heel_{side}"][k, 0] - pts[f"heel_{other}"][k, 0]))
    return out


def _untargeted_knots(result: EditResult) -> dict[str, np.ndarray]:
    free = {dof: set() for dof in SEGMENTS}
    for swing in result.swings:
        for dof, knots in swing.knots.items():
            free[dof].update(k["frame"] for k in knots if k["free"])
    return {
        dof: np.array([k for k in knots_of(moves) if k not in free[dof]], dtype=int)
        for dof, moves in result.movements.items()
    }


def edit_report(original: Motion, result: EditResult) -> dict:
    """The ``edit_report.json`` document of one edit.

    Per step (SS run): swing-sole clearance, stance skate and penetration before and
    after, the largest boundary-state change at knots the edit does not target, the
    ``Δu`` used against its bounds, the angle change and the solve time. Clearance,
    skate and angle figures compare frame by frame before any re-timing.
    """
    original = result.captured if result.captured is not None else original
    edited = result.displaced
    delta = np.degrees(edited.angles_rad - original.angles_rad)
    untargeted = _untargeted_knots(result)
    side_of = swing_side(original)
    by_step = {s.step: s for s in result.swings}
    steps = []
    ss_runs = [(a, b) for label, a, b in runs(np.asarray(original.phase)) if label == "SS"]
    for step, (a, b) in enumerate(ss_runs):
        side = str(side_of[a])
        if side not in SIDES:
            continue
        steps.append(
            _step_entry(
                original,
                edited,
                delta,
                untargeted,
                step=step,
                a=a,
                b=b,
                side=side,
                swing=by_step.get(step),
            )
        )
    return {
        "edits": dict(result.motion.source.get("edited", {})),
        "bounds": result.bounds.describe(),
        "clip": _clip_entry(original, edited, result, steps, delta),
        "steps": steps,
        "not_reached": result.shortfalls() + _under_the_floor(steps),
        "primitive_movements": {dof: len(m) for dof, m in result.movements.items()},
        "timings_s": dict(result.timings_s),
    }


def _under_the_floor(steps: list[dict]) -> list[str]:
    """One line per swing the edit left under the floor without lifting it (a step
    length, rate or retargeting edit without ``--clearance``), deeper than the capture."""
    return [
        f"the {s['side']} swing at {s['t0_s']:.2f} s (step {s['step']}) goes "
        f"{-1000 * s['min_clearance_m']['after']:.1f} mm under the floor after the edit "
        f"({1000 * s['min_clearance_m']['before']:.1f} mm clear in the capture); "
        "--clearance lifts it"
        for s in steps
        if not s["edited"]
        and s["min_clearance_m"]["after"] < min(s["min_clearance_m"]["before"], 0.0) - 1e-4
    ]


def _step_entry(original, edited, delta, untargeted, *, step, a, b, side, swing) -> dict:
    """The report of one step, SS frames ``[a, b)`` of ``side``'s swing (``swing``: its
    :class:`~synth.edit.clearance.SwingEdit`, None where it was not edited)."""
    frames = np.arange(a, b)
    inside = np.arange(a + EDGE_FRAMES, b - EDGE_FRAMES)
    changed = np.abs(delta[a:b]) > 1e-9
    moved = delta[a:b][changed]
    boundary = [
        abs(float(delta[k, SEGMENTS.index(dof)]))
        for dof, ks in untargeted.items()
        for k in ks
        if a <= k <= b
    ]
    return {
        "step": step,
        "side": side,
        "t0_s": float(original.time_s[a]),
        "t1_s": float(original.time_s[b - 1]),
        "min_clearance_m": {
            "before": sole_clearance_m(original, side, frames),
            "after": sole_clearance_m(edited, side, frames),
        },
        # SS without its first and last EDGE_FRAMES frames (its kept edges)
        "min_clearance_inside_m": {
            "before": sole_clearance_m(original, side, inside),
            "after": sole_clearance_m(edited, side, inside),
        }
        if len(inside)
        else None,
        "stance_skate_mm_per_frame": {
            "before": skate_mm_per_frame(original, a, b),
            "after": skate_mm_per_frame(edited, a, b),
        },
        "penetration_m": {
            "before": penetration_m(original, a, b),
            "after": penetration_m(edited, a, b),
        },
        "boundary_error_rad": float(np.radians(max(boundary, default=0.0))),
        "edited": swing is not None,
        "clearance_reached": swing.reached if swing else True,
        "bounds_needed": swing.needs if swing and not swing.reached else None,
        # where no Δu bound lifts it within the angle-change bound: the change it needs
        "angle_change_needed_deg": float(np.degrees(swing.change_needed_rad))
        if swing and swing.change_needed_rad is not None
        else None,
        "max_abs_du_radps2": swing.du_max_radps2 if swing else 0.0,
        "max_abs_du_rate_radps3": swing.du_rate_max_radps3 if swing else 0.0,
        "du_used_per_dof": {
            d: {"du_radps2": u, "du_rate_radps3": r} for d, (u, r) in swing.used.items()
        }
        if swing and swing.used
        else None,
        "displacement_scale": swing.scale if swing else 0.0,
        "angle_change_deg": {
            "rms": float(np.sqrt(np.mean(moved**2))) if moved.size else 0.0,
            "max": float(np.abs(moved).max()) if moved.size else 0.0,
        },
        "solve_time_s": swing.solve_time_s if swing else 0.0,
    }


def _clip_entry(original, edited, result: EditResult, steps: list, delta) -> dict:
    """The report's figures over the whole clip."""
    changed = np.abs(delta) > 1e-9
    n = original.n_frames
    return {
        "frames_in": n,
        "frames_out": result.motion.n_frames,
        "min_swing_clearance_m": {
            "before": min((s["min_clearance_m"]["before"] for s in steps), default=None),
            "after": min((s["min_clearance_m"]["after"] for s in steps), default=None),
        },
        "stance_skate_max_mm_per_frame": {
            "before": skate_mm_per_frame(original, 0, n, worst=True),
            "after": skate_mm_per_frame(edited, 0, n, worst=True),
        },
        "stance_skate_mm_per_frame": {
            "before": skate_mm_per_frame(original, 0, n),
            "after": skate_mm_per_frame(edited, 0, n),
        },
        "penetration_m": {
            "before": penetration_m(original, 0, n),
            "after": penetration_m(edited, 0, n),
        },
        "boundary_error_rad": max((s["boundary_error_rad"] for s in steps), default=0.0),
        "max_abs_du_radps2": max((s["max_abs_du_radps2"] for s in steps), default=0.0),
        "max_abs_du_rate_radps3": max((s["max_abs_du_rate_radps3"] for s in steps), default=0.0),
        "angle_change_deg": {
            "rms": float(np.sqrt(np.mean(delta[changed] ** 2))) if changed.any() else 0.0,
            "max": float(np.abs(delta).max()),
        },
        "step_length_m": {
            "before": float(np.mean(step_lengths_m(original) or [np.nan])),
            "after": float(np.mean(step_lengths_m(edited) or [np.nan])),
        },
        "same_skeleton": bool(edited.skeleton == original.skeleton),
    }


def plot_angles(series, shaded, path: Path) -> None:
    """One panel per segment, angles in degrees; PNG at ``path``.

    ``series``: ``(label, time_s (n,), angles_rad (n, 7), style)``; ``shaded``: time spans.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(SEGMENTS), 1, figsize=(9, 12), sharex=True)
    for k, (ax, seg) in enumerate(zip(axes, SEGMENTS, strict=True)):
        for label, t, angles, style in series:
            ax.plot(t, np.degrees(angles[:, k]), style, lw=1.1, label=label)
        for t0, t1 in shaded:
            ax.axvspan(t0, t1, color="0.9", zorder=0)
        ax.set_ylabel(f"{seg}\n(deg)", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_edit(original: Motion, result: EditResult, path: Path) -> None:
    """Angles before / after per segment, the edited swings shaded; PNG at ``path``."""
    t = original.time_s
    plot_angles(
        [
            ("captured", t, original.angles_rad, "-"),
            ("edited", result.motion.time_s, result.motion.angles_rad, "-"),
        ],
        [(t[s.frames[0]], t[s.frames[1] - 1]) for s in result.swings],
        path,
    )
