"""Identification accuracy on filmed and tracked clips (the issue's figures, printed).

1. swing_known.mp4 tracked, with its known control: selected terms vs the true model,
   coefficient errors, re-simulation RMS per primitive movement.
2. The same true motion filmed again by the virtual camera at 3 other seeds and noise
   levels (one right-to-left), tracked and identified: the same support?
3. walk_clean.mp4 tracked, control unknown (piecewise-constant levels): per DOF and
   phase R², held-out R², re-simulation RMS, and the sign of the own gravity term
   ``cos(q)`` of the stance-phase trunk and the swing-phase thighs (physically < 0:
   a segment's weight pulls it down about its proximal joint); the same signs on
   walk_clean's true motion, on tracked walk_scuff and on three re-films of walk_clean
   (how robust they are).

    .venv/bin/python benchmarks/identify_accuracy.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

from identify import ReducedModelIdentifier, read_control  # noqa: E402
from identify.library import apparent_gravity_term  # noqa: E402
from pipeline.film.filming import FilmOptions, film_motion  # noqa: E402
from pipeline.film.samples import SWING_MODEL  # noqa: E402
from pipeline.formats.motion_io import read_motion  # noqa: E402
from pipeline.track import track_video  # noqa: E402

SAMPLES = REPO / "sample_videos"
DOFS = ("thigh_r", "shank_r")
GRAVITY_MODELS = (("trunk", "SS", None), ("thigh_l", "SS", "swing"), ("thigh_r", "SS", "swing"))
TRUE = {d: {t: c for t, c in rhs if not t.startswith("u_")} for d, rhs in SWING_MODEL.items()}


def track(video: Path, out: Path):
    track_video(video, out, height_m=1.8, overlay=False)
    return read_motion(out / "motion.csv")


def swing_report(label: str, motion, control: dict) -> bool:
    n = len(motion.time_s)  # a re-filmed clip may end a frame earlier
    control = {k: u[:n] for k, u in control.items()}
    est = ReducedModelIdentifier(dofs=DOFS).fit(motion, control)
    exact = True
    for dof in DOFS:
        (m,) = est.models_[dof]
        same = set(m.terms) == set(TRUE[dof])
        exact &= same
        errs = [
            f"{t} {c:+.4g} ({100 * (c / TRUE[dof][t] - 1):+.1f} %)"
            if t in TRUE[dof]
            else f"{t} {c:+.4g} (spurious)"
            for t, c in zip(m.terms, m.coef, strict=True)
        ]
        worst = np.degrees(max(x[2] for x in m.fit["movements"]))
        print(
            f"  {label:28s} {dof}: support {'exact' if same else 'DIFFERENT'}; {', '.join(errs)}; "
            f"gain {m.control['gain']:.4f}; re-sim RMS {np.degrees(m.fit['resim_rms_rad']):.2f} deg, "
            f"worst movement {worst:.2f} deg ({len(m.fit['movements'])} movements)"
        )
    return exact


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print("swing_known: true motion, noiseless")
        truth = read_motion(SAMPLES / "swing_known_motion.csv")
        control = read_control(SAMPLES / "swing_known_control.csv", truth.time_s)
        swing_report("true motion", truth, control)
        print("swing_known.mp4 tracked")
        tracked = track(SAMPLES / "swing_known.mp4", tmp / "sk")
        swing_report("swing_known.mp4 (seed 3)", tracked, control)
        print("the same motion filmed at other seeds / noise levels, tracked")
        same = 0
        for seed, noise, direction in ((11, 2.0, "ltr"), (12, 4.0, "ltr"), (13, 3.0, "rtl")):
            video = tmp / f"swing_{seed}.mp4"
            options = FilmOptions(seed=seed, noise_dn=noise, direction=direction)
            film_motion(truth, video, options=options)
            label = f"seed {seed}, noise {noise:g}, {direction}"
            same += swing_report(label, track(video, tmp / f"t{seed}"), control)
        print(f"  same support in {same} of 3 (aim: at least 2)")
        print("walk_clean.mp4 tracked, control unknown (piecewise-constant levels)")
        gait = track(SAMPLES / "walk_clean.mp4", tmp / "wc")
        est = ReducedModelIdentifier().fit(gait)
        print(
            f"  identified in {est.fit_time_s_:.2f} s; skipped: {len(est.skipped_)} (TO runs of ~4 frames)"
        )
        for dof, models in est.models_.items():
            for m in models:
                resim = m.fit.get("resim_rms_rad", float("nan"))
                coef = dict(zip(m.terms, m.coef, strict=True))
                hip = coef.get(apparent_gravity_term(dof))
                grav = coef.get(f"cos({dof})")
                where = m.phase + (f"/{m.role}" if m.role else "")
                print(
                    f"  {dof:8s} {where:11s} R2 {m.fit['r2']:+.3f}  held-out R2 {m.fit['r2_heldout']:+.3f}  "
                    f"re-sim RMS {np.degrees(resim):7.2f} deg  "
                    f"{'' if hip is None else f'hip-frame gravity {hip:+.4g}  '}cos {'-' if grav is None else f'{grav:+.4g}'}  "
                    f"{len(m.terms)} terms"
                    + ("" if m.identified else f"  REFUSED: {m.reason.split(':')[0]}")
                )
        print("  " + gravity_signs(est))
        print("walk_clean's true motion, walk_scuff tracked, walk_clean re-filmed and tracked")
        clean = read_motion(SAMPLES / "walk_clean_motion.csv")
        print(
            f"  true motion                  {gravity_signs(ReducedModelIdentifier().fit(clean))}"
        )
        scuff = track(SAMPLES / "walk_scuff.mp4", tmp / "ws")
        print(
            f"  walk_scuff.mp4 tracked       {gravity_signs(ReducedModelIdentifier().fit(scuff))}"
        )
        for seed, noise, direction in ((21, 3.0, "rtl"), (22, 4.0, "ltr"), (23, 2.0, "rtl")):
            video = tmp / f"walk_{seed}.mp4"
            options = FilmOptions(seed=seed, noise_dn=noise, direction=direction)
            film_motion(clean, video, options=options)
            est = ReducedModelIdentifier().fit(track(video, tmp / f"w{seed}"))
            print(f"  seed {seed}, noise {noise:g}, {direction}       {gravity_signs(est)}")


def gravity_signs(est) -> str:
    """The own gravity coefficient of the SS trunk and the swing thighs, and its sign:
    of the apparent gravity in the hip's frame where the model has it, else of cos(q)."""
    out = []
    for dof, phase, role in GRAVITY_MODELS:
        m = next(x for x in est.models_[dof] if x.phase == phase and x.role == role)
        coef = dict(zip(m.terms, m.coef, strict=True))
        name = "hip-frame" if apparent_gravity_term(dof) in coef else "cos"
        c = coef.get(apparent_gravity_term(dof), coef.get(f"cos({dof})", 0.0))
        where = f"{dof} {phase}{'/' + role if role else ''}"
        refused = "" if m.identified else ", refused: written unidentified"
        out.append(f"{where} {name} {c:+.4g} ({'right' if c < 0 else 'WRONG'}{refused})")
    return "; ".join(out)


if __name__ == "__main__":
    main()
