"""The ``rotosynth`` commands on videos and lab files: render, film, demo, batch, run,
track, calibrate, export, import."""

from __future__ import annotations

import sys
from pathlib import Path

from ...core.errors import BadInput
from ...edge.edit import at_the_edge, warn_shortfalls
from .common import parallax_of, print_run, progress_bar, run_options_of, scale_of

REPO_ROOT = Path(__file__).resolve().parents[3]


def cmd_render(args) -> int:
    from ...formats.motion_io import read_motion
    from ...render.clip import RenderOptions, output_times, render_motion
    from ..run import with_progress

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
        progress_bar,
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
    from ...film.filming import FilmOptions
    from ...formats.motion_io import read_motion

    motion = read_motion(args.motion)
    w, h = args.size
    if args.vary is not None:
        from ...film.variation import random_film

        # another camera, look and subject drawn from the seed (overrides the options)
        options, look, motion = random_film(args.vary, motion)
        return _film(motion, args, options, look)
    options = at_the_edge(
        FilmOptions,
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
    return _film(motion, args, options, None)


def _film(motion, args, options, look) -> int:
    from ...film.filming import film_motion
    from ..run import with_progress

    n = int((motion.time_s[-1] - motion.time_s[0]) * (options.fps or motion.fps)) + 1
    info = with_progress(
        progress_bar, "film", n, film_motion, motion, args.output, options=options, look=look
    )
    stem = Path(args.output).with_suffix("")
    print(
        f"{args.output}: {info['frames']} frames, {info['px_per_m']:.1f} px/m; truth in "
        f"{stem}_truth.csv, {stem}_motion.csv, {stem}_film.json"
    )
    return 0


def cmd_demo(args) -> int:
    from ...formats.tomlio import read_json
    from ..run import RunOptions, run_pipeline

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
    px_per_m = float(read_json(camera, what="sample camera")["px_per_m"])
    options = RunOptions(px_per_m=px_per_m, overwrite=True)
    report = run_pipeline(video, out, options=options, progress=progress_bar)
    print_run(report, out, "demo")
    warn_shortfalls("demo", report["stages"]["edit"]["not_reached"])
    return 0


def cmd_batch(args) -> int:
    from tqdm import tqdm

    from ..batch import run_batch, summary_table

    if args.jobs < 1:
        raise BadInput("-j must be at least 1")
    options = run_options_of(args, overwrite=args.overwrite)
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


def cmd_run(args) -> int:
    from ...exchange.labread import LAB_SUFFIXES

    if Path(args.video).suffix.lower() in LAB_SUFFIXES and (args.height_m or args.calibration):
        # a lab file is in its own units already: a scale would be silently ignored
        raise BadInput(
            f"{args.video}: --height-m and --calibration scale a video; a lab file carries "
            "its own units (leave them out)"
        )
    options = run_options_of(args, overwrite=args.overwrite)
    from ..run import run_pipeline

    report = run_pipeline(args.video, args.output, options=options, progress=progress_bar)
    print_run(report, Path(args.output), "run")
    warn_shortfalls("run", report["stages"]["edit"]["not_reached"])
    return 0


def cmd_track(args) -> int:
    from ...formats.video import expected_frames, probe_video
    from ...track import read_track_config

    # the configuration, the scale and the video checked before the tracker is loaded
    config = read_track_config(args.config)
    height_m, px_per_m, lens = scale_of(args)
    if height_m is None and px_per_m is None:
        raise BadInput("give the subject's height (--height-m H) or --calibration FILE")
    frames = expected_frames(probe_video(args.video))
    from ...track import track_video
    from ..run import with_progress

    report = with_progress(
        progress_bar,
        "track",
        frames,
        track_video,
        args.video,
        args.output,
        config=config,
        height_m=height_m,
        px_per_m=px_per_m,
        lens=lens,
        overlay=not args.no_overlay,
        parallax=parallax_of(args),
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
    from ...track.calibrate import calibrate_video, write_calibration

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


def cmd_export(args) -> int:
    from ...exchange import export_motion
    from ...formats.motion_io import read_motion

    motion = read_motion(args.motion)
    suffix = Path(args.output).suffix.lower().lstrip(".")
    if suffix != args.to:
        raise BadInput(f"{args.output}: a --to {args.to} file should end in .{args.to}")
    export_motion(motion, args.output, to=args.to)
    print(f"{args.output}: {motion.n_frames} frames at {motion.fps:g} fps as {args.to.upper()}")
    return 0


def cmd_import(args) -> int:
    out = Path(args.output)
    present = [n for n in ("motion.csv", "markers.csv") if (out / n).exists()]
    if present and not args.overwrite:
        raise BadInput(f"{out}: already holds {', '.join(present)}; pass --overwrite")
    if args.map is not None:
        from ...exchange.marker_map import read_marker_map

        read_marker_map(args.map)  # refused here, before the lab reader is loaded
    from ...exchange.importing import import_markers
    from ...exchange.lab_motion import LabOptions

    options = LabOptions(straight_part=args.straight_part)
    report = import_markers(args.file, out, map_path=args.map, options=options)
    n_hs = sum(len(v) for k, v in report["events"].items() if k.startswith("heel_strike"))
    print(
        f"{out}: {report['frames']} frames at {report['fps']:g} fps, {n_hs} heel strikes, "
        f"{report['frames_with_filled_markers']} frame(s) with filled markers "
        f"({report['map']} map); see import_report.json"
    )
    return 0
