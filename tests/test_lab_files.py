"""Real gait-lab files of ``../shared/data/lab/`` (skipped when absent): the Vicon
Plug-in Gait trials against the file's own model outputs."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.exchange.importing import import_markers
from pipeline.exchange.labread import read_marker_file
from pipeline.motion import clinical_angles_deg
from pipeline.motion_io import read_motion

from .conftest import REPO

LAB = REPO.parent / "shared" / "data" / "lab"


@pytest.mark.parametrize("name", ["pig_walk_HC055A09.c3d", "pig_lower_walk.c3d"])
def test_plugin_gait_against_vicon(name, tmp_path):
    path = LAB / name
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    report = import_markers(path, tmp_path)
    details = report["details"]
    assert details["marker_set"].startswith("Plug-in Gait")
    lower = name == "pig_lower_walk.c3d"
    assert ("upright" in details["trunk"]) == lower
    lab = read_marker_file(path)
    motion = read_motion(tmp_path / "motion.csv")
    ours = clinical_angles_deg(motion)
    for s, p in (("l", "L"), ("r", "R")):
        knee = lab.xyz[:, lab.names.index(f"{p}KneeAngles"), 0]
        thigh = (
            lab.xyz[:, lab.names.index(f"{p}HipAngles"), 0]
            - lab.xyz[:, lab.names.index(f"{p}PelvisAngles"), 0]
        )
        # measured: knee peaks within 1.4 deg, thigh ranges within 1.9 deg (README)
        assert np.nanmax(ours[f"knee_flexion_{s}"]) == pytest.approx(np.nanmax(knee), abs=1.5)
        assert np.ptp(ours[f"hip_flexion_{s}"]) == pytest.approx(
            np.ptp(thigh[np.isfinite(thigh)]), abs=2.0
        )
    if lower:
        np.testing.assert_allclose(motion.angle("trunk"), np.pi / 2, atol=1e-9)
