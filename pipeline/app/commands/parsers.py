"""One function per ``rotosynth`` command adding its parser: its arguments, help and
handler (in :mod:`pipeline.app.commands.capture`, ``.control``, ``.studio``: imported
when the command runs, and they import the stages only then)."""

from __future__ import annotations

from importlib import import_module

from .arguments import (
    DERIVATIVE_METHODS,
    EXPORT_NAMES,
    edit_arguments,
    mp4,
    options,
    positive_number,
    run_arguments,
    size,
    straight_part_argument,
    task_arguments,
)


def _handler(name: str):
    """``args -> exit status``: the handler ``name`` (``"capture.cmd_run"``: module of
    :mod:`pipeline.app.commands` and function), imported when the command runs, so that
    building the parser imports none of the handlers' modules."""
    module, _, function = name.partition(".")

    def run(args) -> int:
        return getattr(import_module(f"{__package__}.{module}"), function)(args)

    return run


def add_render(sub) -> None:
    """``rotosynth render``."""
    p = sub.add_parser("render", help="render a motion to an H.264 clip")
    p.add_argument("motion", help="motion.csv (with its .json sidecar)")
    p.add_argument("-o", "--output", required=True, type=mp4, help="clip .mp4")
    p.add_argument("--size", type=size, default=(1280, 720), help="WxH (default 1280x720)")
    p.add_argument(
        "--fps", type=positive_number, default=None, help="frame rate (default: motion's)"
    )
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
    p.set_defaults(func=_handler("capture.cmd_render"))


def add_film(sub) -> None:
    """``rotosynth film``."""
    p = sub.add_parser("film", help="virtual camera: synthetic capture + ground truth")
    p.add_argument("motion", help="motion.csv (with its .json sidecar)")
    p.add_argument("-o", "--output", required=True, type=mp4, help="video .mp4")
    p.add_argument("--size", type=size, default=(960, 540), help="WxH (default 960x540)")
    p.add_argument(
        "--fps", type=positive_number, default=None, help="frame rate (default: motion's)"
    )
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
        "--marker-size",
        type=positive_number,
        default=0.028,
        help="marker diameter / subject height",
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
    p.set_defaults(func=_handler("capture.cmd_film"))


def add_track(sub) -> None:
    """``rotosynth track``."""
    p = sub.add_parser("track", help="track coloured markers: markers, motion, overlay")
    p.add_argument("video", help="side-view video (H.264 MP4 or anything FFmpeg reads)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--height-m", type=positive_number, default=None, help="subject's height, m")
    p.add_argument("--calibration", default=None, help="JSON with px_per_m")
    p.add_argument("--config", default=None, help="TOML: marker colours, filter, gaps")
    p.add_argument("--no-overlay", action="store_true", help="skip overlay.mp4")
    p.add_argument(
        "--camera-distance-m",
        type=positive_number,
        default=None,
        help="camera to the near markers' plane, m (with --leg-separation-m: far-leg parallax)",
    )
    p.add_argument(
        "--leg-separation-m",
        type=positive_number,
        default=None,
        help="far leg's markers farther, m",
    )
    p.add_argument("--near-side", choices=("l", "r"), default=None, help="leg nearer the camera")
    p.set_defaults(func=_handler("capture.cmd_track"))


def add_calibrate(sub) -> None:
    """``rotosynth calibrate``."""
    p = sub.add_parser("calibrate", help="lens and scale from a checkerboard video")
    p.add_argument("video", help="video of a checkerboard shown in several poses")
    p.add_argument("-o", "--output", required=True, help="CAL.json")
    p.add_argument("--pattern", default="9x6", help="inner corners, columns x rows")
    p.add_argument("--square-m", type=positive_number, default=0.025, help="square size, m")
    p.set_defaults(func=_handler("capture.cmd_calibrate"))


def add_solve(sub) -> None:
    """``rotosynth solve``."""
    p = sub.add_parser("solve", help="learn the controls of one point-to-point movement")
    p.add_argument("spec", help="SPEC.toml (objective, control, T_s, [dof.<name>] tables)")
    p.add_argument("-o", "--output", required=True, help="OUT.json")
    p.add_argument("--plot", default=None, help="also write angles and controls to a PNG")
    p.add_argument("--samples", type=int, default=101, help="trajectory samples in OUT.json")
    p.set_defaults(func=_handler("control.cmd_solve"))


def add_identify(sub) -> None:
    """``rotosynth identify``."""
    p = sub.add_parser("identify", help="identify the per-DOF reduced models (PySINDy)")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("-o", "--output", required=True, help="MODEL.json (plots beside it)")
    p.add_argument("--control", default=None, help="control.csv with time_s,u_<dof> columns")
    p.add_argument("--derivative", choices=DERIVATIVE_METHODS, default="savgol")
    p.add_argument("--derivative-options", type=options, default=None, help="e.g. window_s=0.12")
    p.add_argument("--phases", choices=("auto", "gait", "whole"), default="auto")
    p.add_argument("--dofs", default=None, help="comma-separated DOFs (default: all that move)")
    p.add_argument("--print", action="store_true", help="print the identified equations")
    p.add_argument("--no-plot", action="store_true", help="skip the per-DOF PNG plots")
    p.set_defaults(func=_handler("control.cmd_identify"))


def add_edit(sub) -> None:
    """``rotosynth edit``."""
    p = sub.add_parser("edit", help="edit a captured gait by motion displacement")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("-o", "--output", default=None, help="OUT.csv (+ .json, _report.json, .png)")
    edit_arguments(p, clearance=None)
    p.add_argument(
        "--model",
        default=None,
        help="model.json of the subject (identify, run): Δu bounded by its identified controls",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--height-m", type=positive_number, default=None, help="retarget to a height"
    )
    group.add_argument("--segment-lengths", default=None, help="retarget: JSON/TOML lengths")
    p.add_argument("--show-primitives", action="store_true", help="print primitive movements")
    p.set_defaults(func=_handler("control.cmd_edit"))


def add_run(sub) -> None:
    """``rotosynth run``."""
    p = sub.add_parser("run", help="track -> identify -> edit -> render one video")
    p.add_argument("video", help="side-view marker video, or a TRC / C3D / BVH file")
    run_arguments(p)
    p.add_argument("--overwrite", action="store_true", help="replace results already in DIR")
    p.set_defaults(func=_handler("capture.cmd_run"))


def add_batch(sub) -> None:
    """``rotosynth batch``."""
    p = sub.add_parser("batch", help="many videos (or motions) through run, in parallel")
    p.add_argument("input", help="folder of videos / motion.csv files (searched recursively)")
    run_arguments(p)
    p.add_argument("-j", "--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--resume", action="store_true", help="skip clips the manifest has done")
    p.add_argument("--overwrite", action="store_true", help="redo an earlier batch in OUT")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p.set_defaults(func=_handler("capture.cmd_batch"))


def add_blend(sub) -> None:
    """``rotosynth blend``."""
    p = sub.add_parser("blend", help="a dynamics-based transition from clip A into clip B")
    p.add_argument("a", help="A: motion.csv (with its .json) played first")
    p.add_argument("b", help="B: motion.csv the transition leads into")
    p.add_argument("-o", "--output", required=True, help="OUT.csv (+ .json, _report.json, .png)")
    p.add_argument("--side", choices=("l", "r"), default=None, help="heel strike to start at")
    p.add_argument("--cycles", type=int, default=1, help="gait cycles of transition (1)")
    p.add_argument(
        "--model",
        default=None,
        help="model.json of A's subject: the displacement solved on it, its control change "
        "within the model's capacity (as edit --model)",
    )
    p.set_defaults(func=_handler("control.cmd_blend"))


def add_stairs(sub) -> None:
    """``rotosynth stairs``."""
    p = sub.add_parser("stairs", help="synthesise climbing (or descending) stairs")
    p.add_argument("--rise", type=positive_number, required=True, help="riser height, m")
    p.add_argument("--going", type=positive_number, required=True, help="tread depth, m")
    p.add_argument("--steps", type=int, required=True, help="number of steps")
    p.add_argument("--down", action="store_true", help="descend (from the top landing)")
    p.add_argument(
        "--landing-after",
        type=int,
        default=None,
        metavar="K",
        help="a flat landing after K steps (1 .. steps - 1)",
    )
    p.add_argument("--height-m", type=positive_number, default=1.75, help="figure's height (1.75)")
    p.add_argument("--model", default=None, help="model.json: identified swing dynamics")
    p.add_argument("-o", "--output", required=True, help="OUT.csv (+ .json, _report.json, .png)")
    p.set_defaults(func=_handler("control.cmd_stairs"))


def add_synth(sub) -> None:
    """``rotosynth synth``."""
    p = sub.add_parser("synth", help="re-synthesise a gait from its identified model")
    p.add_argument("motion", help="captured motion.csv (with its .json)")
    p.add_argument("--model", required=True, help="model.json of the subject (identify, run)")
    p.add_argument("-o", "--output", required=True, help="OUT.csv (+ .json, _report.json, .png)")
    task_arguments(p)
    p.set_defaults(func=_handler("control.cmd_synth"))


def add_export(sub) -> None:
    """``rotosynth export``."""
    p = sub.add_parser("export", help="a motion as BVH, OpenSim MOT, C3D or TRC")
    p.add_argument("motion", help="motion.csv (with its motion.json)")
    p.add_argument("--to", required=True, choices=EXPORT_NAMES)
    p.add_argument("-o", "--output", required=True, help="FILE.bvh|.mot|.c3d|.trc")
    p.set_defaults(func=_handler("capture.cmd_export"))


def add_import(sub) -> None:
    """``rotosynth import``."""
    p = sub.add_parser("import", help="lab marker file (TRC, C3D) or BVH -> markers + motion")
    p.add_argument("file", help="FILE.trc, FILE.c3d or FILE.bvh")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--map", default=None, help="MAP.toml: biped marker -> source labels")
    straight_part_argument(p)
    p.add_argument("--overwrite", action="store_true", help="replace an earlier import in DIR")
    p.set_defaults(func=_handler("capture.cmd_import"))


def add_studio(sub) -> None:
    """``rotosynth studio``."""
    p = sub.add_parser("studio", help="a window to scrub, edit and re-solve a gait live")
    p.add_argument("source", help="run folder (rotosynth run), video, or motion.csv")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting as its slider sets it (clearance=0.03, rate_scale=1.1, "
        "step_length_scale, du_max, du_rate_max, height_m, plant_feet, ghost, hud, ...; "
        "with a model task=synth (steps) or task=stairs (rise_m, going_m, stair_steps, "
        "down, landing_after))",
    )
    p.add_argument("--frame", type=int, default=None, help="frame shown (source frames, from 0)")
    p.add_argument("--screenshot", default=None, metavar="PNG", help="headless: write the view")
    p.add_argument("--save", default=None, metavar="CSV", help="headless: write the edited motion")
    p.add_argument(
        "--size", type=size, default=(1280, 720), help="render WxH without footage (1280x720)"
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--height-m", type=positive_number, default=None, help="video: height, m")
    group.add_argument("--calibration", default=None, help="video: JSON with px_per_m")
    p.set_defaults(func=_handler("studio.cmd_studio"))


def add_demo(sub) -> None:
    """``rotosynth demo``."""
    p = sub.add_parser("demo", help="run the pipeline on the committed sample video")
    p.add_argument("-o", "--output", default="demo_out", help="folder (default ./demo_out)")
    p.set_defaults(func=_handler("capture.cmd_demo"))


#: the commands in the order ``rotosynth --help`` lists them
COMMANDS = (
    add_render,
    add_film,
    add_track,
    add_calibrate,
    add_solve,
    add_identify,
    add_edit,
    add_run,
    add_batch,
    add_blend,
    add_stairs,
    add_synth,
    add_export,
    add_import,
    add_studio,
    add_demo,
)
