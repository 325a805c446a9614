"""Identification refuses what it cannot stand behind (issue 22): a phase model that
fails :class:`identify.Acceptance` after the threshold ladder is written unidentified,
and the readers of ``model.json`` skip it."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from identify import (
    Acceptance,
    ReducedModelIdentifier,
    read_control,
    refused_phases,
    write_model,
)
from identify.acceptance import refusal
from pipeline.core.skeleton import SEGMENTS
from pipeline.exchange.importing import import_markers
from pipeline.formats.model_io import parse_model, read_model
from pipeline.formats.motion_io import read_motion
from synth.control.gait_models import phase_dynamics
from synth.control.model import model_from_json
from synth.stairs.climb import identified_swing_terms

from .conftest import REPO, SAMPLES, standing_motion

LAB = REPO.parent / "shared" / "data" / "lab"

FPS, N = 60, 480


def _bang_bang_trunk(seed: int = 3, *, noise_rad_s2: float = 400.0):
    """Trunk ``q̈ = -4 (q - π/2) - 1.5 q̇ + u`` with a known bang-bang ``u`` for the first
    half (phase SS); in the second half (phase DS, ``u = 0``) ``q̈`` has white noise of
    ``noise_rad_s2`` added (fixed seed), which no model of ``q, q̇`` explains."""
    switches = [0, 40, 75, 120, 160, 200, N // 2]
    levels = [6.0, -6.0, 5.0, -5.0, 6.0, -6.0]
    u = np.zeros(N)
    for (a, b), lev in zip(itertools.pairwise(switches), levels, strict=True):
        u[a:b] = lev
    rng = np.random.default_rng(seed)
    noise = np.zeros(N)
    noise[N // 2 :] = noise_rad_s2 * rng.standard_normal(N - N // 2)
    sub, dt = 20, 1 / FPS / 20
    q, v = np.pi / 2, 0.0
    qs = np.zeros(N)
    for k in range(N):
        qs[k] = q
        for _ in range(sub):
            acc = -4.0 * (q - np.pi / 2) - 1.5 * v + u[k] + noise[k]
            q, v = q + dt * v + 0.5 * dt**2 * acc, v + dt * acc
    base = standing_motion(N, fps=FPS)
    angles = base.angles_rad.copy()
    angles[:, SEGMENTS.index("trunk")] = qs
    phase = np.where(np.arange(N) < N // 2, "SS", "DS")
    motion = base.with_(angles_rad=angles, contact=np.tile([1, 0], (N, 1)), phase=phase)
    return motion, u


@pytest.fixture(scope="module")
def noisy_fit():
    motion, u = _bang_bang_trunk()
    est = ReducedModelIdentifier(dofs=("trunk",), phases="gait").fit(motion, {"trunk": u})
    return est


def test_the_known_swing_model_is_not_refused():
    motion = read_motion(SAMPLES / "swing_known_motion.csv")
    control = read_control(SAMPLES / "swing_known_control.csv", motion.time_s)
    est = ReducedModelIdentifier(dofs=("thigh_r", "shank_r")).fit(motion, control)
    for models in est.models_.values():
        for model in models:
            assert model.identified and model.reason is None
            assert model.fit["refused"] == []
            assert model.fit["resim_to_range"] < 0.1  # measured: below 0.02
            assert model.fit["resim_r2"] > 0.99  # measured: 0.9992, 0.99999


def test_a_phase_of_noise_is_unidentified_and_the_other_is_kept(noisy_fit):
    by_phase = {m.phase: m for m in noisy_fit.models_["trunk"]}
    assert by_phase["SS"].identified, by_phase["SS"].reason
    noisy = by_phase["DS"]
    assert not noisy.identified
    assert noisy.reason and "threshold" in noisy.reason
    # the ladder was climbed to its top before giving up
    assert noisy.fit["refused"][-1][0] == max(noisy_fit.thresholds)


def test_the_same_phase_without_the_noise_is_identified():
    """The control of the test above: the same trunk, the noise left out, gives the DS
    phase a model (its free decay, ``u = 0``) close to the truth, so the refusal is the
    noise's and not the phase's."""
    motion, u = _bang_bang_trunk(noise_rad_s2=0.0)
    est = ReducedModelIdentifier(dofs=("trunk",), phases="gait").fit(motion, {"trunk": u})
    ds = {m.phase: m for m in est.models_["trunk"]}["DS"]
    assert ds.identified and ds.fit["refused"] == []
    assert ds.fit["resim_to_range"] < 0.05  # measured: 0.002
    coef = dict(zip(ds.terms, ds.coef, strict=True))
    assert coef["trunk_dot"] == pytest.approx(-1.5, rel=0.05)  # measured: -1.525


PASSING_FIT = {
    "movements": [[0.0, 0.5, 0.01]],
    "resim_diverged": 0,
    "resim_rms_rad": 0.01,
    "range_rad": 0.2,
    "spread_rad": 0.06,
    "resim_to_range": 0.05,
    "resim_r2": 0.97,
    "contribution_max": 2.0,
    "contribution_term": "cos(trunk)",
    "contribution_pointwise_max": 3.0,
    "contribution_pointwise_term": "cos(trunk)",
    "r2_weak": 0.9,
    "r2": 0.8,
}


@pytest.mark.parametrize(
    ("change", "said"),
    [
        ({"resim_diverged": 1, "resim_to_range": float("inf")}, "diverged in 1 of 1"),
        ({"resim_rms_rad": 0.0603, "resim_r2": -0.01}, "re-simulated angle R2 -0.01 < 0"),
        ({"resim_r2": float("-inf")}, "re-simulated angle R2 -inf"),
        ({"contribution_max": 10.5}, "exploded coefficients"),
        ({"contribution_pointwise_max": 10.5}, "frame by frame (bound 10x)"),
        ({"r2_weak": -0.01}, "weak-form R2 -0.01 < 0"),
        ({"r2_weak": float("nan")}, "weak-form R2 nan"),
        ({"r2": -0.01}, "in-sample R2 of the accelerations -0.01 < 0"),
        ({"r2": float("nan")}, "in-sample R2 of the accelerations nan"),
    ],
)
def test_each_bound_refuses_a_fit_just_past_it(change, said):
    acceptance = Acceptance()
    assert refusal(PASSING_FIT, acceptance) is None
    assert said in refusal({**PASSING_FIT, **change}, acceptance)


def test_a_real_lab_trial_keeps_only_models_within_the_bounds(tmp_path):
    """The OpenSim Moco marker walk (``../shared/data/lab``, skipped when absent), its
    left thigh, right shank and right thigh identified with the defaults: every phase
    written as identified meets :class:`identify.Acceptance`; those the fit cannot stand
    behind, at the ladder's top, are written unidentified (measured: the left thigh's
    swing in L re-simulates 2.55° RMS against a spread of 0.88°, the right shank's
    swing in L diverges, the right thigh's swing in SS 7.90° against 5.97°, a 20°
    range, and its swing in L 0.91° against 0.53°; the right shank in L stance and in TO
    swing explain their accelerations worse than their mean, in-sample R² -0.08 and
    -7.58, although they re-simulate their angles with R² 0.99 and 0.92), and model (3)
    takes Winter's defaults there and the models elsewhere. The right thigh's SS swing
    is the re-simulation bound's case: its error is 0.40 of its range, which the earlier
    bound (1x the range) kept."""
    path = LAB / "opensim_moco_markers_walk.trc"
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    import_markers(path, tmp_path)
    motion = read_motion(tmp_path / "motion.csv")
    est = ReducedModelIdentifier(dofs=("thigh_l", "shank_r", "thigh_r")).fit(motion)
    bounds, refused = est.acceptance, {}
    for dof, models in est.models_.items():
        for m in models:
            if not m.identified:
                refused[dof, m.phase, m.role] = m
                continue
            assert m.fit["resim_diverged"] == 0
            assert m.fit["resim_r2"] >= bounds.min_resim_r2
            assert m.fit["contribution_max"] <= bounds.max_contribution
            assert m.fit["contribution_pointwise_max"] <= bounds.max_contribution
            assert m.fit["r2_weak"] >= bounds.min_r2_weak
            assert m.fit["r2"] >= bounds.min_r2_pointwise
    assert set(refused) == {
        ("thigh_l", "L", "swing"),
        ("shank_r", "L", "swing"),
        ("shank_r", "L", "stance"),
        ("shank_r", "TO", "swing"),
        ("thigh_r", "SS", "swing"),
        ("thigh_r", "L", "swing"),
    }
    for key in (("shank_r", "L", "stance"), ("shank_r", "TO", "swing")):
        assert "in-sample R2 of the accelerations" in refused[key].reason
        assert refused[key].fit["resim_r2"] > 0.9  # the bound's cost: measured 0.99, 0.92
    assert "re-simulated angle R2" in refused["thigh_l", "L", "swing"].reason
    assert "diverged" in refused["shank_r", "L", "swing"].reason
    swing = refused["thigh_r", "SS", "swing"]
    assert "re-simulated angle R2" in swing.reason
    assert swing.fit["resim_r2"] < 0 and swing.fit["resim_to_range"] < 0.5  # -0.75, 0.40
    write_model(est, tmp_path / "model.json", source={}, plots=False)
    doc = read_model(tmp_path / "model.json")
    for swing, dof in (("l", "thigh_l"), ("r", "shank_r")):
        dyn = phase_dynamics(doc, motion.skeleton, phase="L", swing=swing)
        assert dyn[dof].source == "default" and "refused" in dyn[dof].reason
    other = phase_dynamics(doc, motion.skeleton, phase="L", swing="r")
    assert other["thigh_l"].source == "identified"  # its stance model in L is kept


def test_terms_that_swing_past_the_measured_acceleration_are_refitted(tmp_path):
    """The Moco walk's left shank in L (stance): at the threshold the other phases keep
    (0.08) its model is ``-864 cos(shank_l) - 807 cos(thigh_l) - 3.8 cos(shank_l -
    thigh_l) thigh_l_ddot``, whose first term alone swings 17× the measured ``q̈``
    frame by frame (3.2× on the weak rows, pointwise R² -34.5); it is refused and the
    phase refitted sparser. Its model of the next threshold (0.16) is within that bound
    and re-simulates its angle with R² 0.97, but explains the accelerations it is fitted
    to worse than their mean (in-sample R² -2.81), so the phase is written
    unidentified."""
    path = LAB / "opensim_moco_markers_walk.trc"
    if not path.is_file():
        pytest.skip("../shared/data/lab not present")
    import_markers(path, tmp_path)
    est = ReducedModelIdentifier(dofs=("shank_l",)).fit(read_motion(tmp_path / "motion.csv"))
    stance = {(m.phase, m.role): m for m in est.models_["shank_l"]}["L", "stance"]
    assert not stance.identified
    (first, why), (second, then), *_ = stance.fit["refused"]
    assert "frame by frame" in why and "contributes" in why and first < second
    assert then.startswith("in-sample R2 of the accelerations -2.81 < 0")
    assert stance.fit["contribution_pointwise_max"] <= est.acceptance.max_contribution
    assert stance.fit["resim_r2"] > 0.9  # measured: 0.97


def test_model_json_marks_the_refused_phase_and_readers_skip_it(noisy_fit, tmp_path):
    out = tmp_path / "model.json"
    doc = write_model(noisy_fit, out, source={}, plots=False)
    entries = {p["phase"]: p for p in json.loads(out.read_text())["dofs"]["trunk"]["phases"]}
    assert entries["SS"]["identified"] is True
    assert entries["DS"]["identified"] is False and entries["DS"]["rhs"] == []
    assert entries["DS"]["reason"] and entries["DS"]["refused_rhs"]
    assert [(d, w) for d, w, _ in refused_phases(doc)] == [("trunk", "DS")]
    # the first identified phase is taken; the refused one gives the default
    ss = model_from_json(out)
    assert ss.f_terms[0] == tuple((t, -c) for t, c in entries["SS"]["rhs"][:-1])
    with pytest.warns(UserWarning, match="default"):
        ds = model_from_json(out, phase="DS")
    assert ds.f_terms == ((),) and ds.gains[0] == 1.0


def test_identified_swing_terms_skip_a_refused_ss_phase():
    ok = {"phase": "SS", "role": "swing", "rhs": [["cos(shank_r)", -16.0], ["u_shank_r", 1]]}
    bad = {"phase": "SS", "role": "swing", "identified": False, "rhs": [], "reason": "x"}
    doc = {"dofs": {"shank_r": {"phases": [ok]}, "thigh_r": {"phases": [bad]}}}
    assert identified_swing_terms(parse_model(doc)) == {"shank_r": [("cos(shank_r)", 16.0)]}
    with pytest.raises(ValueError, match="identified SS"):
        identified_swing_terms(parse_model({"dofs": {"thigh_r": {"phases": [bad]}}}))
