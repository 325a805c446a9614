"""A colour group's labels through the whole clip: the best hypotheses of every frame
(scored by :mod:`.structure`) chained by dynamic programming (Viterbi) with a
motion-continuity cost, so one ambiguous frame cannot flip the frames after it; a
frame is *ambiguous* when a differently labelled hypothesis comes within
:data:`AMBIGUOUS_MARGIN` of the best path through it (min-marginals from the forward
and backward passes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .structure import StructureModel, hypotheses, unary_costs

TOP_STATES = 32  # hypotheses per frame kept for the dynamic programme
STEP_CAP = 9.0  # a jump between frames costs at most this
GAP_COST = STEP_CAP / 2  # a marker seen in one of two frames: its track starts or ends
# there unchecked, so appearing for one frame costs as one capped jump
SAME_PLACE_PX = 3.0  # a rival placing every marker within this of the best is no rival
AMBIGUOUS_MARGIN = 4.0
CHUNK_FRAMES = 256


@njit(cache=True, inline="always")
def _move_cost(pos, t, a, b, last, vel, age, inv_step, inv_accel) -> float:
    """The motion cost of going from state ``a`` (frame ``t - 1``) to ``b`` (frame
    ``t``) with ``a``'s memory (see :func:`_viterbi`)."""
    m = pos.shape[2]
    c = 0.0
    for j in range(m):
        u, v = pos[t, b, j, 0], pos[t, b, j, 1]
        now, before = u == u, pos[t - 1, a, j, 0] == pos[t - 1, a, j, 0]
        if inv_step[j] == 0.0 or not (now or before):
            continue
        if not now or last[a, j, 0] != last[a, j, 0]:
            c += GAP_COST  # leaves, or appears with no memory
            continue
        # frames since last seen; a constant velocity's miss grows with
        # the change of velocity over each of them (e (e + 1) / 2 steps)
        e = age[a, j] + 1.0
        z = inv_step[j] / e
        ahead = inv_accel[j] * 2.0 / (e * (e + 1.0))
        if vel[a, j, 0] == vel[a, j, 0] and ahead > z:
            du = u - (last[a, j, 0] + vel[a, j, 0] * e)
            dv = v - (last[a, j, 1] + vel[a, j, 1] * e)
            z = ahead
        else:
            du, dv = u - last[a, j, 0], v - last[a, j, 1]
        miss = min((du * du + dv * dv) * z * z, STEP_CAP)
        # back after a gap: as a new track at the least, more where its
        # memory says it cannot be there
        c += miss if e == 1.0 else max(miss, GAP_COST)
    return c


@njit(cache=True, inline="always")
def _remember(pos, t, b, arg, last, vel, age, new_last, new_vel, new_age) -> None:
    """State ``b``'s memory at frame ``t``, from the best state ``arg`` into it: each
    marker's last position, its velocity there and how many frames ago."""
    m = pos.shape[2]
    for j in range(m):
        u = pos[t, b, j, 0]
        if u == u:
            new_last[b, j] = pos[t, b, j]
            new_age[b, j] = 0
            if last[arg, j, 0] == last[arg, j, 0]:
                e = age[arg, j] + 1.0
                new_vel[b, j, 0] = (u - last[arg, j, 0]) / e
                new_vel[b, j, 1] = (pos[t, b, j, 1] - last[arg, j, 1]) / e
            else:
                new_vel[b, j] = np.nan
        else:
            new_last[b, j] = last[arg, j]
            new_vel[b, j] = vel[arg, j]
            new_age[b, j] = age[arg, j] + 1


@njit(cache=True, inline="always")
def _backward(trans, unary, beta) -> None:
    """``beta``: per frame and state the least cost from it to the clip's end."""
    n, n_states = unary.shape
    for t in range(n - 2, -1, -1):
        for a in range(n_states):
            best = np.inf
            for b in range(n_states):
                c = trans[t, a, b] + unary[t + 1, b] + beta[t + 1, b]
                if c < best:
                    best = c
            beta[t, a] = best


@njit(cache=True)
def _viterbi(unary: np.ndarray, pos: np.ndarray, step_px: np.ndarray, accel_px: np.ndarray):
    """Best path and min-marginals over ``(n, M)`` states with ``(n, M, m, 2)`` positions.

    Each state carries, from the best path into it, each marker's last seen position,
    its velocity there and how many frames ago (the path's memory). A marker seen now
    is predicted from that memory one step ahead, at its last position moved on by its
    velocity for the ``e`` frames since, with the squared miss over ``accel_px`` times
    ``e (e + 1) / 2`` as its cost; where that scale is wider than ``step_px`` times
    ``e`` (long gaps) or there is no velocity yet, its move over the latter (each
    capped at ``STEP_CAP``); back after a gap, no less than ``GAP_COST``. A marker
    that appears with no memory, or leaves, costs ``GAP_COST``. The costs of the forward pass serve the backward one. Returns
    the path ``(n,)`` and the min-marginal cost of every state ``(n, M)`` (best total
    through it).
    """
    n, n_states, m = pos.shape[0], pos.shape[1], pos.shape[2]
    alpha = np.empty((n, n_states))
    beta = np.zeros((n, n_states))
    back = np.zeros((n, n_states), np.int64)
    trans = np.empty((max(n - 1, 1), n_states, n_states), np.float32)
    inv_step, inv_accel = 1.0 / step_px, 1.0 / accel_px
    # the memory of the best path into each state: last position, velocity, age
    last = pos[0].copy()
    vel = np.full((n_states, m, 2), np.nan)
    age = np.zeros((n_states, m), np.int64)
    new_last, new_vel = np.empty_like(last), np.empty_like(vel)
    new_age = np.empty_like(age)
    alpha[0] = unary[0]
    for t in range(1, n):
        for b in range(n_states):
            best, arg = np.inf, 0
            for a in range(n_states):
                c = _move_cost(pos, t, a, b, last, vel, age, inv_step, inv_accel)
                trans[t - 1, a, b] = c
                c += alpha[t - 1, a]
                if c < best:
                    best, arg = c, a
            alpha[t, b] = unary[t, b] + best
            back[t, b] = arg
            _remember(pos, t, b, arg, last, vel, age, new_last, new_vel, new_age)
        last, new_last = new_last, last
        vel, new_vel = new_vel, vel
        age, new_age = new_age, age
    _backward(trans, unary, beta)
    path = np.empty(n, np.int64)
    path[n - 1] = np.argmin(alpha[n - 1])
    for t in range(n - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return path, alpha + beta


@dataclass(frozen=True)
class GroupLabels:
    """The labelling of one group through a clip.

    ``index``: (n_frames, m) int, the blob each marker took (−1 not seen);
    ``cost``: (n_frames,) the chosen hypothesis's structure cost;
    ``margin``: (n_frames,) how much worse the best differently labelled hypothesis is.
    """

    index: np.ndarray
    cost: np.ndarray
    margin: np.ndarray

    @property
    def ambiguous(self) -> np.ndarray:
        return self.margin < AMBIGUOUS_MARGIN


def label_group(
    blobs: np.ndarray,
    names: list[str],
    model: StructureModel,
    *,
    anchors: dict[str, np.ndarray] | None = None,
) -> GroupLabels:
    """Label one colour group through the clip.

    Parameters
    ----------
    blobs : (n_frames, K, 2) float, px; NaN rows pad frames with fewer blobs
    names : the group's marker names
    anchors : name -> (n_frames, 2) float, px; markers labelled before
    """
    anchors = anchors or {}
    n, k = blobs.shape[:2]
    # each frame's blobs packed (seen ones first), mapped back at the end
    packing = np.argsort(~np.isfinite(blobs[..., 0]), axis=1, kind="stable")
    blobs = np.take_along_axis(blobs, packing[..., None], axis=1)
    m = len(names)
    hyp = hypotheses(k, m)
    n_keep = min(TOP_STATES, len(hyp))
    states = np.zeros((n, n_keep), np.int64)
    unary = np.full((n, n_keep), np.inf)
    # frames are scored only on the hypotheses their own blobs allow
    n_blobs = np.isfinite(blobs[..., 0]).sum(axis=1)
    top_index = hyp.max(axis=1)
    for kk in np.unique(n_blobs):
        rows = np.flatnonzero(top_index < kk)
        frames = np.flatnonzero(n_blobs == kk)
        keep = min(n_keep, len(rows))
        for a in range(0, len(frames), CHUNK_FRAMES):
            fr = frames[a : a + CHUNK_FRAMES]
            costs = unary_costs(
                blobs[fr, : max(kk, 1)],
                names,
                model,
                anchors={x: v[fr] for x, v in anchors.items()},
                hyp=hyp[rows],
            )
            top = np.argpartition(costs, keep - 1, axis=1)[:, :keep]
            states[fr, :keep] = rows[top]
            unary[fr, :keep] = np.take_along_axis(costs, top, axis=1)
    step = np.asarray([(model.step_px or {}).get(x, np.inf) for x in names], dtype=float)
    accel = np.asarray([(model.accel_px or {}).get(x, np.inf) for x in names], dtype=float)
    padded = np.concatenate([blobs, np.full((n, 1, 2), np.nan)], axis=1)
    chosen = np.where(hyp < 0, k, hyp)[states]  # (n, M, m)
    pos = np.take_along_axis(padded[:, None, :, :], chosen[..., None], axis=2)
    # unused state slots (fewer hypotheses than slots) are never chosen
    path, marginal = _viterbi(np.where(np.isfinite(unary), unary, 1e12), pos, step, accel)
    best = states[np.arange(n), path]
    index = hyp[best]
    best_total = marginal[np.arange(n), path]
    alt = hyp[states]  # (n, M, m)
    # a rival labels some marker elsewhere: another blob, farther than SAME_PLACE_PX
    # (two blobs of one disc, a streak's lobes, are the same labelling)
    apart = np.linalg.norm(pos - pos[np.arange(n), path][:, None], axis=-1) > SAME_PLACE_PX
    differs = ((alt != index[:, None, :]) & (alt >= 0) & (index[:, None, :] >= 0) & apart).any(
        axis=-1
    )
    differs &= np.isfinite(unary)
    rival = np.where(differs, marginal, np.inf).min(axis=1)
    index = np.where(index >= 0, np.take_along_axis(packing, np.maximum(index, 0), axis=1), -1)
    return GroupLabels(
        index=index,
        cost=unary[np.arange(n), path],
        margin=rival - best_total,
    )
