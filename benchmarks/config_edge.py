"""Issue 19 item 6: a malformed configuration file is refused at the edge.

For every kind of configuration a command reads (tracking TOML, calibration JSON,
marker map, solve spec, ``model.json``, segment-length file), malformed in a few ways,
through each command that reads it with an otherwise valid input (the sample video
for ``track`` and ``run``): its exit, whether a video frame was decoded before the
refusal (``av`` containers' ``decode`` counted), the seconds the command took in the
process (its imports included; the first case of each command pays them) and its
stderr line. Then each command once as a fresh process (``python -m
pipeline.app.cli``), wall seconds with the interpreter's start.

    PYTHONPATH=. .venv/bin/python benchmarks/config_edge.py
"""

from __future__ import annotations

import io
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:] = [str(REPO)] + [p for p in sys.path if Path(p or ".").resolve() != REPO / "benchmarks"]

SAMPLES = REPO / "sample_videos"
VIDEO = SAMPLES / "walk_scuff.mp4"
MOTION = SAMPLES / "walk_scuff_motion.csv"
CLEAN = SAMPLES / "walk_clean_motion.csv"

#: (kind, file name, malformed text, how)
MALFORMED = [
    ("track TOML", "t.toml", "[filter\ncutoff_hz = 6\n", "TOML syntax"),
    ("track TOML", "t.toml", 'cutoff_hz = "six"\n', "a number as text"),
    ("track TOML", "t.toml", "cutoff_hz = -6.0\n", "out of range"),
    ("track TOML", "t.toml", "no_such_key = 1\n", "unknown key"),
    ("calibration", "c.json", '{"px_per_m": 300, "camera_matrix": {"fx": 900}}', "matrix a table"),
    ("calibration", "c.json", '{"px_per_m": "x"}', "px_per_m text"),
    ("calibration", "c.json", '{"px_per_m": 300, "dist_coeffs": [1, 2]}', "2 coefficients"),
    ("calibration", "c.json", '{"px_per_m": 3', "cut JSON"),
    ("marker map", "m.toml", "[markers]\nheel_l = 3\n", "a label a number"),
    ("marker map", "m.toml", "[markers\n", "TOML syntax"),
    ("marker map", "m.toml", 'plane = "x"\n', "[plane] not a table"),
    ("solve spec", "s.toml", 'objective = "energy"\nT_s = "x"\n', "T_s text"),
    ("solve spec", "s.toml", "T_s = 1.0\n[dof.x]\nq0 = nan\n", "no DOF goal"),
    ("model.json", "model.json", "{not json", "not JSON"),
    ("model.json", "model.json", '{"dofs": {}}', "no DOFs"),
    ("model.json", "model.json", '{"dofs": {"thigh_l": {"phases": [{"phase": "SS"}]}}}', "no rhs"),
    (
        "model.json",
        "model.json",
        '{"dofs": {"shank_r": {"phases": [{"phase": "SS", "identified": "no", "rhs": []}]}}}',
        "identified text",
    ),
    ("segment lengths", "seg.json", '{"segment_lengths_m": {"trunk": "x"}}', "a length text"),
    ("segment lengths", "seg.json", '{"lengths": 1}', "no table"),
]


def commands(kind: str, path: Path, out: Path) -> list[list[str]]:
    """The command lines that read a configuration of ``kind`` at ``path``."""
    video = [str(VIDEO), "-o", str(out)]
    return {
        "track TOML": [
            ["track", *video, "--height-m", "1.8", "--config", str(path)],
            ["run", *video, "--height-m", "1.8", "--config", str(path)],
        ],
        "calibration": [
            ["track", *video, "--calibration", str(path)],
            ["run", *video, "--calibration", str(path)],
        ],
        "marker map": [["import", str(path.parent / "w.trc"), "--map", str(path), "-o", str(out)]],
        "solve spec": [["solve", str(path), "-o", str(out / "s.json")]],
        "model.json": [
            ["edit", str(MOTION), "--clearance", "0.02", "--model", str(path), "-o", f"{out}.csv"],
            ["synth", str(MOTION), "--model", str(path), "-o", f"{out}.csv"],
            [
                "stairs",
                "--rise",
                "0.17",
                "--going",
                "0.28",
                "--steps",
                "2",
                "--model",
                str(path),
                "-o",
                f"{out}.csv",
            ],
            ["blend", str(CLEAN), str(MOTION), "--model", str(path), "-o", f"{out}.csv"],
        ],
        "segment lengths": [
            ["edit", str(MOTION), "--segment-lengths", str(path), "-o", f"{out}.csv"],
        ],
    }[kind]


class _Decodes:
    """``av.open`` counting its containers' ``decode`` calls (``tests/decodes.py``)."""

    def __init__(self) -> None:
        import av

        from tests.decodes import counting_open

        self.calls: list = []
        av.open = counting_open(av.open, self.calls)

    @property
    def count(self) -> int:
        return len(self.calls)


def in_process(args: list[str], decodes: _Decodes) -> tuple[int, float, int, str]:
    """``rotosynth ARGS`` in this process: exit, seconds, decode calls, stderr."""
    from pipeline.app.cli import main

    decodes.calls.clear()
    t0 = time.perf_counter()
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()) as err:
        try:
            code = main(args)
        except SystemExit as exc:  # argparse: the command line itself
            code = exc.code
    return code, time.perf_counter() - t0, decodes.count, err.getvalue().strip()


def as_process(args: list[str]) -> tuple[int, float, float]:
    """``python -m pipeline.app.cli ARGS``: exit, wall seconds and CPU seconds (user +
    system: what a loaded machine inflates least)."""
    import resource

    def cpu() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    t0, c0 = time.perf_counter(), cpu()
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.app.cli", *args], capture_output=True, cwd=REPO
    )
    return done.returncode, time.perf_counter() - t0, cpu() - c0


def _load() -> str:
    import os

    return f"{os.getloadavg()[0]:.1f}"


def main() -> int:
    from pipeline.formats.motion_io import read_motion, write_motion

    decodes = _Decodes()
    rows, first = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_motion(folder / "w.csv", read_motion(CLEAN).frames(0, 90))
        with redirect_stdout(io.StringIO()):
            from pipeline.app.cli import main as cli

            assert (
                cli(["export", str(folder / "w.csv"), "--to", "trc", "-o", str(folder / "w.trc")])
                == 0
            )
        for n, (kind, name, text, how) in enumerate(MALFORMED):
            path = folder / name
            path.write_text(text)
            for args in commands(kind, path, folder / f"out{n}"):
                code, seconds, decoded, err = in_process(args, decodes)
                written = any(folder.glob(f"out{n}*"))
                rows.append((kind, how, args[0], code, decoded, written, seconds, err))
                first.setdefault(args[0], (kind, args))
        print("kind | malformed | command | exit | frames decoded | written | s | stderr")
        print("--- | --- | --- | --- | --- | --- | --- | ---")
        for kind, how, command, code, decoded, written, seconds, err in rows:
            line = err.splitlines()[0][:110] if err else ""
            lines = len(err.splitlines())
            print(
                f"{kind} | {how} | {command} | {code} | {decoded} | {'yes' if written else 'no'} "
                f"| {seconds:.3f} | {line}{'' if lines == 1 else f' ({lines} lines)'}"
            )
        print()
        print(f"command | its first case as a process | exit | wall s | CPU s (load {_load()})")
        print("--- | --- | --- | --- | ---")
        for command, (kind, args) in first.items():
            code, seconds, cpu_s = as_process(args)
            print(f"{command} | {kind} | {code} | {seconds:.2f} | {cpu_s:.2f}")
    worst = max(r[6] for r in rows)
    bad = [r for r in rows if r[3] != 2 or r[4] or r[5] or len(r[7].splitlines()) != 1]
    print(
        f"\n{len(rows)} cases: {len(rows) - len(bad)} refused with exit 2, one line, no frame "
        f"decoded, nothing written; slowest {worst:.3f} s in the process"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
