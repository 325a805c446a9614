"""Rendering speed: ``rotosynth render`` (moderngl, MSAA, H.264) vs matplotlib, same clip.

Both draw the walk_clean sample motion looped to ``--seconds`` at 1280x720 and
encode it with the same H.264 writer (PyAV, libx264). The matplotlib baseline
draws the stick figure (segments, joints, ground) with Agg, one figure reused,
``canvas.draw()`` + RGBA buffer per frame. Prints frames per second of each and
the ratio; every figure is the median of ``--repeats`` runs.

    .venv/bin/python benchmarks/render.py [--seconds 6] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.core.motion import Motion
from pipeline.core.skeleton import SEGMENT_POINTS
from pipeline.formats.motion_io import read_motion
from pipeline.formats.video import VideoWriter
from pipeline.render.clip import RenderOptions, render_motion

REPO = Path(__file__).resolve().parents[1]


def looped(motion: Motion, seconds: float) -> Motion:
    """The motion repeated (hip advancing) to ``seconds``."""
    n = int(seconds * motion.fps) + 1
    reps = int(np.ceil(n / motion.n_frames))
    span = (
        motion.hip_xy_m[-1, 0]
        - motion.hip_xy_m[0, 0]
        + motion.hip_xy_m[1, 0]
        - motion.hip_xy_m[0, 0]
    )
    hip = np.concatenate([motion.hip_xy_m + np.array([k * span, 0.0]) for k in range(reps)])[:n]
    ang = np.concatenate([motion.angles_rad] * reps)[:n]
    return motion.with_(
        time_s=np.arange(n) / motion.fps,
        hip_xy_m=hip,
        angles_rad=ang,
        contact=np.concatenate([motion.contact] * reps)[:n],
        phase=np.concatenate([motion.phase] * reps)[:n],
    )


def gl_draw_only(motion: Motion, width: int, height: int, samples: int = 4) -> float:
    """Frames per second of drawing + reading back without encoding."""
    from pipeline.render.renderer import Renderer
    from pipeline.render.scene import figure_rows, shadow_rows
    from pipeline.render.view import framing_views

    pts = motion.points()
    views = framing_views(pts, width=width, height=height, follow=True, time_s=motion.time_s)
    renderer = Renderer(width, height, samples=samples)
    t0 = time.perf_counter()
    for i in range(motion.n_frames):
        frame = {k: v[i] for k, v in pts.items()}
        rows = np.asarray(figure_rows(frame, motion.skeleton), "f4")
        shadows = np.asarray(shadow_rows(frame, motion.skeleton), "f4")
        renderer.render(views[i], rows, translucent=shadows)
    elapsed = time.perf_counter() - t0
    renderer.release()
    return motion.n_frames / elapsed


class _NoWriter:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def write(self, frame):
        pass


def matplotlib_clip(
    motion: Motion, path: Path, width: int, height: int, *, encode: bool = True
) -> float:
    """Draw (and encode) the stick-figure clip with matplotlib; returns frames per second."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = motion.points()
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    t0 = time.perf_counter()
    sink = VideoWriter(path, width=width, height=height, fps=motion.fps) if encode else _NoWriter()
    with sink as writer:
        for i in range(motion.n_frames):
            ax.cla()
            hx = pts["hip"][i, 0]
            ax.set_xlim(hx - 1.6, hx + 1.6)
            ax.set_ylim(-0.1, 1.9)
            ax.axis("off")
            ax.axhline(0.0, color="0.3", lw=2)
            for seg, (a, b) in SEGMENT_POINTS.items():
                xs = [pts[a][i, 0], pts[b][i, 0]]
                ys = [pts[a][i, 1], pts[b][i, 1]]
                ax.plot(
                    xs,
                    ys,
                    lw=10 if seg == "trunk" else 6,
                    solid_capstyle="round",
                    color="tab:blue" if seg == "trunk" else "tab:orange",
                    antialiased=True,
                )
            joints = np.array([pts[k][i] for k in pts])
            ax.scatter(joints[:, 0], joints[:, 1], s=30, color="white", edgecolors="k", zorder=3)
            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())
            writer.write(rgba[:, :, :3])
    elapsed = time.perf_counter() - t0
    plt.close(fig)
    return motion.n_frames / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--size", default="1280x720")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    motion = looped(read_motion(REPO / "sample_videos" / "walk_clean_motion.csv"), args.seconds)
    results: dict[str, list[float]] = {
        "moderngl MSAA4": [],
        "moderngl MSAA4 + ghost": [],
        "moderngl MSAA4 + ghost + HUD": [],
        "moderngl analytic AA, no MSAA": [],
        "matplotlib": [],
        "moderngl MSAA4 draw only": [],
        "moderngl analytic AA draw only": [],
        "matplotlib draw only": [],
    }
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "clip.mp4"
        for _ in range(args.repeats):
            opts = RenderOptions(width=width, height=height, samples=4)
            results["moderngl MSAA4"].append(render_motion(motion, out, options=opts)["fps"])
            results["moderngl MSAA4 + ghost"].append(
                render_motion(motion, out, options=opts, ghost=motion)["fps"]
            )
            hud = RenderOptions(width=width, height=height, samples=4, hud=True)
            results["moderngl MSAA4 + ghost + HUD"].append(
                render_motion(motion, out, options=hud, ghost=motion)["fps"]
            )
            opts0 = RenderOptions(width=width, height=height, samples=0)
            results["moderngl analytic AA, no MSAA"].append(
                render_motion(motion, out, options=opts0)["fps"]
            )
            results["matplotlib"].append(matplotlib_clip(motion, out, width, height))
            results["moderngl MSAA4 draw only"].append(gl_draw_only(motion, width, height))
            results["moderngl analytic AA draw only"].append(
                gl_draw_only(motion, width, height, samples=0)
            )
            results["matplotlib draw only"].append(
                matplotlib_clip(motion, out, width, height, encode=False)
            )
    med = {k: statistics.median(v) for k, v in results.items()}
    print(
        f"render benchmark: {motion.n_frames} frames {width}x{height}, H.264 (libx264), "
        f"median of {args.repeats}"
    )
    for name, fps in med.items():
        print(
            f"  {name:32s} {fps:7.1f} fps   (runs: {', '.join(f'{v:.1f}' for v in results[name])})"
        )
    print(
        f"  speed-up MSAA4 / matplotlib (with encoding): "
        f"{med['moderngl MSAA4'] / med['matplotlib']:.2f}x"
    )
    print(
        f"  speed-up analytic AA / matplotlib (with encoding): "
        f"{med['moderngl analytic AA, no MSAA'] / med['matplotlib']:.2f}x"
    )
    print(
        f"  speed-up MSAA4 / matplotlib (draw only): "
        f"{med['moderngl MSAA4 draw only'] / med['matplotlib draw only']:.2f}x"
    )


if __name__ == "__main__":
    main()
