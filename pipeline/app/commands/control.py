"""The ``rotosynth`` commands on motions and models: solve, identify, edit, blend, stairs."""

from __future__ import annotations

import sys
from pathlib import Path

from ...core.errors import BadInput
from ...edge.edit import (
    at_the_edge,
    edit_model_of,
    edit_of,
    skeleton_file,
    warn_shortfalls,
    write_edit,
)
from .common import csv_output, synth_options_of


def cmd_solve(args) -> int:
    import json

    from synth.control.learner import Infeasible, solve_energy_optimal, solve_time_optimal
    from synth.control.report import plot_solution, solution_document
    from synth.control.shooting import ShootingError
    from synth.control.spec import SpecError, read_spec

    from ...formats.atomic import atomic_paths

    try:
        spec = read_spec(args.spec)  # a missing or malformed file: BadInput already
    except SpecError as exc:
        raise BadInput(f"{args.spec}: {exc}") from None
    try:
        if spec.objective == "time":
            sol = solve_time_optimal(spec.movement, family=spec.control)
        else:
            sol = solve_energy_optimal(spec.movement, spec.T_s, family=spec.control, cost=spec.cost)
    except (Infeasible, ShootingError) as exc:
        raise BadInput(f"{args.spec}: infeasible: {exc}") from None
    doc = solution_document(sol, samples=args.samples)
    targets = [args.output] + ([args.plot] if args.plot else [])
    with atomic_paths(*targets) as tmps:
        tmps[0].write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        if args.plot:
            plot_solution(sol, tmps[1])
    print(
        f"{spec.objective}-optimal {sol.family}: T = {sol.T_s:.6g} s, energy = {sol.energy:.6g}, "
        f"final-state error = {sol.final_state_error:.2e}, {1e3 * sol.solve_time_s:.1f} ms "
        f"({sol.evaluations} simulations) -> {args.output}"
    )
    return 0


def cmd_identify(args) -> int:
    from identify import (
        ReducedModelIdentifier,
        equations_text,
        read_control,
        refused_phases,
        write_model,
    )
    from identify.errors import IdentifyRefused

    from ...formats.motion_io import read_motion

    motion = read_motion(args.motion)
    control = read_control(args.control, motion.time_s) if args.control else None
    dofs = tuple(d.strip() for d in args.dofs.split(",") if d.strip()) if args.dofs else None
    try:
        est = ReducedModelIdentifier(
            derivative=args.derivative,
            derivative_params=args.derivative_options,
            phases=args.phases,
            dofs=dofs,
        ).fit(motion, control)
    except IdentifyRefused as exc:  # the identifier's checks; any other error is ours
        raise BadInput(f"{args.motion}: {exc}") from None
    source = {"motion": str(args.motion), "control": str(args.control) if args.control else None}
    doc = write_model(est, args.output, source=source, plots=not args.no_plot)
    if args.print:
        sys.stdout.write(equations_text(doc))
    n_phases = sum(len(v) for v in est.models_.values())
    refused = refused_phases(doc)
    print(
        f"{args.output}: {len(est.models_)} DOF(s), {n_phases - len(refused)} phase model(s)"
        f" identified, {len(refused)} refused, in "
        f"{est.fit_time_s_:.2f} s ({args.derivative} derivatives)"
        + ("" if args.no_plot else f"; plots {Path(args.output).stem}_<dof>.png")
    )
    for dof, where, why in refused:
        print(f"  refused {dof} [{where}]: {why}")
    if refused:
        print(
            f"warning: {len(refused)} phase model(s) unidentified (marked in {args.output}; "
            "later stages use their defaults there)",
            file=sys.stderr,
        )
    return 0


def _primitives_text(movements) -> str:
    import numpy as np

    lines = ["dof        phase side step part  t0_s   t1_s    q0_deg   qf_deg  v0_dps  vf_dps"]
    for dof, moves in movements.items():
        for m in moves:
            lines.append(
                f"{dof:<10} {m.phase or '-':<5} {m.side or '-':<4} {m.step:>4} {m.part:>4} "
                f"{m.t0_s:6.3f} {m.t1_s:6.3f} {np.degrees(m.q0_rad):8.1f} "
                f"{np.degrees(m.qf_rad):8.1f} {np.degrees(m.v0_radps):7.0f} "
                f"{np.degrees(m.vf_radps):7.0f}"
            )
    return "\n".join(lines) + "\n"


def cmd_edit(args) -> int:
    from ...formats.motion_io import read_motion

    if args.output is not None:
        csv_output(args.output, "the edited motion")
    elif not args.show_primitives:
        raise BadInput("give -o OUT.csv (or --show-primitives alone)")
    motion = read_motion(args.motion)
    # the files the options name are read before the editor is imported
    model = edit_model_of(args) if args.output is not None else None
    if args.segment_lengths:
        skeleton_file(args.segment_lengths, motion.skeleton)
    if args.show_primitives:
        from synth.control.primitives import primitive_movements

        sys.stdout.write(_primitives_text(primitive_movements(motion)))
    if args.output is None:
        return 0
    result = edit_of(motion, args, where=args.motion, model=model)
    from ...formats.motion_io import report_paths

    out = Path(args.output)
    report = write_edit(motion, result, out)
    warn_shortfalls("edit", report["not_reached"])
    report_path, plot_path = report_paths(out)
    clip = report["clip"]
    print(
        f"{out}: {clip['frames_out']} frames; {len(result.swings)} swing(s) edited; "
        f"min swing clearance {clip['min_swing_clearance_m']['after']:.3f} m "
        f"(was {clip['min_swing_clearance_m']['before']:.3f}); "
        f"angle change max {clip['angle_change_deg']['max']:.1f} deg; Δu bounds from "
        f"{report['bounds']['source']}; "
        f"{result.timings_s['total_s']:.2f} s; report {report_path.name}, plot {plot_path.name}"
    )
    return 0


def cmd_blend(args) -> int:
    from ...formats.motion_io import read_motion, report_paths, write_motion_outputs

    csv_output(args.output, "the blend")
    a, b = read_motion(args.a), read_motion(args.b)
    model = edit_model_of(args)  # before the blender is imported
    from synth.edit.blend import BlendOptions, blend_motions, blend_report, plot_blend
    from synth.edit.bounds import ModelUnusable
    from synth.edit.displacement import EditInfeasible

    options = at_the_edge(BlendOptions, side=args.side, cycles=args.cycles)
    try:
        result = blend_motions(a, b, options=options, model=model)
    except EditInfeasible as exc:
        raise BadInput(f"{args.a} -> {args.b}: {exc}") from None
    except ModelUnusable as exc:
        raise BadInput(f"{args.model}: {exc}") from None
    report = blend_report(a, b, result)
    out = Path(args.output)
    write_motion_outputs(
        out, result.motion, report=report, plot=lambda png: plot_blend(a, b, result, png)
    )
    report_path, _ = report_paths(out)
    t0, t1 = report["transition"]["t_s"]
    print(
        f"{out}: {result.motion.n_frames} frames; transition {t0:.2f}-{t1:.2f} s from the "
        f"{report['side']} heel strike, max |Δu| {report['max_abs_du_radps2']:.0f} rad/s²"
        + (" on the model" if model is not None else "")
        + f"; report {report_path.name}"
    )
    return 0


def cmd_stairs(args) -> int:
    from ...edge.tasks import climb_of, stairs_model_of, stairs_spec_of, write_climb
    from ...formats.motion_io import report_paths

    csv_output(args.output, "the climb")
    spec = stairs_spec_of(
        rise_m=args.rise,
        going_m=args.going,
        steps=args.steps,
        down=args.down,
        landing_after=args.landing_after,
    )
    doc, identified = stairs_model_of(args.model)
    motion, report, stats = climb_of(spec, height_m=args.height_m, model=doc, identified=identified)
    nosing_m = report["min_nosing_clearance_m"]
    out = Path(args.output)
    write_climb(motion, report, out)
    report_path, _ = report_paths(out)
    print(
        f"{out}: {spec.steps} steps {'down' if spec.down else 'up'} "
        f"{spec.steps * spec.rise_m:.2f} m in "
        f"{report['duration_s']:.2f} s ({motion.n_frames} frames), solved in "
        f"{stats['solve_time_s']:.2f} s; toe over the nosings >= "
        + (f"{nosing_m:.3f} m" if nosing_m is not None else "- (none crossed)")
        + ", heel >= "
        + (f"{heel_m:.3f} m" if (heel_m := report["min_heel_nosing_clearance_m"]) else "-")
        + f", penetration "
        f"{1e3 * report['max_penetration_m']:.2f} mm; report {report_path.name}"
    )
    if doc is not None:  # which terms came from the subject (the report lists why)
        used = stats["model_terms"]["subject"]
        subject = ", ".join(f"{t['dof']} {t['term']}" for t in used) or "none"
        print(f"{out}: the subject's terms: {subject}; Winter's gravity elsewhere")
    return 0


def cmd_synth(args) -> int:
    from ...edge.tasks import synth_of, write_synth
    from ...formats.model_io import read_model
    from ...formats.motion_io import read_motion, report_paths

    csv_output(args.output, "the synthesis")
    motion = read_motion(args.motion)
    doc = read_model(args.model)  # before the synthesis is imported
    options = synth_options_of(args)
    result = synth_of(motion, doc, options, where=f"{args.motion} on {args.model}")
    out = Path(args.output)
    report = write_synth(result, out, model=args.model)
    f = report["figures"]
    rms = f.get("angle_rms_vs_capture_deg") or f["angle_rms_vs_task_deg"]
    clear = f["swing_clearance_m"]["min"]
    lifts = f["clearance_edit"]["swings"]
    short = [s["shortfall"] for s in lifts if not s["reached"]]
    if short:
        more = f" (and {len(short) - 1} more swing(s))" if len(short) > 1 else ""
        print(f"rotosynth synth: warning: {short[0]}{more}", file=sys.stderr)
    strides = f["stride_m"]["strides"]
    stride = sum(strides) / len(strides) if strides else float("nan")
    print(
        f"{out}: {report['frames_out']} frames, {report['movements_solved']} movements "
        f"solved on {args.model} ({report['models_from']['identified']} identified, "
        f"{report['models_from']['default']} default DOF-phase models) in "
        f"{report['timings_s']['total_s']:.2f} s; stride {stride:.3f} m "
        f"(target {f['stride_m']['target']:.3f}); angle RMS max {max(rms.values()):.2f} deg "
        f"({'capture' if 'angle_rms_vs_capture_deg' in f else 'task'}); swing clearance "
        + ("-" if clear is None else f"{1e3 * clear:.1f} mm")
        + f" ({len(lifts)} swing(s) lifted, {len(short)} short)"
        + f"; controls within the envelope: {'yes' if f['controls_within_envelope'] else 'no'}; "
        f"report {report_paths(out)[0].name}"
    )
    return 0
