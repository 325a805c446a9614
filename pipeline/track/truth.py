"""A ``rotosynth track`` output against the virtual camera's truth (``rotosynth film``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..formats.markers_io import FILLED, MEASURED, read_markers
from ..formats.motion_io import read_motion

IDENTITY_MARGIN_PX = 3.0  # a point this much nearer another marker's truth is mislabelled


def score_against_film(video: str | os.PathLike, out_dir: str | os.PathLike) -> dict:
    """Figures of a track output in ``out_dir`` against the truth filmed with ``video``.

    ``measured``: the share of visible discs (truth ``ok = 1``) reported measured;
    ``rms`` / ``p99``: their error, px; ``identity_frames``: frames where a reported
    marker lies nearer another marker's truth than its own (by ``IDENTITY_MARGIN_PX``);
    ``filled``: gap-filled RMS, px; ``angle``: the worst segment's RMS, deg;
    ``length``: the worst relative segment-length error; ``event_frames``: the worst
    heel-strike / toe-off error, frames (events over 0.1 s inside the tracked motion's
    span, the frames with the whole body in view).
    """
    stem = str(video)[:-4]
    out = Path(out_dir)
    truth, got = read_markers(f"{stem}_truth.csv"), read_markers(out / "markers.csv")
    err = np.linalg.norm(got.uv_px - truth.uv_px, axis=-1)
    seen = truth.status == MEASURED
    vis = seen & (got.status == MEASURED)
    filled = got.status == FILLED
    d_all = np.linalg.norm(got.uv_px[:, :, None] - truth.uv_px[:, None], axis=-1)
    n_m = d_all.shape[1]
    own = d_all[:, np.arange(n_m), np.arange(n_m)]
    d_all[:, np.arange(n_m), np.arange(n_m)] = np.inf
    swapped = np.nanmin(d_all, axis=2) + IDENTITY_MARGIN_PX < own
    m, t = read_motion(out / "motion.csv"), read_motion(f"{stem}_motion.csv")
    # the tracked motion spans the frames with the whole body in view: the truth's same
    same = np.clip(np.searchsorted(t.time_s, m.time_s - 1e-6), 0, t.n_frames - 1)
    d = (np.degrees(m.angles_rad - t.angles_rad[same]) + 180) % 360 - 180
    lengths = max(
        abs(m.skeleton.length(s) / t.skeleton.length(s) - 1) for s in m.skeleton.segment_lengths_m
    )
    worst_event = 0.0
    for key, times in t.events.items():
        inside = [x for x in times if m.time_s[0] + 0.1 < x < m.time_s[-1] - 0.1]
        found = np.asarray(m.events.get(key, []))
        for x in inside:
            worst_event = max(
                worst_event, float(np.min(np.abs(found - x))) * m.fps if found.size else np.inf
            )
    return {
        "measured": float(vis.sum() / max(seen.sum(), 1)),
        "rms": float(np.sqrt(np.mean(err[vis] ** 2))) if vis.any() else np.inf,
        "p99": float(np.percentile(err[vis], 99)) if vis.any() else np.inf,
        "identity_frames": int(swapped.any(axis=1).sum()),
        "filled": float(np.sqrt(np.mean(err[filled] ** 2))) if filled.any() else 0.0,
        "angle": float(np.sqrt(np.mean(d**2, axis=0)).max()),
        "length": lengths,
        "event_frames": worst_event,
    }
