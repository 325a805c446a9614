"""The code base stays ruff-clean (lint and format) and keeps its import rule, as configured
in pyproject.toml."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _ruff() -> list[str]:
    exe = Path(sys.executable).with_name("ruff")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("ruff")
    if not found:
        pytest.fail("ruff is not installed (it is a dev extra: make test installs it)")
    return [found]


@pytest.mark.parametrize("args", [["check", "."], ["format", "--check", "."]])
def test_ruff(args):
    proc = subprocess.run([*_ruff(), *args], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_import_rule():
    """The import-linter contracts of pyproject.toml hold (docs/design.md, Layout)."""
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.is_file():
        pytest.fail("import-linter is not installed (a dev extra: make test installs it)")
    proc = subprocess.run([str(exe)], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr


#: issue 20's small units: no function over this many lines, no module over that many
MAX_FUNCTION_LINES, MAX_MODULE_LINES = 80, 400
PACKAGES = ("pipeline", "identify", "synth", "studio")


def test_units_are_small():
    """Every function of the packages (tests and benchmarks aside) is at most 80 lines
    long from its def line to its last, and every module at most 400 lines."""
    import ast

    over = []
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            text = path.read_text()
            name = path.relative_to(REPO)
            if len(text.splitlines()) > MAX_MODULE_LINES:
                over.append(f"{name}: {len(text.splitlines())} lines")
            for node in ast.walk(ast.parse(text)):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    length = node.end_lineno - node.lineno + 1
                    if length > MAX_FUNCTION_LINES:
                        over.append(f"{name}:{node.lineno} {node.name}: {length} lines")
    assert not over, "\n".join(over)


def test_no_cycle_between_packages():
    """No two packages import each other, however indirectly (issue 20: zero cycles).

    A package is a top-level one (``identify``, ``synth``, ``studio``) or a sub-package of
    ``pipeline`` with everything inside it; ``pipeline``'s loose modules (the film,
    sample and reference-gait modules) count as one."""
    grimp = pytest.importorskip("grimp", reason="grimp comes with import-linter (dev extra)")
    graph = grimp.build_graph(*PACKAGES, cache_dir=None)

    def package(module: str) -> str:
        parts = module.split(".")
        if parts[0] != "pipeline" or len(parts) == 1:
            return parts[0]
        sub = ".".join(parts[:2])
        return sub if graph.find_children(sub) else "pipeline (modules)"

    after = {}
    for module in graph.modules:
        for imported in graph.find_modules_directly_imported_by(module):
            a, b = package(module), package(imported)
            if a != b:
                after.setdefault(a, set()).add(b)

    def reachable(start: str) -> set[str]:
        seen, todo = set(), [start]
        while todo:
            for nxt in after.get(todo.pop(), ()):
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    cycles = sorted(
        {tuple(sorted((a, b))) for a in after for b in reachable(a) if b != a and a in reachable(b)}
    )
    assert not cycles, f"packages importing each other: {cycles}"
