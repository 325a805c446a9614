"""Identification refuses what it cannot stand behind (issue 22): a phase model that
fails :class:`identify.Acceptance` after the threshold ladder is written unidentified,
and the readers of ``model.json`` skip it."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from identify import ReducedModelIdentifier, read_control, refused_phases, write_model
from pipeline.core.skeleton import SEGMENTS
from pipeline.formats.motion_io import read_motion
from synth.model import model_from_json
from synth.stairs import identified_swing_terms

from .conftest import SAMPLES, standing_motion

FPS, N = 60, 480


def _bang_bang_trunk(seed: int = 3):
    """Trunk ``q̈ = -4 (q - π/2) - 1.5 q̇ + u`` with a known bang-bang ``u`` for the first
    half (phase SS); in the second half (phase DS) ``q̈`` is white noise of 400 rad/s²
    (fixed seed), which no model of ``q, q̇`` explains."""
    switches = [0, 40, 75, 120, 160, 200, N // 2]
    levels = [6.0, -6.0, 5.0, -5.0, 6.0, -6.0]
    u = np.zeros(N)
    for (a, b), lev in zip(itertools.pairwise(switches), levels, strict=True):
        u[a:b] = lev
    rng = np.random.default_rng(seed)
    noise = np.zeros(N)
    noise[N // 2 :] = 400.0 * rng.standard_normal(N - N // 2)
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


def test_a_phase_of_noise_is_unidentified_and_the_other_is_kept(noisy_fit):
    by_phase = {m.phase: m for m in noisy_fit.models_["trunk"]}
    assert by_phase["SS"].identified, by_phase["SS"].reason
    noisy = by_phase["DS"]
    assert not noisy.identified
    assert noisy.reason and "threshold" in noisy.reason
    # the ladder was climbed to its top before giving up
    assert noisy.fit["refused"][-1][0] == max(noisy_fit.thresholds)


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
    assert identified_swing_terms(doc) == {"shank_r": [("cos(shank_r)", 16.0)]}
    with pytest.raises(ValueError, match="identified SS"):
        identified_swing_terms({"dofs": {"thigh_r": {"phases": [bad]}}})
