"""Start-up of the command line: ``rotosynth --help`` against a bare Python start.

Each is a fresh process (``python -m pipeline.app.cli --help`` and ``python -c pass``), run
``--repeats`` times alternated; prints the median and the spread of each, and what the
parser's import leaves loaded of the heavy libraries (none expected). ``--against DIR``
also times ``--help`` of another checkout (e.g. a worktree of main) in the same
alternation, so that the two compare under the same load. ``--bytecode`` gives the
processes a compiled-bytecode cache (outside the tree, filled by one run first), as an
installed package has; without it they run as the environment says (where
``PYTHONDONTWRITEBYTECODE`` is set, every start compiles the package's modules).

    .venv/bin/python benchmarks/cli_help.py [--repeats 15] [--against DIR] [--bytecode]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "scipy", "pysindy", "casadi", "cv2", "av", "moderngl", "matplotlib", "numba")


def wall_s(args: list[str], cwd: Path = REPO, *, cache: str | None = None) -> float:
    env = {**os.environ, "PYTHONPATH": str(cwd)}
    if cache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = cache
    t = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=cwd, env=env, check=True, capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--against", type=Path, default=None, help="another checkout")
    parser.add_argument("--bytecode", action="store_true", help="with a bytecode cache")
    opts = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        _time_cases(opts, cache if opts.bytecode else None)


def _time_cases(opts, cache: str | None) -> None:
    repeats = opts.repeats
    help_args = ["-m", "pipeline.app.cli", "--help"]
    cases = {
        "python -c pass": (["-c", "pass"], REPO),
        "rotosynth --help": (help_args, REPO),
    }
    if opts.against is not None:
        cases["--help of --against"] = (help_args, opts.against.resolve())
    if cache is not None:  # fill the cache
        for args, cwd in cases.values():
            wall_s(args, cwd, cache=cache)
    times: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(repeats):
        for name, (args, cwd) in cases.items():
            times[name].append(wall_s(args, cwd, cache=cache))
    for name, values in times.items():
        print(
            f"{name:20s} median {statistics.median(values):.3f} s "
            f"(min {min(values):.3f}, max {max(values):.3f}, {repeats} runs)"
        )
    probe = (
        "import sys; from pipeline.app.cli import build_parser; build_parser(); "
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules) or 'none')"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", probe], cwd=REPO, check=True, capture_output=True, text=True
    ).stdout.strip()
    print(f"heavy modules the parser loads: {loaded}")


if __name__ == "__main__":
    main()
