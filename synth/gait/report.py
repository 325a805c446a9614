"""What a gait synthesis measured (``synth_report.json``): the task's figures, the model
behind each phase, the controls against their envelopes, timings."""

from __future__ import annotations

import numpy as np

from pipeline import SEGMENTS, SIDES, Motion
from pipeline.core.phases import ContactRule, gait_events, gait_phases, runs, swing_side
from pipeline.core.resample import resampled

from ..edit.report import (
    EDGE_FRAMES,
    penetration_m,
    plot_angles,
    skate_mm_per_frame,
    sole_clearance_m,
)
from .resynth import SynthResult
from .task import strides_m


def detected_events(motion: Motion) -> dict[str, list[float]]:
    """Heel strikes and toe-offs from the motion's feet by the tracker's contact rule."""
    contact, _ = gait_phases(
        motion.points(), motion.time_s, rule=ContactRule(), ground_m=motion.ground_height_m
    )
    return gait_events(motion.time_s, contact)


def event_shift_frames(a: dict, b: dict, fps: float) -> int | None:
    """Largest shift of an event of ``a`` to the nearest of its kind in ``b``, frames;
    None when a kind's counts differ."""
    worst = 0
    for kind, times in a.items():
        other = b.get(kind, [])
        if len(other) != len(times):
            return None
        for t in times:
            worst = max(worst, round(min(abs(t - o) for o in other) * fps))
    return int(worst)


def swing_clearances_m(motion: Motion) -> list[float]:
    """Per SS run, the swing sole's least height without the run's first and last
    :data:`EDGE_FRAMES` frames (its take-off and landing edges), m."""
    side_of = swing_side(motion)
    out = []
    for label, a, b in runs(np.asarray(motion.phase)):
        side = str(side_of[a])
        inside = np.arange(a + EDGE_FRAMES, b - EDGE_FRAMES)
        if label == "SS" and side in SIDES and len(inside) and a > 0 and b < motion.n_frames:
            out.append(sole_clearance_m(motion, side, inside))
    return out


def envelope_check(result: SynthResult) -> list[dict]:
    """Per phase, swing side and DOF: the solved controls against the envelope."""
    motion, u = result.motion, result.controls
    phase, side = np.asarray(motion.phase), swing_side(motion)
    rows = []
    for (ph, sw, dof), (lo, hi, src) in sorted(result.envelopes.items()):
        frames = np.flatnonzero((phase == ph) & (side == sw))
        if not frames.size:
            continue
        uj = u[frames, SEGMENTS.index(dof)]
        over = np.maximum(uj - hi, lo - uj)
        rows.append(
            {
                "phase": ph,
                "swing": sw,
                "dof": dof,
                "envelope": [lo, hi],
                "from": src,
                "u_range": [float(uj.min()), float(uj.max())],
                "within": bool(np.all(over <= 1e-9 * max(abs(lo), abs(hi), 1.0))),
                "max_excess": float(max(over.max(), 0.0)),
            }
        )
    return rows


def clearance_edit(result: SynthResult) -> dict:
    """The task's swing lifts: per lifted swing the template's clearance before and
    after, and for one short of the wanted clearance the bound it would need."""
    t = result.template.time_s
    return {
        "wanted_m": result.options.clearance_m,
        "swings": [
            {
                "side": s.side,
                "step": s.step,
                "before_m": s.clearance_before_m,
                "after_m": s.clearance_after_m,
                "reached": s.reached,
                "shortfall": None if s.reached else s.shortfall(t),
            }
            for s in result.swings
        ],
    }


def synth_report(result: SynthResult) -> dict:
    """The ``synth_report.json`` document."""
    motion, captured, opts = result.motion, result.captured, result.options
    n = motion.n_frames
    t0 = result.template.time_s[0]
    template = resampled(
        result.template, t0 + (motion.time_s - t0) * opts.rate_scale, time_s=motion.time_s
    )
    vs_template = np.degrees(motion.angles_rad - template.angles_rad)
    same = opts.step_length_scale == 1.0 and opts.rate_scale == 1.0 and opts.steps is None
    figures = {
        "angle_rms_vs_task_deg": dict(
            zip(SEGMENTS, np.sqrt(np.mean(vs_template**2, axis=0)).tolist(), strict=True)
        ),
    }
    if same and n == captured.n_frames:
        d = np.degrees(motion.angles_rad - captured.angles_rad)
        figures["angle_rms_vs_capture_deg"] = dict(
            zip(SEGMENTS, np.sqrt(np.mean(d**2, axis=0)).tolist(), strict=True)
        )
        ev_c, ev_s = detected_events(captured), detected_events(motion)
        figures["events_detected"] = {"capture": ev_c, "synthesis": ev_s}
        figures["event_shift_frames"] = event_shift_frames(ev_c, ev_s, captured.fps)
    target = opts.step_length_scale * float(np.mean(strides_m(captured)))
    got = strides_m(motion)
    figures["stride_m"] = {
        "captured_mean": float(np.mean(strides_m(captured))),
        "target": target,
        "strides": got,
        "max_error_fraction": float(max(abs(s / target - 1) for s in got)) if got else None,
    }
    figures["cycle_time_s"] = {
        "captured": _cycle_time(captured),
        "synthesis": _cycle_time(motion),
        "target": _cycle_time(captured) / opts.rate_scale if _cycle_time(captured) else None,
    }
    figures["penetration_m"] = penetration_m(motion, 0, n)
    figures["stance_skate_mm_per_frame"] = {
        "mean": skate_mm_per_frame(motion, 0, n),
        "max": skate_mm_per_frame(motion, 0, n, worst=True),
    }
    clear = swing_clearances_m(motion)
    figures["swing_clearance_m"] = {"min": min(clear) if clear else None, "per_swing": clear}
    figures["clearance_edit"] = clearance_edit(result)
    checks = envelope_check(result)
    figures["controls_within_envelope"] = all(c["within"] for c in checks)
    energy = sum(iv.solution.energy for iv in result.intervals)
    sources = [d.describe() for dyns in result.dynamics.values() for d in dyns.values()]
    return {
        "task": {
            "step_length_scale": opts.step_length_scale,
            "rate_scale": opts.rate_scale,
            "steps": opts.steps,
            "control": opts.control,
            "envelope_margin": opts.envelope_margin,
            "clearance_m": opts.clearance_m,
        },
        "frames_out": n,
        "duration_s": float(motion.time_s[-1] - motion.time_s[0]),
        "figures": figures,
        "movements_solved": len(result.intervals),
        "energy": float(energy),
        "envelopes": checks,
        "models": sources,
        "models_from": {
            "identified": sum(s["source"] == "identified" for s in sources),
            "default": sum(s["source"] == "default" for s in sources),
        },
        "timings_s": result.timings_s,
    }


def _cycle_time(motion: Motion) -> float | None:
    strikes = [
        np.diff(v)
        for k, v in gait_events(motion.time_s, motion.contact).items()
        if k.startswith("heel")
    ]
    d = np.concatenate(strikes) if strikes else np.zeros(0)
    return float(np.mean(d)) if d.size else None


def plot_synth(result: SynthResult, path) -> None:
    """Angles of the task (the capture moved to it) and of the synthesis; PNG at ``path``."""
    motion, opts = result.motion, result.options
    t0 = result.template.time_s[0]
    task_t = t0 + (result.template.time_s - t0) / opts.rate_scale
    plot_angles(
        [
            ("task (capture moved to it)", task_t, result.template.angles_rad, "-"),
            ("synthesised on the model", motion.time_s, motion.angles_rad, "--"),
        ],
        [],
        path,
    )
