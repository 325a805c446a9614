"""``rotosynth run`` and ``rotosynth batch``: outputs, resume, failures, Dask, no clobbering."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from pipeline.app.batch import find_clips, run_batch
from pipeline.app.cli import main
from pipeline.app.run import RunOptions
from pipeline.edge.edit import source_times
from pipeline.formats.motion_io import read_motion, write_motion
from pipeline.formats.video import probe_video
from pipeline.render.clip import RenderOptions, render_motion

from .conftest import SAMPLES, standing_motion

SMALL = RenderOptions(width=320, height=180, samples=0, hud=True)


def _batch_input(folder, *, videos: bool):
    """A folder with a good clip, a corrupt file and a video without markers (``videos``),
    or with two motion files and a corrupt video."""
    folder.mkdir(parents=True)
    (folder / "corrupt.mp4").write_bytes((SAMPLES / "walk_clean.mp4").read_bytes()[:4000])
    walk = read_motion(SAMPLES / "walk_clean_motion.csv")
    if videos:
        shutil.copy(SAMPLES / "walk_scuff.mp4", folder / "walk.mp4")
        # a rendered biped carries no coloured markers
        short = walk.frames(0, 40)
        render_motion(short, folder / "plain" / "no_markers.mp4", options=SMALL)
    else:
        write_motion(folder / "a" / "walk.csv", walk.frames(0, 30))
        write_motion(folder / "stand.csv", standing_motion(12))


def test_run_clip_lists_and_protects_its_outputs(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "run_report.json").write_text("{}")
    code = main(["run", str(SAMPLES / "walk_scuff.mp4"), "-o", str(out), "--height-m", "1.8"])
    assert code == 2
    assert (out / "run_report.json").read_text() == "{}"
    assert sorted(p.name for p in out.iterdir()) == ["run_report.json"]
    # no scale, or no such video: exit 2, nothing created
    code = main(["run", str(SAMPLES / "walk_scuff.mp4"), "-o", str(tmp_path / "x")])
    assert code == 2 and not (tmp_path / "x").exists()
    code = main(
        ["run", str(tmp_path / "missing.mp4"), "-o", str(tmp_path / "x"), "--height-m", "1.8"]
    )
    assert code == 2 and not (tmp_path / "x").exists()


def test_source_times_follow_a_retimed_edit():
    walk = read_motion(SAMPLES / "walk_clean_motion.csv")
    edited = walk.with_(source={**walk.source, "edited": {"rate_scale": 2.0}})
    t = source_times(edited, walk)
    np.testing.assert_allclose(t - walk.time_s[0], (walk.time_s - walk.time_s[0]) / 2.0)
    assert np.array_equal(source_times(walk, walk), walk.time_s)


def test_batch_reports_failures_and_resumes(tmp_path, capsys):
    src = tmp_path / "in"
    _batch_input(src, videos=True)
    keys = [c.key for c in find_clips(src, tmp_path / "out")]
    assert keys == ["corrupt.mp4", "plain/no_markers.mp4", "walk.mp4"]
    args = ["batch", str(src), "-o", str(tmp_path / "out"), "-j", "2", "--height-m", "1.8"]
    args += ["--size", "320x180", "--no-compare"]
    assert main(args) == 3
    table = capsys.readouterr().out
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())["clips"]
    assert manifest["walk.mp4"]["status"] == "done"
    assert manifest["corrupt.mp4"]["status"] == "failed"
    assert "not a readable video" in manifest["corrupt.mp4"]["reason"]
    assert "no markers" in manifest["plain/no_markers.mp4"]["reason"]
    assert "1 done, 2 failed" in table
    walk = tmp_path / "out" / "walk"
    assert probe_video(walk / "clip.mp4")["width"] == 320
    report = json.loads((walk / "run_report.json").read_text())
    assert report["stages"]["edit"]["clip"]["min_swing_clearance_m"]["after"] > 0.0
    # an earlier batch is not redone without --resume / --overwrite
    mtime = (walk / "clip.mp4").stat().st_mtime_ns
    assert main(args) == 2
    # --resume skips the finished clip and retries the failed ones
    assert main([*args, "--resume"]) == 3
    assert "1 skipped" in capsys.readouterr().out
    assert (walk / "clip.mp4").stat().st_mtime_ns == mtime
    # a manifest that is no longer JSON: one line naming it, exit 2
    (tmp_path / "out" / "manifest.json").write_text("{not json", encoding="utf-8")
    assert main([*args, "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "manifest.json: malformed JSON batch manifest" in err[0]


def test_batch_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    src = tmp_path / "in"
    _batch_input(src, videos=False)
    options = RunOptions(height_m=1.8, render=SMALL)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        result = run_batch(
            src, tmp_path / "out", options=options, scheduler=cluster.scheduler_address
        )
    assert result.failed == 1
    assert result.clips["corrupt.mp4"]["status"] == "failed"
    for key, name in (("a/walk.csv", "a/walk"), ("stand.csv", "stand")):
        assert result.clips[key]["status"] == "done"
        meta = probe_video(tmp_path / "out" / name / "clip.mp4")
        assert meta["codec"] == "h264" and meta["width"] == 320


def test_batch_without_a_scheduler_says_so(tmp_path, capsys):
    src = tmp_path / "in"
    _batch_input(src, videos=False)
    args = ["batch", str(src), "-o", str(tmp_path / "out"), "--height-m", "1.8"]
    assert main([*args, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Dask scheduler" in err[0]


def test_run_on_a_lab_file(tmp_path):
    from pipeline.exchange import write_bvh

    walk = read_motion(SAMPLES / "walk_scuff_motion.csv")
    write_bvh(tmp_path / "walk.bvh", walk)
    out = tmp_path / "run"
    args = ["run", str(tmp_path / "walk.bvh"), "-o", str(out), "--size", "320x180"]
    # a scale for a lab file is refused, not silently ignored (nothing written)
    assert main([*args, "--height-m", "1.8"]) == 2
    assert not out.exists()
    assert main(args) == 0
    report = json.loads((out / "run_report.json").read_text())
    assert "import" in report["stages"] and "track" not in report["stages"]
    for rel in report["outputs"].values():
        for name in [rel] if isinstance(rel, str) else rel:
            assert (out / name).is_file(), name
    # no source video: the captured motion | the corrected one, frame for frame
    compare = probe_video(out / "compare.mp4")
    assert (compare["width"], compare["height"]) == (320, 180)
    assert compare["frames"] == walk.n_frames
    clip = report["stages"]["edit"]["clip"]
    assert clip["min_swing_clearance_m"]["after"] >= 0.019
    keys = [c.key for c in find_clips(tmp_path, tmp_path / "batch")]
    assert "walk.bvh" in keys


def test_clip_size_follows_the_source_up_to_1920():
    from pipeline.app.run import clip_size

    assert clip_size({"width": 960, "height": 540}) == (960, 540)
    assert clip_size({"width": 641, "height": 361}) == (640, 360)
    assert clip_size({"width": 3840, "height": 2160}) == (1920, 1080)
    assert clip_size({"width": 1080, "height": 1920}) == (1080, 1920)
