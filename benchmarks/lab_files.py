"""Real gait-lab files (``../shared/data/lab/``) through ``rotosynth import``.

Per file: whether ``rotosynth import`` takes it (0) or refuses it (2, its line); for the Plug-in Gait C3D
files, per leg the knee flexion peak and RMS against the file's own ``*KneeAngles``
and the thigh's sagittal range against ``*HipAngles`` less ``*PelvisAngles`` (the
biped has no pelvis), degrees.

    .venv/bin/python benchmarks/lab_files.py
"""

from __future__ import annotations

import contextlib
import sys
import tempfile
from pathlib import Path

import numpy as np

from pipeline.errors import BadInput
from pipeline.exchange.importing import import_markers
from pipeline.exchange.labread import read_marker_file
from pipeline.motion import clinical_angles_deg
from pipeline.motion_io import read_motion

LAB = Path(__file__).resolve().parents[2] / "shared" / "data" / "lab"


def vicon_comparison(path: Path, out: Path) -> list[str]:
    """Rows ``file | side | knee peak ours / Vicon | knee RMS | thigh range ours / Vicon``."""
    lab = read_marker_file(path)
    motion = read_motion(out / "motion.csv")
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
            f"{path.name} | {s} | {np.nanmax(ours[f'knee_flexion_{s}']):.1f} / "
            f"{np.nanmax(knee):.1f} | {rms:.1f} | {np.ptp(ours[f'hip_flexion_{s}']):.1f} / "
            f"{np.nanmax(thigh) - np.nanmin(thigh):.1f}"
        )
    return rows


def main() -> int:
    if not LAB.is_dir():
        print("../shared/data/lab not present", file=sys.stderr)
        return 2
    comparisons = []
    print("file | exit | what import said")
    print("--- | --- | ---")
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted(
            p for p in LAB.iterdir() if p.suffix.lower() in (".c3d", ".trc", ".bvh")
        ):
            out = Path(tmp) / path.stem
            try:
                report = import_markers(path, out)
                code, said = (
                    0,
                    f"{report['frames']} frames, events {sum(map(len, report['events'].values()))}",
                )
            except BadInput as exc:
                code, said = 2, str(exc)
            print(f"{path.name} | {code} | {said[:140]}")
            if code == 0 and path.suffix.lower() == ".c3d":
                with contextlib.suppress(ValueError):
                    comparisons += vicon_comparison(path, out)
    print()
    print("file | leg | knee flexion peak, ours / Vicon | knee RMS | thigh range, ours / Vicon")
    print("--- | --- | --- | --- | ---")
    print("\n".join(comparisons))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
