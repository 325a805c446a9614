"""Start-up of the command line: ``rotosynth --help`` against a bare Python start.

Each is a fresh process (``python -m pipeline.app.cli --help`` and ``python -c pass``), run
``--repeats`` times alternated; prints the median and the spread of each, and what the
parser's import leaves loaded of the heavy libraries (none expected).

    .venv/bin/python benchmarks/cli_help.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "scipy", "pysindy", "casadi", "cv2", "av", "moderngl", "matplotlib", "numba")


def wall_s(args: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=REPO, check=True, capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats
    cases = {
        "python -c pass": ["-c", "pass"],
        "rotosynth --help": ["-m", "pipeline.app.cli", "--help"],
    }
    times: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(repeats):
        for name, args in cases.items():
            times[name].append(wall_s(args))
    for name, values in times.items():
        print(
            f"{name:18s} median {statistics.median(values):.3f} s "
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
