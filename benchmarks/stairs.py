"""Issue-6 and issue-19 figures of ``rotosynth stairs``:
``python benchmarks/stairs.py [--repeats 5] [--down] [--landing-after K]``, or
``python benchmarks/stairs.py --issue19`` for the issue's four walks (0.20 x 0.25 m,
3 steps, and 0.18 x 0.22 m, 4 steps, up and down; one repeat each, no baseline).
``--sweep`` descends (``--down``) goings 0.22-0.40 m by 0.01 and rises 0.10-0.22 m by
0.03 (``--sweep --up`` climbs goings 0.16-0.40 m; ``--first-going``, ``--steps``,
``--landing-after`` as given) and prints which pass issue 19's figures (every landing on its tread within 5
mm, toe and heel >= 2 cm over each nosing, nothing more than 2 mm inside the stairs:
the distance inside the solid, tread or riser).
``--model MODEL.json`` climbs on a subject's identified model (issue 18: its terms that
extend, Winter's elsewhere; the listing printed); ``--infeasible`` times the refusal of
steps out of the figure's reach (0.25 x 0.60 m) and prints its message.

Synthesises ``--rise 0.17 --going 0.28 --steps 4`` (or the ``--rise``, ``--going``,
``--steps`` given; Winter-proportioned 1.75 m figure)
and prints the figures of the issue from ``stairs_report``: every landing within its
tread and at its height, the deepest foot point inside the stairs, the swing toe's
clearance over each nosing, the hip's rise, the stance-foot skate, and the time to
compute the whole climb (median of ``--repeats``). Beside it, the baseline of the
project's optimal-control benchmarks: the same phase TPBVPs (the learner's movements,
captured during one solve) solved by trapezoidal collocation with CasADi + IPOPT
(50 intervals, NLP built and solved per phase), with both energies.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]
sys.path.append(str(REPO / "benchmarks"))

import synth.stairs.climb as stairs  # noqa: E402
from synth.stairs.report import stairs_report  # noqa: E402

COLLOCATION_INTERVALS = 50  # the project's optimal-control baseline (DESIGN.md)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rise", type=float, default=0.17)
    parser.add_argument("--going", type=float, default=0.28)
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--down", action="store_true")
    parser.add_argument("--landing-after", type=int, default=None)
    parser.add_argument("--issue19", action="store_true")
    parser.add_argument("--sweep", action="store_true")
    parser.add_argument("--up", action="store_true", help="--sweep climbs instead")
    parser.add_argument("--first-going", type=float, default=None, help="--sweep from, m")
    parser.add_argument("--model", default=None, help="a model.json (rotosynth identify)")
    parser.add_argument("--infeasible", action="store_true")
    args = parser.parse_args()
    if args.infeasible:
        infeasible()
        return
    if args.sweep:
        sweep(
            steps=args.steps,
            landing_after=args.landing_after,
            down=not args.up,
            first=args.first_going,
        )
        return
    if args.issue19:
        for rise, going, steps in ((0.20, 0.25, 3), (0.18, 0.22, 4)):
            for down in (False, True):
                spec = stairs.StairSpec(rise_m=rise, going_m=going, steps=steps, down=down)
                figures(spec, repeats=1, baseline=False)
        return
    spec = stairs.StairSpec(
        rise_m=args.rise,
        going_m=args.going,
        steps=args.steps,
        down=args.down,
        landing_after=args.landing_after,
    )
    model = None
    if args.model:
        from pipeline.formats.model_io import read_model

        model = read_model(args.model)
    figures(spec, repeats=args.repeats, baseline=True, model=model)


def infeasible() -> None:
    """Time the refusal of stairs out of the 1.75 m figure's reach (median of 5)."""
    spec = stairs.StairSpec(rise_m=0.25, going_m=0.6, steps=3)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        try:
            stairs.climb_stairs(spec)
        except stairs.StairsInfeasible as exc:
            message = str(exc)
        times.append(time.perf_counter() - t0)
    print("rotosynth stairs --rise 0.25 --going 0.6 --steps 3")
    print(f"  refused in {1e3 * statistics.median(times):.0f} ms (median of 5): {message}")


def sweep(
    *, steps: int, landing_after: int | None, down: bool = True, first: float | None = None
) -> None:
    """Descend (or, ``down`` False, climb) each going from ``first`` (0.22 m down, 0.16
    up: 0.6 of the foot) to 0.40 m x rise; print a row per going: each rise passed or
    why not."""
    first = first if first is not None else (0.22 if down else 0.16)
    goings = [round(first + 0.01 * k, 2) for k in range(round((0.40 - first) / 0.01) + 1)]
    rises = [round(0.10 + 0.03 * k, 2) for k in range(5)]
    print(
        f"rotosynth stairs{' --down' if down else ''} --steps {steps}"
        + (f" --landing-after {landing_after}" if landing_after else "")
        + " (going m: rise m pass / what fails)"
    )
    passed = toe_passed = 0
    for going in goings:
        cells = []
        for rise in rises:
            spec = stairs.StairSpec(
                rise_m=rise, going_m=going, steps=steps, down=down, landing_after=landing_after
            )
            try:
                report = stairs_report(*stairs.climb_stairs(spec))
            except stairs.StairsInfeasible as exc:
                cells.append(f"{rise:.2f} refused ({exc})")
                continue
            why = _misses(report)
            passed += not why
            toe_passed += not [w for w in why if not w.startswith("heel")]
            cells.append(f"{rise:.2f} " + (", ".join(why) if why else "pass"))
        print(f"  {going:.2f}: " + "; ".join(cells))
    print(f"  {passed} of {len(goings) * len(rises)} pass")
    if not down:  # issue 19's figure going up: the toe over each nosing
        print(f"  {toe_passed} of {len(goings) * len(rises)} pass with the heel left out")


def _misses(report: dict) -> list[str]:
    """What of issue 19's stair figures ``report`` misses (empty: none)."""
    why = []
    off = [c for c in report["contacts"] if not c["within_tread"] or c["height_error_m"] > 0.005]
    if off:
        why.append(f"{len(off)} landings off their treads")
    if report["max_penetration_m"] > 0.002:
        why.append(f"{1e3 * report['max_penetration_m']:.0f} mm inside")
    for key, what in (("min_nosing_clearance_m", "toe"), ("min_heel_nosing_clearance_m", "heel")):
        if report[key] is not None and report[key] < 0.02:
            why.append(f"{what} {100 * report[key]:.1f} cm over a nosing")
    return why


def _print_model(terms: dict) -> None:
    for key in ("subject", "default", "unused"):
        for t in terms.get(key, []):
            coef = f" {t['coef']:.4g}" if "coef" in t else ""
            print(f"  {key}: {t['dof']} {t.get('term', '')}{coef} ({t['why']})")


def figures(spec, *, repeats: int, baseline: bool, model=None) -> None:
    """Print ``spec``'s figures (and, ``baseline``, the collocation of its TPBVPs)."""
    stairs.climb_stairs(spec, model=model)  # warm: numba's compiled integrator loaded once
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        motion, stats = stairs.climb_stairs(spec, model=model)
        times.append(time.perf_counter() - t0)
    report = stairs_report(motion, stats)
    print(
        f"rotosynth stairs --rise {spec.rise_m:g} --going {spec.going_m:g} --steps {spec.steps}"
        + (" --down" if spec.down else "")
        + (f" --landing-after {spec.landing_after}" if spec.landing_after else "")
        + (" --model MODEL.json" if model is not None else "")
    )
    if model is not None:
        _print_model(stats["model_terms"])
    for c in report["contacts"]:
        print(
            f"  landing {c['side']} at {c['t_s']:.2f} s on the {c['tread_height_m']:.2f} m tread "
            f"(first touch {100 * c['touchdown_along_fraction']:.0f} % heel->toe, foot "
            f"{c['touchdown_foot_deg']:.0f} deg): heel {c['heel_x_m']:.3f} .. toe "
            f"{c['toe_x_m']:.3f} m, within it {c['within_tread']}, height error "
            f"{1e3 * c['height_error_m']:.3f} mm, heel {100 * c['heel_over_nosing_m']:.1f} cm "
            f"over the nosing, toes {100 * c['toes_over_edge_m']:.1f} cm over the edge, "
            f"{100 * c['bearing_fraction']:.0f} % of the foot bearing"
        )
    print(f"  deepest foot point inside the stairs {1e3 * report['max_penetration_m']:.3f} mm")
    print(
        "  swing toe over the nosings: "
        + ", ".join(f"{100 * c['clearance_m']:.1f}" for c in report["nosing_clearance"])
        + " cm"
    )
    print(
        "  swing heel over the nosings: "
        + ", ".join(f"{100 * c['clearance_m']:.1f}" for c in report["heel_nosing_clearance"])
        + " cm"
    )
    print(f"  hip rise {report['hip_rise_m']:.4f} m (stairs {report['stairs_rise_m']:.2f} m)")
    skate = report["stance_skate_mm_per_frame"]
    print(f"  stance skate mean {skate['mean']:.2e}, max {skate['max']:.2e} mm/frame")
    print(
        f"  compute (median of {repeats}): {1e3 * statistics.median(times):.0f} ms for "
        f"{stats['phases_solved']} phase TPBVPs, learner energy {stats['energy']:.0f}"
    )
    if not baseline:
        return
    if importlib.util.find_spec("casadi") is None:
        print("  CasADi/IPOPT collocation: not run (casadi not installed: pip install .[bench])")
        return
    # the baseline: the same TPBVPs by collocation
    captured = []
    solve = stairs.solve_energy_optimal

    def recording(mv, T, **kw):
        captured.append((mv, T))
        return solve(mv, T, **kw)

    stairs.solve_energy_optimal = recording
    stairs.climb_stairs(spec, model=model)
    stairs.solve_energy_optimal = solve
    from learner import collocation

    t0 = time.perf_counter()
    energy, solved = 0.0, 0
    for mv, T in captured:
        e, _, _, _, ok = collocation(mv, T, COLLOCATION_INTERVALS)()
        energy += e
        solved += bool(ok)
    colloc_s = time.perf_counter() - t0
    print(
        f"  CasADi/IPOPT collocation of the same {len(captured)} TPBVPs (build + solve): "
        f"{1e3 * colloc_s:.0f} ms ({solved} converged), energy {energy:.0f} "
        f"(learner / collocation energy {stats['energy'] / energy:.3f})"
    )


if __name__ == "__main__":
    main()
