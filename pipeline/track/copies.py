"""A fast disc's sub-frame copies merged into one measurement at mid-exposure.

Cameras that build an exposure from sub-frames (and strobed or flickering light)
show a fast disc as a row of faint copies, equally spaced along its motion, instead
of one streak; where the copies overlap, detection bridges them into one core, but
copies a gap apart come out as separate blobs, and the tracker would take one end
copy for the marker (a third of the streak off). The copies of one frame share
their spacing: every disc of a rigid, translating body part (the foot's three) is
displaced alike from one sub-frame to the next. So a displacement that links two
or more pairs of like-sized blobs of one colour in a frame is a sub-frame step, and
each chain of blobs linked by it is one disc whose centre is the chain's mean.
"""

from __future__ import annotations

import numpy as np

LINK_MIN = 0.6  # of the disc diameter: closer copies overlap and are bridged already
LINK_MAX = 3.0  # of the disc diameter: no sub-frame step is longer than this
STEP_TOL = 0.4  # of the step: rotation makes each disc's step differ a little
AREA_RATIO = 3.0  # copies of one disc have like areas (a copy half hidden: half)
MIN_SUPPORT = 2  # links that must share a step (two discs, or a disc of three copies)
DUPLICATE = 0.5  # of the disc diameter: a blob this near a copy is that copy
MIN_COPIES = 3  # two like blobs a step apart may be two discs; three in a row are copies
REGULAR_SHARE = 0.3  # of a clip's chains that must have its copy count
IRREGULAR_SHARE = 0.1  # of a clip's chains that may be longer
MAX_ROUNDS = 3  # steps looked for per frame (the knee and the foot move differently)


def copy_count(frames: list[np.ndarray], *, disc_px: float) -> int | None:
    """The clip's number of sub-frame copies per disc, or None where the clip shows no
    regular copies: the longest chain length (:func:`merge_copies`), at least
    ``MIN_COPIES``, that ``REGULAR_SHARE`` of the frames' chains have, with at most
    ``IRREGULAR_SHARE`` longer (chains cut short by a hidden or faint copy are
    common; copies that overlap, bridged into streaks of any length, or chains that
    run from one disc's copies into the next disc's, are not regular).

    ``frames``: per frame ``(k, c)`` detections of one colour (or of several colours,
    one list after the other)."""
    lengths = []
    for rows in frames:
        if len(rows) >= 3 and np.isfinite(disc_px):
            free = np.ones(len(rows), bool)
            lengths += [len(c) for c in _chains(np.asarray(rows, float), free, disc_px)]
    if not lengths:
        return None
    lengths = np.asarray(lengths)
    for n in range(lengths.max(), MIN_COPIES - 1, -1):
        if (lengths == n).mean() >= REGULAR_SHARE and (lengths > n).mean() <= IRREGULAR_SHARE:
            return int(n)
    return None


def merge_copies(rows: np.ndarray, *, disc_px: float, copies: int | None = None) -> np.ndarray:
    """One frame's blobs of one colour with each chain of sub-frame copies merged.

    Parameters
    ----------
    rows : (k, c) float, the detections (u, v px, core area px, peak membership, hue)
    disc_px : the clip's disc diameter, px
    copies : merge only chains of at most this many copies (the clip's
        :func:`copy_count`): a longer one runs into another disc's copies (a shorter
        one lost a faint copy; its mean is still nearer mid-exposure than an end copy)

    Returns
    -------
    (k', c) float, k' <= k: unlinked blobs unchanged; a chain becomes one row at its
    mean position, with its copies' median area (each copy is a whole
    disc), their highest peak and mean hue.
    """
    rows = np.asarray(rows, dtype=float)
    if len(rows) < 3 or not np.isfinite(disc_px):
        return rows
    free = np.ones(len(rows), bool)
    merged = []
    for _ in range(MAX_ROUNDS):
        chains = [c for c in _chains(rows, free, disc_px) if copies is None or len(c) <= copies]
        if not chains:  # (the chains left as too long would be found again)
            break
        for chain in chains:
            merged.append(_merged(rows[chain]))
            free[chain] = False
            # a copy seen twice (two candidates of one disc) goes with its chain
            near = np.linalg.norm(rows[:, None, :2] - rows[chain][None, :, :2], axis=-1)
            free &= near.min(axis=1) > DUPLICATE * disc_px
    if not merged:
        return rows
    return np.concatenate([rows[free], np.asarray(merged)], axis=0)


def _chains(rows: np.ndarray, free: np.ndarray, disc_px: float) -> list[np.ndarray]:
    """Chains of free blobs linked by the frame's most shared step (none if no step is
    shared by ``MIN_SUPPORT`` links)."""
    idx = np.flatnonzero(free)
    if len(idx) < 3:
        return []
    p, area = rows[idx, :2], rows[idx, 2]
    d = p[None, :, :] - p[:, None, :]  # d[i, j] = p[j] - p[i]
    dist = np.linalg.norm(d, axis=-1)
    ratio = np.maximum(area[:, None], area[None, :]) / np.minimum(area[:, None], area[None, :])
    # each link once, pointing towards +u (a step and its reverse are one step)
    forward = (d[..., 0] > 0) | ((d[..., 0] == 0) & (d[..., 1] > 0))
    ok = (
        forward
        & (dist >= LINK_MIN * disc_px)
        & (dist <= LINK_MAX * disc_px)
        & (ratio <= AREA_RATIO)
    )
    a, b = np.nonzero(ok)
    if len(a) < MIN_SUPPORT:
        return []
    steps = d[a, b]
    tol = np.maximum(STEP_TOL * np.linalg.norm(steps, axis=-1), 1.5)
    near = np.linalg.norm(steps[:, None] - steps[None], axis=-1) <= tol[:, None]
    # how many links share each link's step (itself included)
    support = near.sum(axis=1)
    best = int(np.argmax(support))
    if support[best] < MIN_SUPPORT:
        return []
    step = steps[near[best]].mean(axis=0)
    tol_b = max(STEP_TOL * float(np.linalg.norm(step)), 1.5)
    # each blob's successor: the free blob one step ahead (the nearest, if several)
    miss = np.linalg.norm(p[None, :, :] - (p[:, None, :] + step), axis=-1)
    miss = np.where(ok | ok.T, miss, np.inf)
    nxt = np.full(len(idx), -1)
    taken = np.zeros(len(idx), bool)
    for i in np.argsort(miss.min(axis=1)):
        j = int(np.argmin(miss[i]))
        if miss[i, j] <= tol_b and not taken[j] and j != i:
            nxt[i], taken[j] = j, True
    chains = []
    for start in np.flatnonzero((nxt >= 0) & ~taken):
        chain = [start]
        while nxt[chain[-1]] >= 0 and len(chain) <= len(idx):
            chain.append(nxt[chain[-1]])
        chains.append(idx[np.asarray(chain)])
    linked = sum(len(c) - 1 for c in chains)
    return chains if linked >= MIN_SUPPORT else []


def _merged(copies: np.ndarray) -> np.ndarray:
    """One row for a chain of copies (see :func:`merge_copies`)."""
    row = copies[0].copy()
    # the copies are exposed alike: mid-exposure is their plain mean
    row[:2] = copies[:, :2].mean(axis=0)
    row[2] = np.median(copies[:, 2])
    if copies.shape[1] > 3:
        row[3] = copies[:, 3].max()
    if copies.shape[1] > 4:
        ang = np.radians(2.0 * copies[:, 4])
        row[4] = (np.degrees(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) % 360.0) / 2.0
    return row
