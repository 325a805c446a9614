"""Issue-6 figures of the clearance edit: ``python benchmarks/edit.py``.

Edits ``walk_scuff``'s true motion and its tracked motion (tracked here from
``sample_videos/walk_scuff.mp4``) with ``--clearance 0.02`` and prints, per input:
the swing-sole clearance (whole SS, and SS without its three kept edge frames),
the stance skate before/after, the angle change, the boundary-state error at
untargeted knots, the Δu used against its declared bounds (per DOF: the capture's own
peaks, or with the tracked motion's own identified model its controls' ranges), the
swings left short, the RMS angle distance to walk_clean's true motion before/after, and
the edit time (median of 7).

``python benchmarks/edit.py --blend``: ``blend --model`` on walk_clean's true motion
low-passed at 6 Hz (as the tracker filters) into itself 1.2 × faster, on the model
identified from it, beside the kinematic blend in the same run: the end-state error, the
control change per DOF against its model bound, the angle change, penetration and skate.

``python benchmarks/edit.py --issue19``: issue 19's edits on the motions users bring.
walk_clean's true motion scuffed 15, 20, 30 and 40 mm deep (``sample_gaits.scuffing_gait``),
each whole and cut in mid-swing at both ends, each with its own phases, with coarse
ones (``DS``/``SS`` only) and with empty phase and contact columns, edited with
``--clearance 0.02``: per case whether it was refused, the least clearance of the complete
swings (whole swing, and inside SS), of the cut ones, the swings reported short, the
largest angle change and the largest boundary-state error at untargeted knots.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from pipeline.formats.motion_io import read_motion  # noqa: E402
from pipeline.track import track_video  # noqa: E402
from synth.edit.editing import EditOptions, edit_motion  # noqa: E402
from synth.edit.report import edit_report  # noqa: E402

SAMPLES = REPO / "sample_videos"


def figures(label: str, motion, clean, *, model=None) -> None:
    options = EditOptions(clearance_m=0.02)
    times, cpu = [], []
    for _ in range(7):
        t0, c0 = time.perf_counter(), time.process_time()
        result = edit_motion(motion, options, model=model)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    report = edit_report(motion, result)
    clip, bounds = report["clip"], report["bounds"]
    inside = min(
        s["min_clearance_inside_m"]["after"] for s in report["steps"] if s["min_clearance_inside_m"]
    )
    n = min(motion.n_frames, clean.n_frames)

    def to_clean(m):
        return np.degrees(np.sqrt(np.mean((m.angles_rad[:n] - clean.angles_rad[:n]) ** 2)))

    c = clip["min_swing_clearance_m"]
    s = clip["stance_skate_mm_per_frame"]
    reached = sum(sw.reached for sw in result.swings)
    print(
        f"{label}: {len(result.swings)} swings edited, {reached} reach 2 cm; "
        f"bounds from {bounds['source']}"
    )
    print(f"  min swing clearance {c['before']:.4f} -> {c['after']:.4f} m (inside SS {inside:.4f})")
    print(f"  stance skate {s['before']:.2f} -> {s['after']:.2f} mm/frame")
    print(
        f"  angle change rms {clip['angle_change_deg']['rms']:.2f} deg, "
        f"max {clip['angle_change_deg']['max']:.2f} deg"
    )
    print(f"  boundary error at untargeted knots {clip['boundary_error_rad']:.1e} rad")
    print(
        f"  |du| {clip['max_abs_du_radps2']:.0f} <= {bounds['du_max_radps2']:.0f} rad/s^2, "
        f"|du/dt| {clip['max_abs_du_rate_radps3']:.0f} <= {bounds['du_rate_max_radps3']:.0f} rad/s^3"
    )
    per_dof = bounds.get("per_dof", {})
    print(
        "  bounds per DOF |du| / |du/dt|: "
        + ", ".join(
            f"{d} {b['du_max_radps2']:.0f} / {b['du_rate_max_radps3']:.0f}"
            for d, b in per_dof.items()
        )
    )
    for line in report["not_reached"]:
        print(f"  short: {line}")
    print(f"  rms to walk_clean truth {to_clean(motion):.2f} -> {to_clean(result.motion):.2f} deg")
    print(
        f"  edit time median {statistics.median(times) * 1000:.0f} ms (aim <= 500 ms), CPU "
        f"{statistics.median(cpu) * 1000:.0f} ms; load average {os.getloadavg()[0]:.1f}"
    )


def feet_figures(label: str, motion, options: EditOptions) -> None:
    """Stance skate and foot penetration of a retargeting / step-length edit."""
    result = edit_motion(motion, options)
    clip = edit_report(motion, result)["clip"]
    skate, pen = clip["stance_skate_mm_per_frame"], clip["penetration_m"]
    worst = clip["stance_skate_max_mm_per_frame"]
    print(
        f"{label}: skate {skate['before']:.2f} -> {skate['after']:.2f} mm/frame "
        f"(worst frame {worst['before']:.2f} -> {worst['after']:.2f}), "
        f"penetration {1e3 * pen['before']:.1f} -> {1e3 * pen['after']:.1f} mm, "
        f"step length {clip['step_length_m']['before']:.3f} -> "
        f"{clip['step_length_m']['after']:.3f} m, angle change max "
        f"{clip['angle_change_deg']['max']:.1f} deg"
    )


def _forms(motion):
    """``motion`` with its own phases, coarse ones (TO and L as DS) and none at all."""
    yield "own phases", motion
    coarse = np.where(np.isin(motion.phase, ["TO", "L"]), "DS", motion.phase)
    yield "DS/SS only", motion.with_(phase=coarse)
    empty = np.full(motion.n_frames, "", dtype="<U2")
    yield "empty", motion.with_(phase=empty, contact=np.zeros_like(motion.contact), events={})


def _cut(motion):
    """``motion`` from mid-swing of its second SS run to mid-swing of its second-last."""
    from pipeline.core.phases import runs

    ss = [(a, b) for label, a, b in runs(np.asarray(motion.phase)) if label == "SS"]
    cut = motion.frames((ss[1][0] + ss[1][1]) // 2, (ss[-2][0] + ss[-2][1]) // 2)
    return cut.with_(time_s=cut.time_s - cut.time_s[0])


def issue19() -> None:
    """The table of issue 19's edit figures (see the module doc)."""
    from pipeline.film.sample_gaits import scuffing_gait
    from synth.edit.displacement import EditInfeasible

    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    print(
        "scuff mm | clip | phases | refused | least before mm | complete swings: least "
        "clearance mm (inside SS) | cut swings: least mm | short | angle change max deg | "
        "boundary error rad"
    )
    print("--- | --- | --- | --- | --- | --- | --- | --- | --- | ---")
    for depth_mm in (15, 20, 30, 40):
        scuffed, _ = scuffing_gait(clean, depth_m=depth_mm / 1000)
        for clip, motion in (("whole", scuffed), ("cut mid-swing", _cut(scuffed))):
            for form, given in _forms(motion):
                try:
                    result = edit_motion(given, EditOptions(clearance_m=0.02))
                except EditInfeasible as exc:
                    print(f"{depth_mm} | {clip} | {form} | yes: {exc} | | | | | |")
                    continue
                report = edit_report(given, result)
                end = float(given.time_s[-1])
                cut = [s for s in report["steps"] if s["t0_s"] <= 0 or s["t1_s"] >= end - 1e-9]
                whole = [s for s in report["steps"] if s not in cut]
                least = min(s["min_clearance_m"]["after"] for s in whole)
                inside = min(s["min_clearance_inside_m"]["after"] for s in whole)
                cut_least = min((s["min_clearance_m"]["after"] for s in cut), default=None)
                cut_text = "-" if cut_least is None else f"{1e3 * cut_least:.1f} ({len(cut)})"
                before = min(s["min_clearance_m"]["before"] for s in report["steps"])
                print(
                    f"{depth_mm} | {clip} | {form} | no | {1e3 * before:.1f} | "
                    f"{1e3 * least:.1f} ({1e3 * inside:.1f}), "
                    f"{len(whole)} swings | {cut_text} | {len(report['not_reached'])} | "
                    f"{report['clip']['angle_change_deg']['max']:.2f} | "
                    f"{max(s['boundary_error_rad'] for s in report['steps']):.1e}"
                )


def blend_figures() -> None:
    from identify import ReducedModelIdentifier, write_model
    from pipeline.core.filters import zero_lag_lowpass
    from synth.edit.blend import blend_motions, blend_report
    from synth.edit.editing import retime, with_foot_phases

    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    smooth = clean.with_(
        angles_rad=zero_lag_lowpass(clean.angles_rad, fps=clean.fps, cutoff_hz=6.0),
        hip_xy_m=zero_lag_lowpass(clean.hip_xy_m, fps=clean.fps, cutoff_hz=6.0),
    )
    a = with_foot_phases(smooth)[0]
    b = retime(a, rate_scale=1.2)
    with tempfile.TemporaryDirectory() as tmp:
        doc = write_model(
            ReducedModelIdentifier().fit(a), Path(tmp) / "model.json", source={}, plots=False
        )
    for label, model in (("kinematic", None), ("on the model", doc)):
        t0 = time.process_time()
        result = blend_motions(a, b, model=model)
        cpu = time.process_time() - t0
        r = blend_report(a, b, result)
        print(
            f"blend {label} ({r['solved_on']}): end state {r['end_state_error']['angle_rad']:.1e} rad, "
            f"angle change rms {r['angle_change_deg']['rms']:.2f} deg, "
            f"penetration {1e3 * r['penetration_m']['transition']:.1f} mm, "
            f"skate {r['stance_skate_mm_per_frame']['transition']:.2f} mm/frame, CPU {cpu:.2f} s"
        )
        bounds = (r["bounds"] or {}).get("per_dof", {})
        for dof, used in (r["du_used_per_dof"] or {}).items():
            if dof in bounds:
                b_dof = bounds[dof]
                print(
                    f"  {dof}: |du| {used['du_radps2']:.1f} <= {b_dof['du_max_radps2']:.1f} rad/s^2, "
                    f"|du/dt| {used['du_rate_radps3']:.0f} <= {b_dof['du_rate_max_radps3']:.0f} rad/s^3"
                )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--issue19", action="store_true", help="issue 19's edit figures")
    parser.add_argument("--blend", action="store_true", help="blend --model's figures")
    args = parser.parse_args()
    if args.issue19:
        issue19()
        return
    if args.blend:
        blend_figures()
        return
    clean = read_motion(SAMPLES / "walk_clean_motion.csv")
    figures("walk_scuff true motion", read_motion(SAMPLES / "walk_scuff_motion.csv"), clean)
    feet_figures(
        "walk_clean retargeted 20 % shorter",
        clean,
        EditOptions(skeleton=clean.skeleton.scaled(0.8)),
    )
    feet_figures("walk_clean step length x 1.2", clean, EditOptions(step_length_scale=1.2))
    feet_figures("walk_clean --plant-feet", clean, EditOptions(plant_feet=True))
    with tempfile.TemporaryDirectory() as tmp:
        track_video(SAMPLES / "walk_scuff.mp4", Path(tmp), height_m=1.8, overlay=False)
        tracked = read_motion(Path(tmp) / "motion.csv")
        figures("walk_scuff tracked", tracked, clean)
        # bounded by the model identified from the tracked motion (as `rotosynth run` does)
        from identify import ReducedModelIdentifier, write_model
        from pipeline.formats.model_io import parse_model

        doc = write_model(
            ReducedModelIdentifier().fit(tracked), Path(tmp) / "model.json", source={}, plots=False
        )
        model = parse_model(doc, where=str(Path(tmp) / "model.json"))
        figures(
            "walk_scuff tracked, --model (its own identified model)", tracked, clean, model=model
        )


if __name__ == "__main__":
    main()
