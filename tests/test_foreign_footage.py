"""Tracking on footage from a camera the project did not write (``../shared/footage/``).

Each film is tracked with the defaults and scored by the footage's own scorer against
its truth. The bounds are the issue's aims where they are met and the measured figure
where they are not (README, "Tracking on foreign footage"); skipped without
``../shared/footage``.
"""

from __future__ import annotations

import importlib.util
import json

import pytest

from pipeline.app.cli import main

from .conftest import REPO

FOOTAGE = REPO.parent / "shared" / "footage"

AIMS = {
    "visible_reported_fraction": 0.97,
    "marker_rms_px": 0.5,
    "marker_p99_px": 1.5,
    "swap_frames": 0,
    "filled_rms_px": 3.0,
    "angle_rms_deg_max": 1.0,
    "event_err_max_frames": 2.0,
}
# where an aim is not met yet: the measured figure as the README and RESULTS print it
# (the bound is the printed value plus half its last digit)
MEASURED = {
    "foreign_walk": {"marker_p99_px": 1.585},
    "foreign_treadmill_clutter": {},
    "foreign_lens_depth": {
        "marker_rms_px": 0.5105,
        "marker_p99_px": 1.625,
        "angle_rms_deg_max": 4.575,  # the far thigh's parallax (without --camera-distance-m)
        "event_err_max_frames": 3.0,
    },
    "foreign_rtl30": {
        "visible_reported_fraction": 0.9165,
        "marker_rms_px": 1.4095,
        "marker_p99_px": 6.925,
        "swap_frames": 4,
        "filled_rms_px": 8.205,
        "angle_rms_deg_max": 3.685,
    },
}


def test_far_leg_parallax_correction(tmp_path):
    """The depth film with the far leg brought into the near plane: every angle within
    the aim. D = 5.1 m comes from the film itself: its far leg measures 0.966 of the
    near one uncorrected (``track_report.json``, ``far_leg``), with S = 0.18 m,
    D = S r / (1 - r)."""
    video = FOOTAGE / "foreign_lens_depth.mp4"
    if not video.is_file():
        pytest.skip("../shared/footage not present")
    out = tmp_path / "depth"
    args = ["track", str(video), "-o", str(out), "--height-m", "1.75", "--no-overlay"]
    assert main([*args, "--camera-distance-m", "5.1", "--leg-separation-m", "0.18"]) == 0
    figures = _scorer()(out, str(video) + ".truth.json")
    assert figures["angle_rms_deg_max"] <= AIMS["angle_rms_deg_max"]  # measured 0.61
    assert figures["angle_rms_deg"]["thigh_l"] <= 0.65  # measured 0.61 (4.57 without)
    assert round(figures["event_err_max_frames"], 6) <= AIMS["event_err_max_frames"]
    report = json.loads((out / "track_report.json").read_text())
    assert report["far_leg"]["side"] == "l"
    assert report["far_leg"]["length_ratio"] == pytest.approx(1.0, abs=0.01)
    assert main([*args, "--camera-distance-m", "5.1"]) == 2  # both or neither


def _scorer():
    spec = importlib.util.spec_from_file_location("score_track", FOOTAGE / "score_track.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.score


@pytest.mark.parametrize("clip", sorted(MEASURED))
def test_foreign_film_against_truth(clip, tmp_path, capsys):
    video = FOOTAGE / f"{clip}.mp4"
    if not video.is_file():
        pytest.skip("../shared/footage not present")
    out = tmp_path / clip
    assert main(["track", str(video), "-o", str(out), "--height-m", "1.75", "--no-overlay"]) == 0
    warning = capsys.readouterr().err
    figures = _scorer()(out, str(video) + ".truth.json")
    bounds = {**AIMS, **MEASURED[clip]}
    assert figures["visible_reported_fraction"] >= bounds["visible_reported_fraction"]
    for key in AIMS:
        if key != "visible_reported_fraction":
            assert round(figures[key], 6) <= bounds[key], (key, figures[key])
    truth = json.loads((FOOTAGE / f"{clip}.mp4.truth.json").read_text())
    report = json.loads((out / "track_report.json").read_text())
    mirrored = report["direction"].startswith("right-to-left")
    assert mirrored == (truth["direction"] == "rtl")
    # the tracker says so when its labels are unsure; it is quiet when they are sure
    assert bool(warning.strip()) == bool(report["quality"]["warning"])
    if clip == "foreign_rtl30":
        assert "ambiguous" in report["quality"]["warning"]
    else:
        assert report["quality"]["ambiguous_fraction"] <= 0.05


# the foreign films as other cameras would give them (benchmarks/track_foreign_variants.py):
# bounds at the aims where met, else at the figure RESULTS prints plus half its last digit
FORMS = {
    ("foreign_walk", "dark"): {"marker_p99_px": 1.575, "filled_rms_px": 3.025},
    ("foreign_treadmill_clutter", "half"): {  # 5-px discs, a hip bobbing 1.7 px
        "marker_rms_px": 1.0605,
        "marker_p99_px": 4.075,
        "swap_frames": 1,
        "angle_rms_deg_max": 4.575,  # the floor's tilt from this small figure's toes
        "event_err_max_frames": 6.0,
    },
}


@pytest.mark.parametrize(("film", "form"), sorted(FORMS))
def test_foreign_film_in_another_form(film, form, tmp_path):
    video = FOOTAGE / f"{film}.mp4"
    if not video.is_file():
        pytest.skip("../shared/footage not present")
    path = REPO / "benchmarks" / "track_foreign_variants.py"
    spec = importlib.util.spec_from_file_location("track_foreign_variants", path)
    forms = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(forms)
    clip = forms.film_form(video, form, tmp_path)
    out = tmp_path / "out"
    assert main(["track", str(clip), "-o", str(out), "--height-m", "1.75", "--no-overlay"]) == 0
    figures = _scorer()(out, f"{clip}.truth.json")
    bounds = {**AIMS, **FORMS[(film, form)]}
    assert figures["visible_reported_fraction"] >= bounds["visible_reported_fraction"]
    for key in AIMS:
        if key != "visible_reported_fraction":
            assert round(figures[key], 6) <= bounds[key], (key, figures[key])
