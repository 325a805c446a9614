"""``rotosynth batch``: many clips through ``run`` (or ``render``), in parallel, resumable.

Workers are local processes (``jobs``) or the workers of an existing Dask
distributed cluster (``scheduler``). The parent alone writes ``manifest.json``,
after every finished clip, so ``--resume`` after a crash or Ctrl-C skips what is
done; a failing clip is recorded with its one-line reason and the others go on.
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path

from ..core.errors import BadInput
from ..exchange.labread import LAB_SUFFIXES
from ..formats.atomic import write_text_atomic
from ..formats.motion_io import MOTION_COLUMNS
from ..formats.tomlio import read_json

#: Each local worker runs single-threaded (BLAS, numba, llvmpipe, x264): N workers on N
#: cores then do not fight over them.
WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
    "LP_NUM_THREADS": "1",
    "ROTOSYNTH_ENCODER_THREADS": "1",
}
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".m4v", ".webm")
MANIFEST = "manifest.json"
MOTION_HEADER = ",".join(MOTION_COLUMNS[:3])  # what marks a motion.csv


@dataclass(frozen=True)
class Clip:
    """One input: ``key`` is its path relative to the batch input (POSIX), ``out`` its folder."""

    key: str
    path: str
    kind: str  # "video" / "labfile" (whole pipeline) or "motion" (render only)
    out: str


def _is_motion_csv(path: Path) -> bool:
    if not path.with_suffix(".json").is_file():
        return False
    try:
        with path.open(encoding="utf-8") as f:
            return f.readline().startswith(MOTION_HEADER)
    except (OSError, UnicodeDecodeError):
        return False


def find_clips(input_path: str | os.PathLike, out_dir: str | os.PathLike) -> list[Clip]:
    """Every video, lab file (TRC, C3D, BVH) and motion ``.csv`` (with its sidecar) under
    ``input_path``, sorted.

    Each clip's outputs go to ``out_dir/<relative path without suffix>/``; hidden
    files and anything inside ``out_dir`` are skipped.
    """
    root = Path(input_path)
    out = Path(out_dir).resolve()
    if root.is_file():
        candidates, base = [root], root.parent
    elif root.is_dir():
        candidates, base = sorted(p for p in root.rglob("*") if p.is_file()), root
    else:
        raise BadInput(f"{input_path}: no such file or folder")
    found = []
    for p in candidates:
        rel = p.relative_to(base)
        if any(part.startswith(".") for part in rel.parts) or out in p.resolve().parents:
            continue
        suffix = p.suffix.lower()
        if suffix in VIDEO_SUFFIXES:
            found.append((rel, "video"))
        elif suffix in LAB_SUFFIXES:
            found.append((rel, "labfile"))
        elif suffix == ".csv" and _is_motion_csv(p):
            found.append((rel, "motion"))
    stems = [rel.with_suffix("").as_posix() for rel, _ in found]
    uses = Counter(stems)
    clips = []
    for (rel, kind), stem in zip(found, stems, strict=True):
        name = stem if uses[stem] == 1 else f"{stem}_{rel.suffix[1:].lower()}"
        clips.append(Clip(rel.as_posix(), str(base / rel), kind, str(Path(out_dir) / name)))
    if not clips:
        raise BadInput(
            f"{input_path}: no videos ({', '.join(VIDEO_SUFFIXES)}), lab files or motion files"
        )
    return clips


def process_clip(clip: Clip, options) -> dict:
    """Run one clip (in a worker); never raises for a bad clip: returns its status.

    Returns ``{"status": "done" | "failed", "reason", "seconds", "outputs"}``.
    """
    t0 = time.perf_counter()
    try:
        if clip.kind in ("video", "labfile"):
            from .run import run_pipeline

            report = run_pipeline(clip.path, clip.out, options=options)
            outputs = sorted(report["outputs"])
        else:
            from ..formats.motion_io import read_motion
            from ..render.clip import render_motion

            motion = read_motion(clip.path)
            render = options.render.facing(motion)
            target = Path(clip.out) / "clip.mp4"
            if target.exists() and not options.overwrite:
                raise BadInput(f"{target}: already exists; pass --overwrite to replace it")
            render_motion(motion, target, options=render)
            outputs = ["clip"]
        return {"status": "done", "seconds": time.perf_counter() - t0, "outputs": outputs}
    except BadInput as exc:
        reason = str(exc)
    except Exception as exc:  # an internal error in one clip must not stop the batch
        reason = f"internal error: {type(exc).__name__}: {exc}"
    return {"status": "failed", "seconds": time.perf_counter() - t0, "reason": reason}


def _signature(path: str) -> list[int]:
    st = Path(path).stat()
    return [st.st_size, st.st_mtime_ns]


def _options_key(options) -> str:
    return repr(replace(options, overwrite=False))


@dataclass
class BatchResult:
    """Per clip its manifest entry; ``failed`` counts the clips that did not finish."""

    clips: dict[str, dict]
    failed: int
    skipped: int
    seconds: float
    interrupted: bool = False


def _save_manifest(path: Path, manifest: dict) -> None:
    write_text_atomic(path, json.dumps(manifest, indent=1) + "\n")


def _load_manifest(path: Path) -> dict:
    doc = read_json(path, what="batch manifest")
    if not isinstance(doc, dict) or not isinstance(doc.get("clips"), dict):
        raise BadInput(f"{path}: not a batch manifest (no clips table)")
    return doc


def _local_results(clips: list[Clip], options, jobs: int) -> Iterable[tuple[Clip, dict]]:
    """Clips run by ``jobs`` local processes (in this process when ``jobs`` is 1)."""
    if jobs == 1:
        for clip in clips:
            yield clip, process_clip(clip, options)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    try:
        # the workers start (and take their environment) as the clips are submitted
        os.environ.update(WORKER_ENV)
        try:
            futures = {pool.submit(process_clip, clip, options): clip for clip in clips}
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_client(address: str):
    """A client of the Dask scheduler at ``address``; ``BadInput`` when it cannot be reached."""
    from dask.distributed import Client

    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise BadInput(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from None


def _dask_results(clips: list[Clip], options, client) -> Iterable[tuple[Clip, dict]]:
    """Clips run on the workers of a Dask cluster (its workers must see the same paths)."""
    from dask.distributed import as_completed

    futures = {
        client.submit(process_clip, clip, options, key=f"rotosynth-{clip.key}", pure=False): clip
        for clip in clips
    }
    for future in as_completed(futures):
        yield futures[future], future.result()


def _earlier_manifest(input_path, out: Path, *, resume: bool, overwrite: bool) -> dict:
    """The manifest the batch goes on from: the earlier batch's in ``out`` with
    ``resume``, else a new one (an earlier batch there refused unless ``overwrite``)."""
    manifest_path = out / MANIFEST
    if manifest_path.exists():
        if not (resume or overwrite):
            raise BadInput(
                f"{out}: holds an earlier batch ({MANIFEST}); pass --resume to go on "
                "or --overwrite to redo it"
            )
        if resume:
            return _load_manifest(manifest_path)
    return {"version": 1, "input": str(input_path), "clips": {}}


def _todo(clips: list[Clip], manifest: dict, key, *, resume: bool, overwrite: bool):
    """``([(clip, overwrite its folder)], skipped)``: the clips to process, and how many
    ``resume`` skips (done before on the same input file and options ``key``)."""
    todo, skipped = [], 0
    for clip in clips:
        entry = manifest["clips"].get(clip.key)
        if (
            resume
            and entry is not None
            and entry.get("status") == "done"
            and entry.get("input") == _signature(clip.path)
            and entry.get("options") == key
        ):
            skipped += 1
            continue
        # a clip this batch started before may hold its own partial results
        todo.append((clip, bool(overwrite or entry is not None)))
    return todo, skipped


def run_batch(
    input_path: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    options,
    jobs: int = 1,
    resume: bool = False,
    scheduler: str | None = None,
    on_start: Callable[[int], None] | None = None,
    on_clip: Callable[[Clip, dict], None] | None = None,
) -> BatchResult:
    """Process every clip under ``input_path`` into ``out_dir``.

    ``options`` is a :class:`pipeline.app.run.RunOptions`; its ``overwrite`` lets the
    batch replace an earlier batch's results. ``on_start`` is told how many clips will be
    processed (those ``resume`` skips not counted), ``on_clip`` is called as each ends.

    Raises
    ------
    BadInput
        When there is nothing to do, or ``out_dir`` holds an earlier batch and
        neither ``resume`` nor ``options.overwrite`` is set.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    clips = find_clips(input_path, out)
    manifest_path = out / MANIFEST
    manifest = _earlier_manifest(input_path, out, resume=resume, overwrite=options.overwrite)
    key = _options_key(options)
    todo, skipped = _todo(clips, manifest, key, resume=resume, overwrite=options.overwrite)
    client = _dask_client(scheduler) if scheduler and todo else None
    if on_start is not None:
        on_start(len(todo))
    out.mkdir(parents=True, exist_ok=True)
    for clip, _ in todo:
        manifest["clips"][clip.key] = {"status": "started", "kind": clip.kind, "out": clip.out}
    _save_manifest(manifest_path, manifest)

    failed, interrupted = 0, False
    by_options: dict[bool, list[Clip]] = {}
    for clip, overwrite in todo:
        by_options.setdefault(overwrite, []).append(clip)
    try:
        for overwrite, group in by_options.items():
            opts = replace(options, overwrite=overwrite)
            results = (
                _dask_results(group, opts, client)
                if client is not None
                else _local_results(group, opts, jobs)
            )
            for clip, result in results:
                entry = {
                    **result,
                    "kind": clip.kind,
                    "out": clip.out,
                    "input": _signature(clip.path),
                    "options": key,
                }
                manifest["clips"][clip.key] = entry
                failed += result["status"] != "done"
                _save_manifest(manifest_path, manifest)
                if on_clip is not None:
                    on_clip(clip, entry)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if client is not None:
            client.close()
    failed += sum(1 for e in manifest["clips"].values() if e.get("status") == "started")
    _save_manifest(manifest_path, manifest)
    return BatchResult(
        {c.key: manifest["clips"][c.key] for c in clips if c.key in manifest["clips"]},
        failed,
        skipped,
        time.perf_counter() - t0,
        interrupted,
    )


def summary_table(result: BatchResult) -> str:
    """A plain-text table: clip, status, seconds, and the reason of each failure."""
    rows = [("clip", "status", "seconds", "detail")]
    for key, e in result.clips.items():
        detail = e.get("reason", "") if e.get("status") != "done" else e.get("out", "")
        rows.append((key, e.get("status", "?"), f"{e.get('seconds', 0.0):.1f}", detail))
    widths = [max(len(r[k]) for r in rows) for k in range(3)]
    lines = ["  ".join(r[k].ljust(widths[k]) for k in range(3)) + "  " + r[3] for r in rows]
    done = sum(1 for e in result.clips.values() if e.get("status") == "done")
    lines.append(
        f"{done} done, {result.failed} failed, {result.skipped} skipped (already done) "
        f"in {result.seconds:.1f} s"
    )
    return "\n".join(lines) + "\n"
