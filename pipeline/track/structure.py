"""Marker labels from the body's rigid structure, decided over the whole clip.

Per colour group and frame, every assignment of the frame's blobs to the group's
markers ("not seen" allowed for any marker) is scored by how well it fits the body:
the segment lengths (shoulder–hip, hip–knee, knee–ankle and the rigid ankle–heel–toe
triangle), the triangle's handedness in the walking direction and the trunk's
uprightness; markers of groups labelled before (the hip, for the knees) enter
through their lengths to this group's (:func:`unary_costs`). :mod:`.chain` chains
the best hypotheses of every frame through the clip.

Lengths start from body proportions scaled by the trunk (Winter's fractions) with
wide tolerances and are then re-estimated from the clip's own labels (median, MAD);
a second pass labels with them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from itertools import combinations, permutations

import numpy as np
from numba import njit

from ..core.skeleton import ANKLE_ALONG_FOOT_FRACTION, ANKLE_HEIGHT_FRACTION, LENGTH_FRACTIONS

MAX_BLOBS = 7  # blobs per group and frame considered (the most plausible ones)
MISS_COST = 6.0  # a marker reported "not seen" (in squared standard deviations)
PAIR_BONUS = 2.0  # what a segment length that holds is worth against one unchecked
TERM_CAP = 16.0  # a violated length costs at most this (robust to one bad blob)
LEAST_REACH = 0.65  # of the straight leg: the hip's least distance to a foot marker


def side(name: str) -> str:
    return name.split("_")[1] if "_" in name else ""


def structure_pairs(names) -> list[tuple[str, str]]:
    """The rigid pairs among ``names``: each segment's two markers and the foot triangle."""
    have = set(names)
    pairs = [("shoulder", "hip")]
    for s in ("l", "r"):
        pairs += [
            ("hip", f"knee_{s}"),
            (f"knee_{s}", f"ankle_{s}"),
            (f"ankle_{s}", f"heel_{s}"),
            (f"ankle_{s}", f"toe_{s}"),
            (f"heel_{s}", f"toe_{s}"),
        ]
    return [(a, b) for a, b in pairs if a in have and b in have]


def prior_lengths_px(trunk_px: float) -> dict[tuple[str, str], float]:
    """Pair lengths from body proportions, scaled so that shoulder–hip is ``trunk_px``."""
    unit = trunk_px / LENGTH_FRACTIONS["trunk"]  # px per body height
    foot = LENGTH_FRACTIONS["foot"] * unit
    ankle_x = ANKLE_ALONG_FOOT_FRACTION * foot
    ankle_y = ANKLE_HEIGHT_FRACTION * unit
    out = {("shoulder", "hip"): trunk_px}
    for s in ("l", "r"):
        out[("hip", f"knee_{s}")] = LENGTH_FRACTIONS["thigh"] * unit
        out[(f"knee_{s}", f"ankle_{s}")] = LENGTH_FRACTIONS["shank"] * unit
        out[(f"ankle_{s}", f"heel_{s}")] = float(np.hypot(ankle_x, ankle_y))
        out[(f"ankle_{s}", f"toe_{s}")] = float(np.hypot(foot - ankle_x, ankle_y))
        out[(f"heel_{s}", f"toe_{s}")] = foot
    return out


@dataclass(frozen=True)
class StructureModel:
    """What the labelling knows of the body in the image.

    ``lengths_px`` / ``sigma_px``: per marker pair, its distance and tolerance;
    ``handedness``: the sign of ``(toe − heel) × (ankle − heel)`` in image
    coordinates (−1 walking towards +u, +1 towards −u, 0 not yet known);
    ``step_px``: per marker name, the scale of its frame-to-frame motion;
    ``accel_px``: per marker name, the scale of its miss from a one-step-ahead
    prediction (its frame-to-frame change of velocity);
    ``joint_ranges_rad``: per ``(vertex, a, b)`` the range ``(centre, half_width)`` of
    the signed image angle from ``a − vertex`` to ``b − vertex`` that the clip's joints
    keep (the knee between hip and ankle, the ankle between knee and heel or toe).
    """

    lengths_px: dict
    sigma_px: dict
    handedness: int = 0
    step_px: dict | None = None
    accel_px: dict | None = None
    upright_tol_rad: float = 0.5
    joint_ranges_rad: dict | None = None

    def least_distances_px(self) -> dict[tuple[str, str], float]:
        """Pairs that never come closer than this: the hip and a leg's ankle, heel and
        toe (a walking knee bends less than 90 deg, so the hip–ankle distance stays
        over 0.65 of the straight leg's)."""
        out = {}
        for s in ("l", "r"):
            thigh = self.lengths_px.get(("hip", f"knee_{s}"))
            shank = self.lengths_px.get((f"knee_{s}", f"ankle_{s}"))
            if thigh and shank:
                for p in ("ankle", "heel", "toe"):
                    out[("hip", f"{p}_{s}")] = LEAST_REACH * (thigh + shank)
        return out


@cache
def hypotheses(n_blobs: int, n_markers: int) -> np.ndarray:
    """Every injective assignment of up to ``n_blobs`` blobs to ``n_markers`` markers.

    Returns ``(h, n_markers)`` int, a blob index per marker or −1 (not seen).
    """
    rows = []
    options = list(range(n_blobs))
    for n_seen in range(n_markers + 1):
        for seen in combinations(range(n_markers), n_seen):
            for blobs in permutations(options, n_seen):
                row = [-1] * n_markers
                for j, b in zip(seen, blobs, strict=True):
                    row[j] = b
                rows.append(row)
    return np.asarray(rows, dtype=np.int64).reshape(-1, n_markers)


LENGTH, LEAST, UPRIGHT, HANDED, JOINT = 0, 1, 2, 3, 4  # kinds of structure term
JOINT_SCALE_RAD = np.radians(5.0)  # a joint angle this far out of its range costs 1
JOINTS = (("knee", "hip", "ankle"), ("ankle", "knee", "heel"), ("ankle", "knee", "toe"))


def joint_triples(names) -> list[tuple[str, str, str]]:
    """The ``(vertex, a, b)`` joint angles among ``names``, per leg."""
    have = set(names)
    out = []
    for s in ("l", "r"):
        for v, a, b in JOINTS:
            trio = tuple(x if x == "hip" else f"{x}_{s}" for x in (v, a, b))
            if set(trio) <= have:
                out.append(trio)
    return out


def signed_angle(vertex: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(..., 2)`` points -> the signed angle from ``a − vertex`` to ``b − vertex``, rad."""
    pa, pb = a - vertex, b - vertex
    cross = pa[..., 0] * pb[..., 1] - pa[..., 1] * pb[..., 0]
    return np.arctan2(cross, (pa * pb).sum(axis=-1))


def structure_terms(
    names: list[str], anchor_names: list[str], model: StructureModel
) -> tuple[np.ndarray, np.ndarray]:
    """The terms scoring a group: ``(T, 4)`` int (kind and up to three points: the
    group's markers ``0..m-1``, then the anchors) and ``(T, 2)`` float parameters
    (length and tolerance; tolerance; handedness sign)."""
    index = {n: j for j, n in enumerate(names)}
    index.update({n: len(names) + j for j, n in enumerate(anchor_names) if n not in index})
    own = set(names)
    terms, params = [], []
    for a, b in structure_pairs(list(index)):
        if {a, b} & own:
            terms.append((LENGTH, index[a], index[b], -1))
            params.append((model.lengths_px[(a, b)], model.sigma_px[(a, b)]))
    for (a, b), least in model.least_distances_px().items():
        if a in index and b in index and {a, b} & own:
            terms.append((LEAST, index[a], index[b], -1))
            params.append((least, model.sigma_px[("hip", f"knee_{side(b)}")]))
    if {"shoulder", "hip"} <= set(index) and {"shoulder", "hip"} & own:
        terms.append((UPRIGHT, index["shoulder"], index["hip"], -1))
        params.append((0.0, model.upright_tol_rad))
    for trio, (centre, half) in (model.joint_ranges_rad or {}).items():
        if set(trio) <= set(index) and set(trio) & own:
            terms.append((JOINT, *(index[x] for x in trio)))
            params.append((centre, half))
    if model.handedness:
        for s in ("l", "r"):
            trio = (f"heel_{s}", f"toe_{s}", f"ankle_{s}")
            if set(trio) <= set(index) and set(trio) & own:
                terms.append((HANDED, *(index[x] for x in trio)))
                params.append((float(model.handedness), 0.0))
    return np.asarray(terms, np.int64).reshape(-1, 4), np.asarray(params, float).reshape(-1, 2)


@njit(cache=True)
def _unary_kernel(joint_scale, blobs, anchors, hyp, terms, params, miss_cost, cap, pair_bonus):
    """``(f, h)`` structure costs; see :func:`unary_costs` and :func:`structure_terms`."""
    n, h, m = blobs.shape[0], hyp.shape[0], hyp.shape[1]
    out = np.empty((n, h))
    pts = np.empty((m + anchors.shape[1], 2))  # the group's markers, then the anchors
    for t in range(n):
        for a in range(anchors.shape[1]):
            pts[m + a, 0] = anchors[t, a, 0]
            pts[m + a, 1] = anchors[t, a, 1]
        for i in range(h):
            cost = 0.0
            for j in range(m):
                b = hyp[i, j]
                if b < 0:
                    cost += miss_cost
                    pts[j, 0] = np.nan
                    pts[j, 1] = np.nan
                else:
                    pts[j, 0] = blobs[t, b, 0]
                    pts[j, 1] = blobs[t, b, 1]
                    if blobs[t, b, 0] != blobs[t, b, 0]:
                        cost = np.inf
            for k in range(terms.shape[0]):
                kind, p, q = terms[k, 0], terms[k, 1], terms[k, 2]
                au, av, bu, bv = pts[p, 0], pts[p, 1], pts[q, 0], pts[q, 1]
                if au != au or bu != bu:
                    continue
                if kind == LENGTH:
                    # a length that holds verifies the pair: it scores below a pair
                    # left unchecked (so a blob at a marker's place on the body wins
                    # over the same blob taken for a marker it constrains nothing of)
                    d = np.sqrt((au - bu) ** 2 + (av - bv) ** 2)
                    z = (d - params[k, 0]) / params[k, 1]
                    cost += min(z * z, cap) - pair_bonus
                elif kind == LEAST:
                    d = np.sqrt((au - bu) ** 2 + (av - bv) ** 2)
                    z = max(params[k, 0] - d, 0.0) / params[k, 1]
                    cost += min(z * z, cap)
                elif kind == JOINT:
                    # p: the vertex, q and r: the two ends; the angle from q to r
                    r = terms[k, 3]
                    cu, cv = pts[r, 0], pts[r, 1]
                    if cu != cu:
                        continue
                    qa_u, qa_v, qb_u, qb_v = bu - au, bv - av, cu - au, cv - av
                    ang = np.arctan2(qa_u * qb_v - qa_v * qb_u, qa_u * qb_u + qa_v * qb_v)
                    off = (ang - params[k, 0] + np.pi) % (2.0 * np.pi) - np.pi
                    out_of = max(abs(off) - params[k, 1], 0.0)
                    z = out_of / joint_scale
                    cost += min(z * z, cap)
                elif kind == UPRIGHT:
                    # p: shoulder, q: hip; image v grows downwards
                    z = np.arctan2(abs(au - bu), bv - av) / params[k, 1]
                    cost += min(z * z, cap)
                else:
                    r = terms[k, 3]
                    cu, cv = pts[r, 0], pts[r, 1]
                    if cu != cu:
                        continue
                    cross = (bu - au) * (cv - av) - (bv - av) * (cu - au)
                    if cross * params[k, 0] < 0.0:
                        cost += cap
            out[t, i] = cost
    return out


def unary_costs(
    blobs: np.ndarray,
    names: list[str],
    model: StructureModel,
    *,
    anchors: dict[str, np.ndarray],
    hyp: np.ndarray,
) -> np.ndarray:
    """Structure cost of every hypothesis in every frame.

    Parameters
    ----------
    blobs : (f, K, 2) float, px; NaN rows pad frames with fewer blobs
    anchors : name -> (f, 2) float, px; markers labelled before (NaN unseen)
    hyp : (h, m) int, from :func:`hypotheses`

    Returns
    -------
    (f, h) float, squared standard deviations; ``inf`` where a hypothesis uses a
    padding row.
    """
    anchor_names = [a for a in anchors if a not in names]
    terms, params = structure_terms(names, anchor_names, model)
    stacked = (
        np.stack([anchors[a] for a in anchor_names], axis=1)
        if anchor_names
        else np.zeros((len(blobs), 0, 2))
    )
    return _unary_kernel(
        JOINT_SCALE_RAD,
        np.ascontiguousarray(blobs, dtype=float),
        np.ascontiguousarray(stacked, dtype=float),
        np.ascontiguousarray(hyp),
        terms,
        params,
        MISS_COST,
        TERM_CAP,
        PAIR_BONUS,
    )
