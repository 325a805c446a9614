"""The ``rotosynth`` command line: parse and validate at the edge, then call the stages."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .errors import BadInput

REPO_ROOT = Path(__file__).resolve().parents[1]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line with exit status 2."""

    def error(self, message: str):
        sys.stderr.write(
            f"rotosynth: error: {message} (see `rotosynth {self._sub} --help`)\n"
            if getattr(self, "_sub", "")
            else f"rotosynth: error: {message}\n"
        )
        sys.exit(2)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if w < 64 or h < 64 or w > 7680 or h > 4320 or w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"size must be even, 64x64 to 7680x4320, got {text!r}")
    return w, h


#: ``identify.derivatives.METHODS``' names, spelled out so that building the parser imports
#: no PySINDy (``tests/test_cli.py`` holds them equal).
DERIVATIVE_METHODS = ("finite_difference", "kalman", "savgol", "spline", "trend_filtered")
#: ``exchange.EXPORT_FORMATS``' names, likewise.
EXPORT_NAMES = ("bvh", "c3d", "mot", "trc")


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return value


def _mp4(text: str) -> Path:
    if not text.lower().endswith(".mp4"):
        raise argparse.ArgumentTypeError(f"output must be an .mp4 file, got {text!r}")
    return Path(text)


def _progress(desc: str, total: int):
    """A tqdm progress bar on a terminal, nothing otherwise; returns (update, close)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="frame", disable=not sys.stderr.isatty(), leave=False)
    return bar.update, bar.close


def cmd_render(args) -> int:
    from .motion_io import read_motion
    from .render.clip import RenderOptions, output_times, render_motion
    from .run import with_progress

    motion = read_motion(args.motion)
    ghost = read_motion(args.ghost) if args.ghost else None
    w, h = args.size
    options = RenderOptions(
        width=w,
        height=h,
        fps=args.fps,
        follow=not args.static,
        samples=args.msaa,
        hud=args.hud,
    ).facing(motion)
    n = len(output_times(motion, options.fps))
    info = with_progress(
        _progress,
        "render",
        n,
        render_motion,
        motion,
        args.output,
        options=options,
        ghost=ghost,
        png_dir=args.png,
    )
    print(
        f"{args.output}: {info['frames']} frames {w}x{h} in {info['seconds']:.1f} s "
        f"({info['fps']:.0f} fps)"
    )
    return 0


def cmd_film(args) -> int:
    from .film import FilmOptions
    from .motion_io import read_motion

    motion = read_motion(args.motion)
    w, h = args.size
    if args.vary is not None:
        from .film_variation import random_film

        # another camera, look and subject drawn from the seed (overrides the options)
        options, look, motion = random_film(args.vary, motion)
        return _film(motion, args, options, look)
    try:
        options = FilmOptions(
            width=w,
            height=h,
            fps=args.fps,
            direction=args.direction,
            walk=args.walk,
            noise_dn=args.noise,
            blur_subframes=args.blur,
            seed=args.seed,
            marker_diameter_frac=args.marker_size,
            lens_k1=args.lens_k1,
        )
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    return _film(motion, args, options, None)


def _film(motion, args, options, look) -> int:
    from .film import film_motion
    from .run import with_progress

    n = int((motion.time_s[-1] - motion.time_s[0]) * (options.fps or motion.fps)) + 1
    info = with_progress(
        _progress, "film", n, film_motion, motion, args.output, options=options, look=look
    )
    stem = Path(args.output).with_suffix("")
    print(
        f"{args.output}: {info['frames']} frames, {info['px_per_m']:.1f} px/m; truth in "
        f"{stem}_truth.csv, {stem}_motion.csv, {stem}_film.json"
    )
    return 0


def _warn_shortfalls(command: str, lines: list[str]) -> None:
    """One stderr line for the swings an edit could not lift to its clearance."""
    if lines:
        more = (
            f" (and {len(lines) - 1} more swing(s); see the edit report)" if len(lines) > 1 else ""
        )
        print(f"rotosynth {command}: warning: {lines[0]}{more}", file=sys.stderr)


def _print_run(report: dict, out: Path, prefix: str) -> None:
    """Where a run put everything, one line per stage."""
    st, t = report["stages"], report["timings_s"]
    stage = "track" if "track" in st else "import"
    tr, ident, ed = st[stage], st["identify"], st["edit"]["clip"]
    c = ed["min_swing_clearance_m"]
    fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    lines = [
        f"{stage}ed {Path(report['input']).name} ({tr['frames']} frames) in "
        f"{t[stage + '_s']:.1f} s -> {out / stage}/ (markers.csv, markers.trc, motion.csv/json, "
        + ("overlay.mp4, " if stage == "track" else "")
        + f"{stage}_report.json)",
        f"identified {len(ident['dofs'])} DOFs in {ident['fit_time_s']:.2f} s -> "
        f"{out / 'model.json'} (+ model_<dof>.png)",
        f"edited: lowest swing sole {fmt(c['before'])} -> {fmt(c['after'])} m, angle change "
        f"max {ed['angle_change_deg']['max']:.1f} deg -> {out / 'edited.csv'} (+ edited.json, "
        "edited_report.json, edited.png)",
        f"rendered the corrected gait with the captured one as a ghost -> {out / 'clip.mp4'} "
        f"({st['render']['frames']} frames, {st['render']['fps']:.0f} fps)",
    ]
    if st["compare"] is not None:
        left = "source overlay" if stage == "track" else "captured"
        lines.append(f"{left} | corrected render, in sync -> {out / 'compare.mp4'}")
    lines.append(f"whole run {t['total_s']:.1f} s; report {out / 'run_report.json'}")
    for line in lines:
        print(f"{prefix}: {line}")


def cmd_demo(args) -> int:
    import json

    from .run import RunOptions, run_pipeline

    samples = REPO_ROOT / "sample_videos"
    if not samples.is_dir():
        samples = Path.cwd() / "sample_videos"
    video = samples / "walk_scuff.mp4"
    camera = samples / "walk_scuff_film.json"
    for needed in (video, camera):
        if not needed.is_file():
            raise BadInput(f"{needed}: sample not found (run from the repository)")
    out = Path(args.output)
    # the sample's virtual camera stands in for a calibration; the demo folder is its own
    px_per_m = float(json.loads(camera.read_text(encoding="utf-8"))["px_per_m"])
    options = RunOptions(px_per_m=px_per_m, overwrite=True)
    report = run_pipeline(video, out, options=options, progress=_progress)
    _print_run(report, out, "demo")
    return 0


def cmd_batch(args) -> int:
    from tqdm import tqdm

    from .batch import run_batch, summary_table

    if args.jobs < 1:
        raise BadInput("-j must be at least 1")
    options = _run_options(args, overwrite=args.overwrite)
    bar = tqdm(desc="batch", unit="clip", disable=not sys.stderr.isatty())

    def on_start(total):
        bar.total = total
        bar.refresh()

    def on_clip(clip, entry):
        bar.update(1)
        if entry["status"] != "done":
            bar.write(f"batch: {clip.key}: failed: {entry['reason']}", file=sys.stderr)

    try:
        result = run_batch(
            args.input,
            args.output,
            options=options,
            jobs=args.jobs,
            resume=args.resume,
            scheduler=args.scheduler,
            on_start=on_start,
            on_clip=on_clip,
        )
    finally:
        bar.close()
    sys.stdout.write(summary_table(result))
    print(f"batch: manifest {Path(args.output) / 'manifest.json'}")
    if result.interrupted:
        sys.stderr.write("rotosynth batch: interrupted; --resume goes on from here\n")
        return 130
    return 3 if result.failed else 0


def _parallax(args) -> tuple[float, float] | None:
    """``(camera_distance_m, leg_separation_m)``, both or neither given."""
    d, sep = args.camera_distance_m, args.leg_separation_m
    if (d is None) != (sep is None):
        raise BadInput("give both --camera-distance-m and --leg-separation-m, or neither")
    return None if d is None else (d, sep)


def _scale(args) -> tuple[float | None, float | None, dict | None]:
    """``(height_m, px_per_m, calibration)`` from ``--height-m`` / ``--calibration``."""
    from .tomlio import read_json

    if args.calibration:
        cal = read_json(args.calibration, what="calibration")
        if not isinstance(cal, dict):
            raise BadInput(f"{args.calibration}: expected a JSON object")
        try:
            px_per_m = float(cal["px_per_m"])
        except (ValueError, KeyError, TypeError) as exc:
            raise BadInput(f"{args.calibration}: needs a positive px_per_m ({exc})") from None
        if not (px_per_m > 0 and math.isfinite(px_per_m)):
            raise BadInput(f"{args.calibration}: px_per_m must be a positive finite number")
        from .track.calibrate import checked_lens

        return None, px_per_m, checked_lens(cal, where=str(args.calibration))
    return args.height_m, None, None


def _edit_options(args, *, skeleton=None):
    """The :class:`synth.editing.EditOptions` of the edit arguments."""
    from synth.editing import EditOptions

    try:
        return EditOptions(
            clearance_m=args.clearance,
            step_length_scale=args.step_length_scale,
            rate_scale=args.rate_scale,
            skeleton=skeleton,
            du_max_radps2=args.du_max,
            du_rate_max_radps3=args.du_rate_max,
            plant_feet=args.plant_feet,
            strict=args.strict,
        )
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def _run_options(args, *, overwrite: bool):
    """The :class:`RunOptions` of ``run`` / ``batch`` arguments (validated here, once)."""

    from .exchange.lab_motion import LabOptions
    from .render.clip import RenderOptions
    from .run import RunOptions
    from .track import read_track_config

    height_m, px_per_m, cal = _scale(args)
    w, h = args.size or (1280, 720)
    edit = _edit_options(args)
    return RunOptions(
        height_m=height_m,
        px_per_m=px_per_m,
        lens=cal,
        marker_map=args.map,
        lab=LabOptions(straight_part=args.straight_part),
        track_config=read_track_config(args.config),
        edit=edit,
        render=RenderOptions(width=w, height=h, hud=not args.no_hud),
        compare=not args.no_compare,
        overwrite=overwrite,
        source_size=args.size is None,
    )


def cmd_run(args) -> int:
    from .run import LAB_SUFFIXES, run_pipeline

    if Path(args.video).suffix.lower() in LAB_SUFFIXES and (args.height_m or args.calibration):
        # a lab file is in its own units already: a scale would be silently ignored
        raise BadInput(
            f"{args.video}: --height-m and --calibration scale a video; a lab file carries "
            "its own units (leave them out)"
        )
    options = _run_options(args, overwrite=args.overwrite)
    report = run_pipeline(args.video, args.output, options=options, progress=_progress)
    _print_run(report, Path(args.output), "run")
    _warn_shortfalls("run", report["stages"]["edit"]["not_reached"])
    return 0


def cmd_track(args) -> int:
    from .run import with_progress
    from .track import read_track_config, track_video
    from .video import expected_frames, probe_video

    config = read_track_config(args.config)
    height_m, px_per_m, cal = _scale(args)
    if height_m is None and px_per_m is None:
        raise BadInput("give the subject's height (--height-m H) or --calibration FILE")
    report = with_progress(
        _progress,
        "track",
        expected_frames(probe_video(args.video)),
        track_video,
        args.video,
        args.output,
        config=config,
        height_m=height_m,
        px_per_m=px_per_m,
        lens=cal,
        overlay=not args.no_overlay,
        parallax=_parallax(args),
        near_side=args.near_side,
    )
    gaps = sum(len(v) for v in report["gaps_left_open"].values())
    print(
        f"{args.output}: {report['frames']} frames, {report['direction']}, "
        f"{report['scale_px_per_m']:.1f} px/m, {gaps} gap(s) longer than "
        f"{config.max_gap_s:g} s left open; see track_report.json"
    )
    if report["quality"]["warning"]:
        print(f"rotosynth track: warning: {report['quality']['warning']}", file=sys.stderr)
    return 0


def cmd_calibrate(args) -> int:
    from .track.calibrate import calibrate_video, write_calibration

    try:
        cols, rows = (int(v) for v in args.pattern.lower().split("x"))
    except ValueError:
        raise BadInput(f"--pattern must look like 9x6, got {args.pattern!r}") from None
    if cols < 2 or rows < 2:
        raise BadInput("--pattern needs at least 2x2 inner corners")
    cal = calibrate_video(args.video, pattern=(cols, rows), square_m=args.square_m)
    write_calibration(args.output, cal)
    print(
        f"{args.output}: {cal['views']} views, reprojection RMS "
        f"{cal['rms_reprojection_px']:.3f} px, fx = {cal['camera_matrix'][0][0]:.1f} px, "
        f"{cal['px_per_m']:.1f} px/m on the board"
    )
    return 0


def cmd_solve(args) -> int:
    import json

    from synth.learner import Infeasible, solve_energy_optimal, solve_time_optimal
    from synth.report import plot_solution, solution_document
    from synth.shooting import ShootingError
    from synth.spec import SpecError, read_spec

    from .atomic import atomic_paths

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


def _options(text: str) -> dict[str, float]:
    out = {}
    for item in filter(None, (x.strip() for x in text.split(","))):
        key, _, value = item.partition("=")
        try:
            out[key.strip()] = float(value)  # "" (no "=") is not a number either
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"options must look like key=1.5,other=2, got {text!r}"
            ) from None
    return out


def cmd_identify(args) -> int:
    from identify import (
        ReducedModelIdentifier,
        equations_text,
        read_control,
        refused_phases,
        write_model,
    )

    from .motion_io import read_motion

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
    except ValueError as exc:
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


def _skeleton_file(path: str, current):
    """A Skeleton from a JSON/TOML file holding ``segment_lengths_m`` (and ``ankle_in_foot_m``)."""
    from .skeleton import SEGMENTS, Skeleton
    from .tomlio import read_document

    doc = read_document(path, what="segment-length")
    lengths = doc.get("segment_lengths_m") if isinstance(doc, dict) else None
    if not isinstance(lengths, dict):
        raise BadInput(f"{path}: needs a segment_lengths_m table")
    missing = [s for s in SEGMENTS if s not in lengths]
    if missing:
        raise BadInput(f"{path}: segment_lengths_m lacks {', '.join(missing)}")
    try:
        values = {s: float(lengths[s]) for s in SEGMENTS}
        ankle = doc.get("ankle_in_foot_m")
        if ankle is None:
            ratio = (values["foot_l"] + values["foot_r"]) / (
                current.length("foot_l") + current.length("foot_r")
            )
            ankle = [v * ratio for v in current.ankle_in_foot_m]
        return Skeleton(values, (float(ankle[0]), float(ankle[1])))
    except (TypeError, ValueError, IndexError) as exc:
        raise BadInput(f"{path}: bad segment lengths ({exc})") from None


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
    from synth.displacement import EditInfeasible
    from synth.editing import edit_motion
    from synth.primitives import primitive_movements

    from .motion_io import read_motion

    motion = read_motion(args.motion)
    if args.show_primitives:
        sys.stdout.write(_primitives_text(primitive_movements(motion)))
    if args.output is None:
        if not args.show_primitives:
            raise BadInput("give -o OUT.csv (or --show-primitives alone)")
        return 0
    if not str(args.output).lower().endswith(".csv"):
        raise BadInput(f"{args.output}: the edited motion is written as a .csv (with its .json)")
    skeleton = None
    if args.segment_lengths:
        skeleton = _skeleton_file(args.segment_lengths, motion.skeleton)
    elif args.height_m:
        skeleton = motion.skeleton.scaled(args.height_m / motion.skeleton.height_m)
    options = _edit_options(args, skeleton=skeleton)
    try:
        result = edit_motion(motion, options)
    except EditInfeasible as exc:  # anything else is ours: exit 1, "internal error"
        raise BadInput(f"{args.motion}: {exc}") from None
    from .motion_io import report_paths
    from .run import write_edit

    out = Path(args.output)
    report = write_edit(motion, result, out)
    _warn_shortfalls("edit", report["not_reached"])
    report_path, plot_path = report_paths(out)
    clip = report["clip"]
    print(
        f"{out}: {clip['frames_out']} frames; {len(result.swings)} swing(s) edited; "
        f"min swing clearance {clip['min_swing_clearance_m']['after']:.3f} m "
        f"(was {clip['min_swing_clearance_m']['before']:.3f}); "
        f"angle change max {clip['angle_change_deg']['max']:.1f} deg; "
        f"{result.timings_s['total_s']:.2f} s; report {report_path.name}, plot {plot_path.name}"
    )
    return 0


def _edit_arguments(p, *, clearance: float | None) -> None:
    p.add_argument("--clearance", type=float, default=clearance, help="swing toe/heel clearance, m")
    p.add_argument("--step-length-scale", type=_positive, default=1.0)
    p.add_argument("--rate-scale", type=_positive, default=1.0, help=">1 plays faster")
    p.add_argument("--du-max", type=_positive, default=None, help="bound on |Δu|, rad/s²")
    p.add_argument("--du-rate-max", type=_positive, default=None, help="bound on |Δu̇|, rad/s³")
    p.add_argument(
        "--plant-feet", action="store_true", help="hold stance feet still (stance-leg IK)"
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) when a swing cannot reach the clearance within the bounds "
        "(default: lift it as far as they allow, write the clip, warn)",
    )


def _straight_part_argument(p) -> None:
    p.add_argument(
        "--straight-part",
        action="store_true",
        help="lab-file input that turns: keep its longest straight part (default: refuse it)",
    )


def _run_arguments(p) -> None:
    """Options shared by ``run`` and ``batch``: scale, tracking, edits, rendering."""
    p.add_argument("-o", "--output", required=True, help="output folder")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--height-m", type=_positive, default=None, help="subject's height, m")
    group.add_argument("--calibration", default=None, help="JSON with px_per_m")
    p.add_argument("--config", default=None, help="tracking TOML: marker colours, filter, gaps")
    p.add_argument("--map", default=None, help="lab-file input: MAP.toml of its markers")
    _straight_part_argument(p)
    _edit_arguments(p, clearance=0.02)
    p.add_argument(
        "--size",
        type=_size,
        default=None,
        help="clip WxH (default: the source video's, up to 1920 wide; 1280x720 for lab files)",
    )
    p.add_argument("--no-hud", action="store_true", help="no time/phase/clearance overlay")
    p.add_argument("--no-compare", action="store_true", help="skip compare.mp4")


def cmd_blend(args) -> int:
    from synth.blend import BlendOptions, blend_motions, blend_report, plot_blend
    from synth.displacement import EditInfeasible

    from .motion_io import read_motion, report_paths, write_motion_outputs

    if not str(args.output).lower().endswith(".csv"):
        raise BadInput(f"{args.output}: the blend is written as a .csv (with its .json)")
    a, b = read_motion(args.a), read_motion(args.b)
    try:
        options = BlendOptions(side=args.side, cycles=args.cycles)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    try:
        result = blend_motions(a, b, options=options)
    except EditInfeasible as exc:
        raise BadInput(f"{args.a} -> {args.b}: {exc}") from None
    report = blend_report(a, b, result)
    out = Path(args.output)
    write_motion_outputs(
        out, result.motion, report=report, plot=lambda png: plot_blend(a, b, result, png)
    )
    report_path, _ = report_paths(out)
    t0, t1 = report["transition"]["t_s"]
    print(
        f"{out}: {result.motion.n_frames} frames; transition {t0:.2f}-{t1:.2f} s from the "
        f"{report['side']} heel strike, max |Δu| {report['max_abs_du_radps2']:.0f} rad/s²; "
        f"report {report_path.name}"
    )
    return 0


STAIRS_MAX_PENETRATION_M = 0.002  # issue 6: no foot point inside the stairs by more


def cmd_stairs(args) -> int:
    from synth.stairs import StairsInfeasible, StairSpec, climb_stairs, identified_swing_terms
    from synth.stairs_report import plot_climb, stairs_report

    from .motion_io import report_paths, write_motion_outputs
    from .skeleton import Skeleton

    if not str(args.output).lower().endswith(".csv"):
        raise BadInput(f"{args.output}: the climb is written as a .csv (with its .json)")
    try:
        spec = StairSpec(rise_m=args.rise, going_m=args.going, steps=args.steps)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    identified = None
    if args.model:
        from .model_io import read_model

        doc = read_model(args.model)
        try:
            identified = identified_swing_terms(doc)
        except ValueError as exc:
            raise BadInput(f"{args.model}: not a usable model.json ({exc})") from None
    try:
        motion, stats = climb_stairs(
            spec, skeleton=Skeleton.from_height(args.height_m), identified=identified
        )
    except StairsInfeasible as exc:
        raise BadInput(f"stairs {args.rise:g} x {args.going:g} m: {exc}") from None
    report = stairs_report(motion, stats)
    # a climb that goes through the stairs is no climb: said, nothing written
    depth_m, nosing_m = report["max_penetration_m"], report["min_nosing_clearance_m"]
    if depth_m > STAIRS_MAX_PENETRATION_M or (nosing_m is not None and nosing_m < 0):
        raise BadInput(
            f"stairs {args.rise:g} x {args.going:g} m: the climb "
            + ("the model gives " if identified else "")
            + f"goes {1e3 * depth_m:.0f} mm into the stairs (toe over the nosings >= "
            f"{nosing_m:.3f} m)"
            + ("; without --model the anthropometric gravity is used" if identified else "")
        )
    out = Path(args.output)
    write_motion_outputs(out, motion, report=report, plot=lambda png: plot_climb(motion, png))
    report_path, _ = report_paths(out)
    print(
        f"{out}: {spec.steps} steps up {spec.steps * spec.rise_m:.2f} m in "
        f"{report['duration_s']:.2f} s ({motion.n_frames} frames), solved in "
        f"{stats['solve_time_s']:.2f} s; toe over the nosings >= "
        f"{report['min_nosing_clearance_m']:.3f} m, penetration "
        f"{1e3 * report['max_penetration_m']:.2f} mm; report {report_path.name}"
    )
    return 0


def cmd_export(args) -> int:
    from .exchange import export_motion
    from .motion_io import read_motion

    motion = read_motion(args.motion)
    suffix = Path(args.output).suffix.lower().lstrip(".")
    if suffix != args.to:
        raise BadInput(f"{args.output}: a --to {args.to} file should end in .{args.to}")
    export_motion(motion, args.output, to=args.to)
    print(f"{args.output}: {motion.n_frames} frames at {motion.fps:g} fps as {args.to.upper()}")
    return 0


def cmd_import(args) -> int:
    from .exchange.importing import import_markers

    out = Path(args.output)
    present = [n for n in ("motion.csv", "markers.csv") if (out / n).exists()]
    if present and not args.overwrite:
        raise BadInput(f"{out}: already holds {', '.join(present)}; pass --overwrite")
    from .exchange.lab_motion import LabOptions

    options = LabOptions(straight_part=args.straight_part)
    report = import_markers(args.file, out, map_path=args.map, options=options)
    n_hs = sum(len(v) for k, v in report["events"].items() if k.startswith("heel_strike"))
    print(
        f"{out}: {report['frames']} frames at {report['fps']:g} fps, {n_hs} heel strikes, "
        f"{report['frames_with_filled_markers']} frame(s) with filled markers "
        f"({report['map']} map); see import_report.json"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rotosynth",
        description="Marker video to editable planar biped "
        "animation (track, identify, edit, synthesise, render).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("render", help="render a motion to an H.264 clip")
    p.add_argument("motion", help="motion.csv (with its .json sidecar)")
    p.add_argument("-o", "--output", required=True, type=_mp4, help="clip .mp4")
    p.add_argument("--size", type=_size, default=(1280, 720), help="WxH (default 1280x720)")
    p.add_argument("--fps", type=_positive, default=None, help="frame rate (default: motion's)")
    p.add_argument("--ghost", default=None, help="second motion drawn translucent")
    p.add_argument("--static", action="store_true", help="fixed camera framing the whole motion")
    p.add_argument(
        "--msaa",
        type=int,
        choices=(0, 2, 4),
        default=4,
        help="MSAA samples (default 4); 0 keeps only the shader's analytic edge AA (faster)",
    )
    p.add_argument("--hud", action="store_true", help="overlay time, phase and swing clearance")
    p.add_argument("--png", default=None, metavar="DIR", help="also write the frames as PNGs")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("film", help="virtual camera: synthetic capture + ground truth")
    p.add_argument("motion", help="motion.csv (with its .json sidecar)")
    p.add_argument("-o", "--output", required=True, type=_mp4, help="video .mp4")
    p.add_argument("--size", type=_size, default=(960, 540), help="WxH (default 960x540)")
    p.add_argument("--fps", type=_positive, default=None, help="frame rate (default: motion's)")
    p.add_argument(
        "--direction",
        choices=("ltr", "rtl"),
        default="ltr",
        help="walks left-to-right or right-to-left",
    )
    p.add_argument("--walk", choices=("as-is", "overground", "treadmill"), default="as-is")
    p.add_argument("--noise", type=float, default=2.5, help="sensor noise, 8-bit levels (std)")
    p.add_argument("--blur", type=int, default=3, help="sub-frames per frame (motion blur)")
    p.add_argument(
        "--marker-size", type=_positive, default=0.028, help="marker diameter / subject height"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--lens-k1",
        type=float,
        default=0.0,
        help="radial lens distortion (OpenCV k1, focal length = image width; "
        "the _film.json is then also a calibration for track)",
    )
    p.add_argument(
        "--vary",
        type=int,
        default=None,
        metavar="SEED",
        help="draw camera, lens, colour rendering, backdrop objects, body and pace from SEED",
    )
    p.set_defaults(func=cmd_film)

    p = sub.add_parser("track", help="track coloured markers: markers, motion, overlay")
    p.add_argument("video", help="side-view video (H.264 MP4 or anything FFmpeg reads)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--height-m", type=_positive, default=None, help="subject's height, m")
    p.add_argument("--calibration", default=None, help="JSON with px_per_m")
    p.add_argument("--config", default=None, help="TOML: marker colours, filter, gaps")
    p.add_argument("--no-overlay", action="store_true", help="skip overlay.mp4")
    p.add_argument(
        "--camera-distance-m",
        type=_positive,
        default=None,
        help="camera to the near markers' plane, m (with --leg-separation-m: far-leg parallax)",
    )
    p.add_argument(
        "--leg-separation-m", type=_positive, default=None, help="far leg's markers farther, m"
    )
    p.add_argument("--near-side", choices=("l", "r"), default=None, help="leg nearer the camera")
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("calibrate", help="lens and scale from a checkerboard video")
    p.add_argument("video", help="video of a checkerboard shown in several poses")
    p.add_argument("-o", "--output", required=True, help="CAL.json")
    p.add_argument("--pattern", default="9x6", help="inner corners, columns x rows")
    p.add_argument("--square-m", type=_positive, default=0.025, help="square size, m")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("solve", help="learn the controls of one point-to-point movement")
    p.add_argument("spec", help="SPEC.toml (objective, control, T_s, [dof.<name>] tables)")
    p.add_argument("-o", "--output", required=True, help="OUT.json")
    p.add_argument("--plot", default=None, help="also write angles and controls to a PNG")
    p.add_argument("--samples", type=int, default=101, help="trajectory samples in OUT.json")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("identify", help="identify the per-DOF reduced models (PySINDy)")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("-o", "--output", required=True, help="MODEL.json (plots beside it)")
    p.add_argument("--control", default=None, help="control.csv with time_s,u_<dof> columns")
    p.add_argument("--derivative", choices=DERIVATIVE_METHODS, default="savgol")
    p.add_argument("--derivative-options", type=_options, default=None, help="e.g. window_s=0.12")
    p.add_argument("--phases", choices=("auto", "gait", "whole"), default="auto")
    p.add_argument("--dofs", default=None, help="comma-separated DOFs (default: all that move)")
    p.add_argument("--print", action="store_true", help="print the identified equations")
    p.add_argument("--no-plot", action="store_true", help="skip the per-DOF PNG plots")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("edit", help="edit a captured gait by motion displacement")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("-o", "--output", default=None, help="OUT.csv (+ .json, _report.json, .png)")
    _edit_arguments(p, clearance=None)
    group = p.add_mutually_exclusive_group()
    group.add_argument("--height-m", type=_positive, default=None, help="retarget to a height")
    group.add_argument("--segment-lengths", default=None, help="retarget: JSON/TOML lengths")
    p.add_argument("--show-primitives", action="store_true", help="print primitive movements")
    p.set_defaults(func=cmd_edit)

    p = sub.add_parser("run", help="track -> identify -> edit -> render one video")
    p.add_argument("video", help="side-view marker video, or a TRC / C3D / BVH file")
    _run_arguments(p)
    p.add_argument("--overwrite", action="store_true", help="replace results already in DIR")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("batch", help="many videos (or motions) through run, in parallel")
    p.add_argument("input", help="folder of videos / motion.csv files (searched recursively)")
    _run_arguments(p)
    p.add_argument("-j", "--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--resume", action="store_true", help="skip clips the manifest has done")
    p.add_argument("--overwrite", action="store_true", help="redo an earlier batch in OUT")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p.set_defaults(func=cmd_batch)

    p = sub.add_parser("blend", help="a dynamics-based transition from clip A into clip B")
    p.add_argument("a", help="A: motion.csv (with its .json) played first")
    p.add_argument("b", help="B: motion.csv the transition leads into")
    p.add_argument("-o", "--output", required=True, help="OUT.csv (+ .json, _report.json, .png)")
    p.add_argument("--side", choices=("l", "r"), default=None, help="heel strike to start at")
    p.add_argument("--cycles", type=int, default=1, help="gait cycles of transition (1)")
    p.set_defaults(func=cmd_blend)

    p = sub.add_parser("stairs", help="synthesise climbing stairs (learning control)")
    p.add_argument("--rise", type=_positive, required=True, help="riser height, m")
    p.add_argument("--going", type=_positive, required=True, help="tread depth, m")
    p.add_argument("--steps", type=int, required=True, help="number of steps")
    p.add_argument("--height-m", type=_positive, default=1.75, help="figure's height (1.75)")
    p.add_argument("--model", default=None, help="model.json: identified swing dynamics")
    p.add_argument("-o", "--output", required=True, help="OUT.csv (+ .json, _report.json, .png)")
    p.set_defaults(func=cmd_stairs)

    p = sub.add_parser("export", help="a motion as BVH, OpenSim MOT, C3D or TRC")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("--to", required=True, choices=EXPORT_NAMES)
    p.add_argument("-o", "--output", required=True, help="FILE.bvh|.mot|.c3d|.trc")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("import", help="lab marker file (TRC, C3D) or BVH -> markers + motion")
    p.add_argument("file", help="FILE.trc, FILE.c3d or FILE.bvh")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--map", default=None, help="MAP.toml: biped marker -> source labels")
    _straight_part_argument(p)
    p.add_argument("--overwrite", action="store_true", help="replace an earlier import in DIR")
    p.set_defaults(func=cmd_import)

    p = sub.add_parser("demo", help="run the pipeline on the committed sample video")
    p.add_argument("-o", "--output", default="demo_out", help="folder (default ./demo_out)")
    p.set_defaults(func=cmd_demo)
    for name, sp in sub.choices.items():
        sp._sub = name
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BadInput as exc:
        sys.stderr.write(f"rotosynth {args.command}: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("rotosynth: interrupted\n")
        return 130
    except Exception as exc:  # an internal error: one line unless debugging
        if os.environ.get("ROTOSYNTH_DEBUG"):
            raise
        sys.stderr.write(f"rotosynth {args.command}: internal error: {type(exc).__name__}: {exc}\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
