"""Real gait-lab files (``../shared/data/lab/``) through ``rotosynth import``.

Per file: whether ``rotosynth import`` (on the command line) takes it (0, and whether it
wrote anything on stderr) or refuses it (2, its line), the
turn of its walking direction, the double-support share of its gait cycles (with the
phases it writes, with the feet's events alone, and with the file's EVENT group alone
over the whole cycles it bounds), for a C3D with an EVENT group the largest difference
between the events its feet give and the file's, and the agreement of Zeni et al.'s
detector (``events_check``) with both; with the contact rule's slip shares moved about
their defaults, the same largest difference; ``rotosynth identify``'s defaults on its
motion: the phase models kept, those kept after a refit at a higher threshold, those
written unidentified (issue 22 item 7, :class:`identify.Acceptance`), the largest
re-simulation-to-range ratio and the lowest in-sample R² of q̈ among those kept;
for a C3D with Vicon's ground reaction forces, each foot's stance on the force plates
and the double support the stance shares imply; for the Plug-in Gait C3D files, per
leg the knee flexion peak and RMS against the file's own ``*KneeAngles`` and the
thigh's sagittal range against ``*HipAngles`` less ``*PelvisAngles`` (the biped has no
pelvis), degrees, with the file's own joint centres and with the centres built from
the markers alone (``LabOptions(file_centres=False)``). With ``--run``, ``rotosynth run``
with its defaults on every file that imports: its exit and each swing's clearance.

    .venv/bin/python benchmarks/lab_files.py [--run]
"""

from __future__ import annotations

import argparse
import contextlib
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

# benchmarks/identify.py would shadow the ``identify`` package: import from the repo root
REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from identify import ReducedModelIdentifier  # noqa: E402
from pipeline.core.cycles import events_double_support  # noqa: E402
from pipeline.core.motion import clinical_angles_deg  # noqa: E402
from pipeline.core.phases import LAB_RULE, ContactRule, gait_events, gait_phases  # noqa: E402
from pipeline.exchange.event_check import agreement  # noqa: E402
from pipeline.exchange.importing import MATCH_S, import_markers  # noqa: E402
from pipeline.exchange.lab_motion import LabOptions  # noqa: E402
from pipeline.exchange.labread import read_marker_file  # noqa: E402
from pipeline.formats.motion_io import read_motion  # noqa: E402
from pipeline.formats.tomlio import read_json  # noqa: E402

LAB = Path(__file__).resolve().parents[2] / "shared" / "data" / "lab"


def vicon_comparison(path: Path, out: Path) -> list[str]:
    """Rows ``file | centres | side | knee peak ours / Vicon | knee RMS | thigh range ours /
    Vicon``: with the import's defaults (the file's own joint centres) and with the
    centres built from the markers (``LabOptions(file_centres=False)``)."""
    rows = []
    for options in (LabOptions(), LabOptions(file_centres=False)):
        report = import_markers(path, out / "centres", options=options)
        centres = report["details"]["joint_centres"]
        rows += [
            f"{path.name} | {centres} | {row}"
            for row in _knee_rows(path, read_motion(out / "centres" / "motion.csv"))
        ]
    return rows


def _knee_rows(path: Path, motion) -> list[str]:
    lab = read_marker_file(path)
    ours = clinical_angles_deg(motion)
    rows = []
    for s, p in (("l", "L"), ("r", "R")):
        knee = lab.xyz[:, lab.names.index(f"{p}KneeAngles"), 0]
        thigh = (
            lab.xyz[:, lab.names.index(f"{p}HipAngles"), 0]
            - lab.xyz[:, lab.names.index(f"{p}PelvisAngles"), 0]
        )
        n = min(len(knee), motion.n_frames)
        rms = float(np.sqrt(np.nanmean((ours[f"knee_flexion_{s}"][:n] - knee[:n]) ** 2)))
        rows.append(
            f"{s} | {np.nanmax(ours[f'knee_flexion_{s}']):.1f} / "
            f"{np.nanmax(knee):.1f} | {rms:.1f} | {np.ptp(ours[f'hip_flexion_{s}']):.1f} / "
            f"{np.nanmax(thigh) - np.nanmin(thigh):.1f}"
        )
    return rows


def cli_import(path: Path, out: Path) -> tuple[int, str, dict | None]:
    """``rotosynth import`` on the command line: its exit, what it said (its stderr, or
    frames and events with ``, stderr clean`` when nothing was written there), and its
    report (None unless it exited 0)."""
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.app.cli", "import", str(path), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
        timeout=600,
    )
    err = done.stderr.strip()
    if done.returncode != 0:
        lines = len(err.splitlines())
        return done.returncode, f"({lines} line) " + err.removeprefix("rotosynth import: "), None
    report = read_json(out / "import_report.json", what="import report")
    events = sum(map(len, report["events"].values()))
    said = f"{report['frames']} frames, events {events}, stderr " + (err or "clean")
    return 0, said, report


def _import_figures(report: dict) -> str:
    """``turn | double support | the feet's alone | the file's alone | events vs file |
    Zeni vs ours | Zeni vs file`` of an import report."""
    ds = report["double_support_fraction"]
    ds_feet = report["events_source"].get("double_support_fraction_detected", ds)
    ds_file = report["events_source"].get("double_support_fraction_file")
    diff = report["events_source"].get("max_abs_difference_ms")
    return (
        f"{report['details']['heading']['trial_turn_deg']:.1f} | "
        + " | ".join("-" if x is None else f"{100 * x:.1f} %" for x in (ds, ds_feet, ds_file))
        + " | "
        + ("no events in the file" if diff is None else f"≤ {diff:.0f}")
        + " | "
        + _agreement(report["events_check"]["feet_vs_zeni"])
        + " | "
        + _agreement(report["events_check"]["zeni_vs_file"])
    )


#: The acceptance bound a refusal's reason names (:func:`identify.acceptance.refusal`).
_BOUNDS = {
    "re-simulation diverged": "diverged",
    "re-simulated angle R2": "re-simulated R² < 0",
    "in-sample R2 of the accelerations": "in-sample R² of q̈ < 0",
    "term ": "term past 10× q̈",
    "weak-form R2": "weak-form R² < 0",
}


def _refusals(models) -> str:
    """The unidentified phases by the bound they fail at the ladder's top, each with its
    re-simulated angle's R² there (``div``: diverged)."""
    by: dict[str, list[str]] = {}
    for m in models:
        if m.identified:
            continue
        bound = next(v for k, v in _BOUNDS.items() if m.reason.startswith(k))
        r2 = m.fit.get("resim_r2")
        r2_txt = "div" if m.fit.get("resim_diverged") or r2 is None else f"{r2:.2f}"
        by.setdefault(bound, []).append(
            f"{m.dof} {m.phase}{':' + m.role if m.role else ''} {r2_txt}"
        )
    return "; ".join(f"{len(v)} {k} ({', '.join(v)})" for k, v in by.items())


def identify_row(path: Path, out: Path) -> str:
    """``file | phase models | kept after a refit | unidentified, by the bound they
    fail (each with its re-simulated angle R²) | largest re-simulation / range kept |
    lowest re-simulated angle R² kept | largest pointwise contribution kept | lowest
    in-sample R² of q̈ kept | s``: ``identify`` with its defaults on the imported
    motion."""
    t0 = time.perf_counter()
    est = ReducedModelIdentifier().fit(read_motion(out / "motion.csv"))
    models = [m for ms in est.models_.values() for m in ms]
    kept = [m for m in models if m.identified]
    refit = sum(bool(m.fit["refused"]) for m in kept)
    refused = _refusals(models)
    worst = max(m.fit["resim_to_range"] for m in kept)
    least_sim = min(m.fit.get("resim_r2", np.inf) for m in kept)
    largest = max(m.fit["contribution_pointwise_max"] for m in kept)
    least_r2 = min(m.fit["r2"] for m in kept)
    return (
        f"{path.name} | {len(models)} | {refit} | {len(models) - len(kept)}"
        f"{': ' + refused if refused else ''} | {worst:.2f} | {least_sim:.2f} | "
        f"{largest:.1f} | {least_r2:.2f} | {time.perf_counter() - t0:.0f}"
    )


def gait_row(path: Path, report: dict, out: Path) -> str:
    """``file | strides | stride s | speed m/s | cadence steps/min | double support: the
    phases' | the feet's events' | Zeni's events' | the file's events' | the phases' and
    the file's in 15-25 %``: the strides and
    heel strikes of the events the phases take (the file's where it gives them), the
    hip's mean horizontal speed between the first and the last heel strike; double
    support with the phases written (``double_support_fraction``), and from the events
    alone over their whole cycles (:func:`pipeline.core.cycles.events_double_support`)
    for the feet's events, for Zeni et al.'s (``events_check``) and for the file's."""
    events = report["events"]
    strides = [np.diff(events.get(f"heel_strike_{s}", [])) for s in ("l", "r")]
    strides = np.concatenate(strides)
    strikes = sorted(t for s in ("l", "r") for t in events.get(f"heel_strike_{s}", []))
    motion = read_motion(out / "motion.csv")
    a, b = np.searchsorted(motion.time_s, [strikes[0], strikes[-1]])
    speed = abs(motion.hip_xy_m[b, 0] - motion.hip_xy_m[a, 0]) / (
        motion.time_s[b] - motion.time_s[a]
    )
    cadence = 60 * (len(strikes) - 1) / (strikes[-1] - strikes[0])
    source = report["events_source"]
    feet = events_double_support(source.get("detected_events", events))
    zeni = events_double_support(report["events_check"]["events"])
    shares = (
        report["double_support_fraction"],
        feet,
        zeni,
        source.get("double_support_fraction_file"),
    )
    held = [x for x in (shares[0], shares[3]) if x is not None]
    return (
        f"{path.name} | {len(strides)} | {np.mean(strides):.2f} | {speed:.2f} | "
        f"{cadence:.0f} | "
        + " | ".join("-" if x is None else f"{100 * x:.1f} %" for x in shares)
        + f" | {'yes' if all(0.15 <= x <= 0.25 for x in held) else 'no'}"
    )


def force_row(path: Path, report: dict) -> str | None:
    """``file | each foot's force-plate stance, s | both feet loaded, s | each foot's
    stride, s | stance shares | double support they imply``: a C3D's own ground
    reaction forces (``LGroundReactionForce`` / ``RGroundReactionForce``, Vicon's model
    outputs; loaded where non-zero) against the strides of the events the phases take
    (None for a file without them). The stance shares ``s_l``, ``s_r`` of a steady walk
    give its double support, ``s_l + s_r - 1`` of the cycle, independent of any marker
    rule."""
    lab = read_marker_file(path)
    if "LGroundReactionForce" not in lab.names:
        return None
    stance, both = {}, None
    for s, p in (("l", "L"), ("r", "R")):
        force = lab.xyz[:, lab.names.index(f"{p}GroundReactionForce")]
        loaded = np.isfinite(force).all(1) & (np.linalg.norm(force, axis=1) > 0)
        both = loaded if both is None else both & loaded
        edges = np.flatnonzero(np.diff(np.r_[0, loaded.astype(int), 0]))
        # the longest loaded span: one whole stance on a plate
        stance[s] = max((b - a) / lab.rate_hz for a, b in zip(edges[::2], edges[1::2], strict=True))
    events = report["events"]
    stride = {s: float(np.mean(np.diff(events[f"heel_strike_{s}"]))) for s in ("l", "r")}
    share = {s: stance[s] / stride[s] for s in stance}
    return (
        f"{path.name} | {stance['l']:.2f} / {stance['r']:.2f} | {both.sum() / lab.rate_hz:.2f} | "
        f"{stride['l']:.2f} / {stride['r']:.2f} | {100 * share['l']:.1f} / "
        f"{100 * share['r']:.1f} % | {100 * (share['l'] + share['r'] - 1):.1f} %"
    )


def share_sweep(path: Path, report: dict, out: Path) -> list[str]:
    """Rows ``file | heel share | toe share | largest difference from the file's events,
    ms | unmatched``: the feet's events with :data:`pipeline.core.phases.LAB_RULE`'s slip
    shares moved about their defaults (how much the figure hangs on the choice), and with
    the tracker's fixed 0.8 m/s (``ContactRule()``)."""
    given: dict[str, list[float]] = {}
    for row in report["events_source"].get("per_event", []):
        given.setdefault(row["event"], []).append(row["file_s"])
    motion = read_motion(out / "motion.csv")
    points, t = motion.points(), motion.time_s
    rules = {"0.8 m/s | 0.8 m/s": ContactRule()}  # the tracker's fixed limit
    for heel in (0.10, 0.15, 0.20):
        for toe in (0.40, 0.45, 0.50):
            rule = replace(LAB_RULE, heel_slip_share=heel, toe_slip_share=toe)
            rules[f"{heel:.2f} | {toe:.2f}"] = rule
    rows = []
    for label, rule in rules.items():
        contact, _ = gait_phases(points, t, rule=rule)
        figures = agreement(gait_events(t, contact), given, within_s=MATCH_S)
        rows.append(f"{path.name} | {label} | {figures['max_abs_ms']:.0f} | {figures['unmatched']}")
    return rows


def _agreement(figures: dict | None) -> str:
    """``median / max`` ms of an ``events_check`` agreement, and the events left
    unmatched."""
    if figures is None:
        return "-"
    if figures["matched"] == 0:
        return f"none matched ({figures['unmatched']})"
    text = f"{figures['median_abs_ms']:.0f} / {figures['max_abs_ms']:.0f}"
    return text + (f", {figures['unmatched']} unmatched" if figures["unmatched"] else "")


def run_row(path: Path, out: Path) -> str:
    """``file | exit | swings reaching 2 cm / all | least complete-swing clearance |
    stderr | s``: stderr's lines, how many are Python warnings (``...Warning:``), and its
    first line."""
    t0 = time.perf_counter()
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline.app.cli",
            "run",
            str(path),
            "-o",
            str(out),
            "--no-compare",
        ],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        return (
            f"{path.name} | {done.returncode} | {done.stderr.strip()[:100]} | | | | {seconds:.0f}"
        )
    err = done.stderr.strip().splitlines()
    python_warnings = sum(bool(re.search(r"\w+Warning: ", line)) for line in err)
    said = f"{len(err)} line(s), {python_warnings} Python warning(s)" + (
        f": {err[0][:160]}" if err else ""
    )
    report = read_json(out / "edited_report.json", what="edit report")
    steps = report["steps"]
    edited = [s for s in steps if s["edited"]]
    reached = sum(s["clearance_reached"] for s in edited)
    inside = [s["min_clearance_inside_m"]["after"] for s in steps if s["min_clearance_inside_m"]]
    least = f"{1000 * min(inside):.1f} mm" if inside else "-"
    # every swing short of the clearance is named in the report with the bounds it
    # would need, and once on stderr
    short = [s for s in edited if not s["clearance_reached"]]
    named = sum(bool(s["bounds_needed"] and s["bounds_needed"].get("per_dof")) for s in short)
    warned = ("yes" if "warning: the " in done.stderr else "NO") if short else "-"
    return (
        f"{path.name} | 0 | {reached} / {len(edited)} edited ({len(steps)} swings) | {least} "
        f"| {len(report['not_reached'])} of {len(short)} short (bounds named: {named}; "
        f"stderr line: {warned}) | {said} | {seconds:.0f}"
    )


RUN_HEADER = (
    "file | run exit | swings reaching 2 cm | least clearance inside SS | short swings "
    "reported | stderr | s\n--- | --- | --- | --- | --- | --- | ---"
)


def run_table() -> int:
    """``rotosynth run`` with its defaults on every lab file, its table alone (a file
    that ``run`` refuses gets its exit and its line)."""
    print(RUN_HEADER)
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted(
            p for p in LAB.iterdir() if p.suffix.lower() in (".c3d", ".trc", ".bvh")
        ):
            print(run_row(path, Path(tmp) / (path.stem + "_run")), flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="also rotosynth run on each file")
    parser.add_argument(
        "--run-only", action="store_true", help="only rotosynth run on each file (its table)"
    )
    args = parser.parse_args()
    if not LAB.is_dir():
        print("../shared/data/lab not present", file=sys.stderr)
        return 2
    if args.run_only:
        return run_table()
    comparisons, runs, sweep, identified, gaits, forces = [], [], [], [], [], []
    print(
        "file | exit | what import said | turn, deg | double support | the feet's alone | "
        "the file's alone | events vs file, ms | Zeni vs ours, ms | Zeni vs file, ms"
    )
    print("--- | --- | --- | --- | --- | --- | --- | --- | --- | ---")
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted(
            p for p in LAB.iterdir() if p.suffix.lower() in (".c3d", ".trc", ".bvh")
        ):
            out = Path(tmp) / path.stem
            code, said, report = cli_import(path, out)
            extra = "| | | | | |" if report is None else _import_figures(report)
            print(f"{path.name} | {code} | {said[:150]} | {extra}")
            if code == 0:
                gaits.append(gait_row(path, report, out))
                identified.append(identify_row(path, out))
            if code == 0 and args.run:
                runs.append(run_row(path, Path(tmp) / (path.stem + "_run")))
            if code == 0 and report["events_source"].get("per_event"):
                sweep += share_sweep(path, report, out)
            if code == 0 and path.suffix.lower() == ".c3d":
                forces.append(force_row(path, report))
                with contextlib.suppress(ValueError):
                    comparisons += vicon_comparison(path, out)
    print()
    print(
        "file | strides | stride, s | speed, m/s | cadence, steps/min | double support: "
        "phases | the feet's events, whole cycles | Zeni's events, whole cycles | "
        "the file's events, whole cycles | phases and file in 15-25 %"
    )
    print("--- | --- | --- | --- | --- | --- | --- | --- | --- | ---")
    print("\n".join(gaits))
    print()
    print(
        "file | force-plate stance l / r, s | both feet loaded, s | stride l / r, s | "
        "stance share l / r | double support they imply"
    )
    print("--- | --- | --- | --- | --- | ---")
    print("\n".join(row for row in forces if row))
    print()
    print("file | heel slip share | toe slip share | feet vs file events, ms | unmatched")
    print("--- | --- | --- | --- | ---")
    print("\n".join(sweep))
    print()
    print(
        "file | phase models | kept after a refit | unidentified: the bound failed (their "
        "re-simulated angle R²) | largest resim / range kept | lowest resim angle R² kept | "
        "largest pointwise contribution kept | lowest in-sample R² of q̈ kept | s"
    )
    print("--- | --- | --- | --- | --- | --- | --- | --- | ---")
    print("\n".join(identified))
    print()
    print(
        "file | joint centres | leg | knee flexion peak, ours / Vicon | knee RMS | "
        "thigh range, ours / Vicon"
    )
    print("--- | --- | --- | --- | --- | ---")
    print("\n".join(comparisons))
    if args.run:
        print()
        print(RUN_HEADER)
        print("\n".join(runs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
