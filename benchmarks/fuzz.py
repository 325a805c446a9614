"""Issue 19 item 7: the full fuzz sweep, every reader through every command that reads it.

Runs the fuzz suite (``tests/test_fuzz.py``, hypothesis, derandomised: the same cases
every run) with ``ROTOSYNTH_FUZZ_CASES`` cases per reader (400 by default; the test
suite runs 8), and prints, per test and command, the cases run, how many ended in exit 0
and in exit 2, and the slowest. Every case's checks are the suite's own: exit 0 or 2
with one stderr line, never 1 and never over its time bound, nothing written and the
inputs unchanged on a refusal; a case that fails them fails its test, named here.

    PYTHONPATH=. .venv/bin/python benchmarks/fuzz.py [--cases 400]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def sweep(cases: int) -> tuple[list[dict], subprocess.CompletedProcess, float]:
    """Every case's record (test, command, exit, seconds), pytest's result, wall seconds."""
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "cases.jsonl"
        env = {**os.environ, "ROTOSYNTH_FUZZ_CASES": str(cases), "ROTOSYNTH_FUZZ_LOG": str(log)}
        env["PYTHONPATH"] = str(REPO)
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        cmd += ["tests/test_fuzz.py", "-o", "addopts="]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        records = (
            [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
        )
    return records, done, wall


def table(records: list[dict]) -> list[str]:
    """One row per (test, command): cases, exit 0, exit 2, other exits, slowest s."""
    rows = defaultdict(list)
    for r in records:
        rows[r["test"], r["command"]].append(r)
    lines = [
        "test | command | cases | exit 0 | exit 2 | other exit | slowest s",
        "---" + " | ---" * 6,
    ]
    for (test, command), rs in sorted(rows.items()):
        codes = [r["exit"] for r in rs]
        other = sum(c not in (0, 2) for c in codes)
        slowest = max(r["s"] for r in rs)
        lines.append(
            f"{test} | {command} | {len(rs)} | {codes.count(0)} | {codes.count(2)} | {other} | "
            f"{slowest:.2f}"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=400, help="cases per reader (400)")
    args = parser.parse_args()
    records, done, wall = sweep(args.cases)
    print("\n".join(table(records)))
    codes = [r["exit"] for r in records]
    summary = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr
    print(
        f"\n{len(records)} cases in {wall:.0f} s (load {os.getloadavg()[0]:.1f}): "
        f"{codes.count(0)} exit 0, {codes.count(2)} exit 2, "
        f"{sum(c not in (0, 2) for c in codes)} other; pytest: {summary}"
    )
    if done.returncode != 0:
        failed = [line for line in done.stdout.splitlines() if line.startswith("FAILED")]
        print("\n".join(failed) or done.stdout[-3000:])
        sys.exit(1)


if __name__ == "__main__":
    main()
