"""Issue-18 figures of ``rotosynth synth``: a gait re-synthesised from its own model.

    PYTHONPATH=. .venv/bin/python benchmarks/synth.py MOTION.csv MODEL.json [--margin 0.5]

MOTION and MODEL: walk_clean tracked and identified (``rotosynth track
sample_videos/walk_clean.mp4 -o T --calibration sample_videos/walk_clean_film.json``,
``rotosynth identify T/motion.csv -o MODEL.json``). Prints, for S = R = 1, step length x
1.15, rate x 1.2 and both: angle RMS against the capture (S = R = 1) or the task, the
event shift, stride error, penetration, stance skate, the least mid-swing clearance,
whether the controls stayed inside their envelopes, compute time and its CPU time (second of two runs:
numba's integrator compiled); a task the envelopes refuse is printed with its reason, and
then solved again with the envelopes lifted (margin 10) for its kinematic figures. Every
task lifts its swing soles to the default clearance (``synth --clearance``, 0.02 m); the
S = R = 1 run is also made without it (``clearance_m=None``: the capture reproduced).
For each rate, the least ``|u|`` bound *any* control needs in each movement (a linear
program per DOF: ``min B`` with ``|u| <= B`` and ``q_ddot = g u - f`` reaching the
movement's end state in its time, ``f`` along the task's path) against the envelope's:
how many movements no control family could solve within the envelopes.
Beside the learner, the same TPBVPs (the first 30 movements of the S = R = 1 run, as the
learner posed them) by trapezoidal collocation with CasADi + IPOPT (50 intervals).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]
sys.path.append(str(REPO / "benchmarks"))

import numpy as np  # noqa: E402

from pipeline import SEGMENTS  # noqa: E402
from pipeline.formats.model_io import read_model  # noqa: E402
from pipeline.formats.motion_io import read_motion  # noqa: E402
from synth.control.learner import DofGoal  # noqa: E402
from synth.edit.editing import with_foot_phases  # noqa: E402
from synth.gait.need import least_bounds  # noqa: E402
from synth.gait.report import synth_report  # noqa: E402
from synth.gait.resynth import (  # noqa: E402
    SynthInfeasible,
    SynthOptions,
    _plan,
    synthesise_gait,
)
from synth.gait.task import CLEARANCE_M, cleared_template, task_template  # noqa: E402

TASKS = [(1.0, 1.0, None), (1.0, 1.0, CLEARANCE_M), (1.15, 1.0, CLEARANCE_M)]
TASKS += [(1.0, 1.2, CLEARANCE_M), (1.15, 1.2, CLEARANCE_M)]


def least_bounds_text(motion, doc, rate: float, margin: float) -> str:
    """How many of the task's movements need, for some DOF, a bound over its envelope's
    (the least bound of any control: :func:`synth.gait.need.least_bounds`)."""
    cap, _ = with_foot_phases(motion)
    tmpl = task_template(cap, steps=None, step_length_scale=1.0)
    tmpl, _ = cleared_template(tmpl, cap, doc, clearance_m=CLEARANCE_M)
    plan = _plan(cap, tmpl, doc, SynthOptions(rate_scale=rate, envelope_margin=margin))
    over, worst, where, phases = 0, 0.0, "", {}
    for a, b in zip(plan.knots[:-1], plan.knots[1:], strict=True):
        key = (str(plan.phase[a]), str(plan.side[a]))
        T = (tmpl.time_s[b] - tmpl.time_s[a]) / rate
        goals = [
            DofGoal(plan.q[a, j], plan.q[b, j], rate * plan.v[a, j], rate * plan.v[b, j])
            for j in range(len(SEGMENTS))
        ]
        bounds = [
            max(abs(plan.envelopes[(*key, d)][0]), abs(plan.envelopes[(*key, d)][1]))
            for d in SEGMENTS
        ]
        needs = least_bounds(plan, key, goals, a, T)
        r = max(zip(np.divide(needs, bounds), SEGMENTS, needs, bounds, strict=True))
        over += r[0] > 1.0
        if r[0] > 1.0:
            phases[key[0]] = phases.get(key[0], 0) + 1
        if r[0] > worst:
            worst, where = r[0], f"{key[0]} ({key[1]} swing) {r[1]} {r[2]:.0f} > {r[3]:.0f}"
    return (
        f"{over} of {len(plan.knots) - 1} movements need a bound over the envelope's for "
        f"some DOF ({', '.join(f'{p} {n}' for p, n in sorted(phases.items())) or 'none'}); "
        f"the worst {worst:.2f} x ({where})"
    )


def _line(S, R, report) -> str:
    f = report["figures"]
    lifts = f["clearance_edit"]["swings"]
    rms = f.get("angle_rms_vs_capture_deg") or f["angle_rms_vs_task_deg"]
    what = "capture" if "angle_rms_vs_capture_deg" in f else "task"
    skate = f["stance_skate_mm_per_frame"]
    clear = f["swing_clearance_m"]["min"]
    ev = f.get("event_shift_frames")
    return (
        f"  S={S:g} R={R:g} clearance {f['clearance_edit']['wanted_m']}: angle RMS max {max(rms.values()):.2f} deg ({what}; "
        + ", ".join(f"{k} {v:.2f}" for k, v in rms.items())
        + f"), events {'-' if ev is None else f'within {ev} frame(s)'}, stride error "
        f"{100 * f['stride_m']['max_error_fraction']:.2f} %, penetration "
        f"{1e3 * f['penetration_m']:.2f} mm, skate {skate['mean']:.3f} mm/frame mean, "
        f"{skate['max']:.2f} worst, mid-swing clearance "
        + ("-" if clear is None else f"{1e3 * clear:.1f} mm")
        + f" ({len(lifts)} swings lifted, {sum(not s['reached'] for s in lifts)} short of it)"
        + f", controls within envelope {f['controls_within_envelope']}, "
        f"{report['movements_solved']} TPBVPs in {report['timings_s']['total_s']:.2f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("motion")
    parser.add_argument("model")
    parser.add_argument("--margin", type=float, default=0.5)
    parser.add_argument("--collocation", type=int, default=30, help="TPBVPs compared")
    args = parser.parse_args()
    motion, doc = read_motion(args.motion), read_model(args.model)
    print(f"rotosynth synth {args.motion} --model {args.model} (envelope margin {args.margin})")
    base = None
    for R in (1.0, 1.2):
        print(
            f"  R={R:g}, the least |u| bound of any control: {least_bounds_text(motion, doc, R, args.margin)}"
        )
    for S, R, clearance in TASKS:
        opts = SynthOptions(
            step_length_scale=S, rate_scale=R, envelope_margin=args.margin, clearance_m=clearance
        )
        try:
            synthesise_gait(motion, doc, opts)
            c0 = time.process_time()
            result = synthesise_gait(motion, doc, opts)
        except SynthInfeasible as exc:
            print(f"  S={S:g} R={R:g}: refused: {exc}")
            opts = SynthOptions(
                step_length_scale=S, rate_scale=R, envelope_margin=10.0, clearance_m=clearance
            )
            c0 = time.process_time()
            result = synthesise_gait(motion, doc, opts)
            print("    with the envelopes lifted (margin 10):")
        cpu_s = time.process_time() - c0
        print(
            _line(S, R, synth_report(result))
            + f" (CPU {cpu_s:.2f} s; load average {os.getloadavg()[0]:.1f})"
        )
        base = base or result
        for lift in synth_report(result)["figures"]["clearance_edit"]["swings"][:1]:
            if not lift["reached"]:
                print(f"    first short swing: {lift['shortfall']}")
    # the learner against collocation on the same TPBVPs
    if importlib.util.find_spec("casadi") is None:
        print("  CasADi/IPOPT collocation: not run (casadi not installed: pip install .[bench])")
        return
    from learner import collocation

    from synth.control.learner import Movement

    learner_e, ipopt_e, t_learn, t_ipopt, ok = 0.0, 0.0, 0.0, 0.0, 0
    for iv in base.intervals[: args.collocation]:
        mv: Movement = iv.solution.movement
        t0 = time.perf_counter()
        cost, _, _, _, success = collocation(mv, iv.T_s, 50)()
        t_ipopt += time.perf_counter() - t0
        learner_e += iv.solution.energy
        t_learn += iv.solution.solve_time_s
        ipopt_e += cost
        ok += bool(success)
    print(
        f"  learner vs CasADi/IPOPT collocation on {args.collocation} identified-model TPBVPs "
        f"({ok} converged): energy {learner_e:.1f} vs {ipopt_e:.1f} (ratio "
        f"{learner_e / ipopt_e:.4f}); learner {1e3 * t_learn:.0f} ms, IPOPT build + solve "
        f"{1e3 * t_ipopt:.0f} ms"
    )


if __name__ == "__main__":
    main()
