"""Labelling a clip's detections with marker names (after the whole clip is detected).

Markers of one colour form a group (default: the yellow trunk pair and one group per
leg, so the legs can never swap). Each group is labelled over the whole clip from
the body's rigid structure (:mod:`.structure`): the trunk's group first, the others
with the hip (and shoulder) as anchors. Blobs unlike the clip's discs are set aside
as distractors: far larger than the clip's disc, still while the group's markers are
seen moving, out of a leg's reach of the hip, in the trunk's colour below the legs'
middle, and (before the second pass) off the hue of the discs labelled in the first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import BadInput
from ..core.skeleton import LENGTH_FRACTIONS
from .chain import label_group
from .copies import copy_count, merge_copies
from .distractors import (
    HUE_SPREAD_MIN,
    at_places,
    fixed_places,
    hue_apart,
    off_colour,
    still_blobs,
)
from .handedness import foot_votes, swapped_feet, walking_handedness
from .structure import (
    MAX_BLOBS,
    StructureModel,
    joint_triples,
    prior_lengths_px,
    signed_angle,
    structure_pairs,
)

MAX_AREA_RATIO = 4.0  # a blob over this times the clip's disc area is no disc (a streak
# of three diameters is about 3 times a disc)
DISC_AREA_LOG_TOL = 0.5  # blobs within a factor e^0.5 of the disc area look like discs
REACH_FACTOR = 1.3  # leg markers lie within this times the leg's length of the hip
JOINT_SHARE = 0.95  # of a joint's first-pass angles its range holds ...
JOINT_MARGIN_RAD = np.radians(15.0)  # ... widened by this
MAX_PASSES = 4  # labelling passes at most (two when the first pass's joints hold)
PLACEMENT_FRACTION = 0.015  # of the body's height: how far a disc may sit off its landmark


@dataclass(frozen=True)
class ClipLabels:
    """Labelled detections of a clip.

    ``rows``: (n_frames, n_markers, c) float, the detection (u, v, area, ...) each
    marker took, NaN where not seen; ``ambiguous``: (n_frames, n_markers) bool, a
    differently labelled hypothesis came close; ``cost``: (n_frames, n_markers) the
    structure cost of the frame's labels in the marker's group (squared standard
    deviations); ``margin``: (n_frames, n_markers) how much worse (same units) the
    best differently labelled hypothesis of the group is (inf for tagged markers);
    ``model``: the structure the labels were fitted to;
    ``distractors``: blobs set aside, per group.
    """

    rows: np.ndarray
    ambiguous: np.ndarray
    margin: np.ndarray
    cost: np.ndarray
    model: StructureModel
    distractors: dict


def pad_detections(dets: list[np.ndarray], width: int) -> np.ndarray:
    """Frames of ``(k_t, c)`` detections -> ``(n, K, c)`` with NaN padding."""
    k = max((len(d) for d in dets), default=0)
    out = np.full((len(dets), max(k, 1), width), np.nan)
    for t, d in enumerate(dets):
        if len(d):
            out[t, : len(d)] = d[:, :width]
    return out


def _drop(blobs: np.ndarray, mask: np.ndarray) -> np.ndarray:
    out = blobs.copy()
    out[mask] = np.nan
    return out


def _keep_most_plausible(blobs: np.ndarray, score: np.ndarray) -> np.ndarray:
    """At most ``MAX_BLOBS`` per frame, lowest ``score`` first; NaN rows last."""
    score = np.where(np.isfinite(blobs[..., 0]), score, np.inf)
    order = np.argsort(score, axis=1, kind="stable")[:, :MAX_BLOBS]
    return np.take_along_axis(blobs, order[..., None], axis=1)


def _trunk_length_px(blobs: np.ndarray) -> float | None:
    """The most common distance of near-vertical blob pairs of the trunk's group, of
    like hue (the two discs are one colour, rendered alike: a head, hair or a shirt in
    a near colour pairs with the hip at other hues)."""
    a, b = blobs[:, :, None, :2], blobs[:, None, :, :2]
    du, dv = a[..., 0] - b[..., 0], b[..., 1] - a[..., 1]  # a above b: dv > 0
    upright = (dv > 0) & (np.abs(du) < 0.6 * dv)
    if blobs.shape[-1] >= 5:
        hue = blobs[..., 4]
        upright &= ~(hue_apart(hue[:, :, None], hue[:, None, :]) > HUE_SPREAD_MIN)
    d = np.hypot(du, dv)[upright]
    d = d[np.isfinite(d) & (d > 4)]
    if len(d) < 3:
        return None
    hist, edges = np.histogram(np.log(d), bins=60)
    i = int(np.argmax(hist))
    near = np.abs(np.log(d) - 0.5 * (edges[i] + edges[i + 1])) < 0.1
    return float(np.median(d[near]))


def _refined(model: StructureModel, labelled: dict[str, np.ndarray], fps: float):
    """Lengths, tolerances, handedness and step scales from the clip's own labels."""
    walking = walking_handedness(labelled)
    labelled = swapped_feet(labelled, walking)
    lengths, sigma = dict(model.lengths_px), dict(model.sigma_px)
    for a, b in structure_pairs(list(labelled)):
        d = np.linalg.norm(labelled[a] - labelled[b], axis=-1)
        d = d[np.isfinite(d)]
        if len(d) < 10:
            continue
        med = float(np.median(d))
        mad = float(np.median(np.abs(d - med))) * 1.4826
        lengths[(a, b)] = med
        sigma[(a, b)] = max(1.5 * mad, 0.04 * med, 1.5)
    votes = np.concatenate([foot_votes(labelled, s) for s in ("l", "r")])
    hand = int(np.sign(votes.sum())) if len(votes) and abs(votes.mean()) > 0.5 else 0
    hand = walking or hand
    # the scales of each marker's moves and of its changes of velocity (the miss of a
    # one-step-ahead prediction), from the labels' consecutive frames
    step, accel = {}, {}
    for name, p in labelled.items():
        for scale, order in ((step, 1), (accel, 2)):
            d = np.linalg.norm(np.diff(p, n=order, axis=0), axis=-1)
            d = d[np.isfinite(d)]
            scale[name] = float(np.percentile(d, 90)) * 1.5 + 2.0 if len(d) >= 10 else np.inf
    return StructureModel(
        lengths,
        sigma,
        handedness=hand,
        step_px=step,
        accel_px=accel,
        joint_ranges_rad=_joint_ranges(labelled),
    )


def _narrowed(used: StructureModel, refined: StructureModel) -> bool:
    """Whether a joint's range refined from a pass's labels is narrower than the one
    the pass labelled with by over ``JOINT_MARGIN_RAD`` (its labels then deserve
    another pass)."""
    before, after = used.joint_ranges_rad or {}, refined.joint_ranges_rad or {}
    return any(
        trio not in before or before[trio][1] - half > JOINT_MARGIN_RAD
        for trio, (_, half) in after.items()
    )


def _joint_ranges(labelled: dict[str, np.ndarray]) -> dict:
    """Per joint angle (:func:`.structure.joint_triples`) the range the clip's labels
    keep: centred on their circular median, wide enough for ``JOINT_SHARE`` of them,
    plus ``JOINT_MARGIN_RAD`` (a few first-pass labels are wrong)."""
    out = {}
    for trio in joint_triples(list(labelled)):
        ang = signed_angle(*(labelled[x] for x in trio))
        ang = ang[np.isfinite(ang)]
        if len(ang) < 10:
            continue
        centre = float(np.arctan2(np.median(np.sin(ang)), np.median(np.cos(ang))))
        off = np.abs((ang - centre + np.pi) % (2 * np.pi) - np.pi)
        half = float(np.quantile(off, JOINT_SHARE)) + JOINT_MARGIN_RAD
        if half < np.pi:
            out[trio] = (centre, half)
    return out


def _padded_blobs(dets, groups, order, width: int) -> tuple[dict, float]:
    """Per group ``(n_frames, k, width)`` detections, NaN-padded, each chain of a fast
    disc's sub-frame copies merged into one (:mod:`.copies`), and the clip's disc
    area (px)."""
    # every marker is a disc of one size: the clip's typical blob, over all colours
    # (the median of each colour's median: a floor in one colour cannot sway it)
    medians = [
        np.median(np.concatenate([d[:, 2] for d in dets[g]]))
        for g in order
        if any(len(d) for d in dets[g])
    ]
    disc_area = float(np.median(medians)) if medians else np.nan
    # a fast disc's sub-frame copies, one measurement each (frames with more blobs
    # than the group has markers: copies add blobs)
    disc_px = 2.0 * np.sqrt(disc_area / np.pi)
    crowded = {g: [d for d in dets[g] if len(d) > len(groups[g])] for g in order}
    copies = copy_count([d for g in order for d in crowded[g]], disc_px=disc_px)
    padded = {
        g: pad_detections(
            [
                merge_copies(d, disc_px=disc_px, copies=copies)
                if copies and len(d) > len(groups[g])
                else d
                for d in dets[g]
            ],
            width,
        )
        for g in order
    }
    return padded, disc_area


def _without_distractors(padded: dict, groups, order, fps: float, disc_area: float):
    """Per group the blobs left when those unlike the clip's discs are set aside (far
    larger, fixed while the markers move, in the trunk's colour below the legs'
    middle), how many were set aside, and the trunk's group (None without one)."""
    blobs, distractors = {}, {}
    for g in order:
        b = padded[g]
        area = b[..., 2]
        big = area > MAX_AREA_RATIO * disc_area
        # a fixed object: still while the group's own markers are all seen moving
        # (a standing leg is still too, with no moving blobs to take its place)
        still = still_blobs(b, fps=fps)
        moving = (np.isfinite(b[..., 0]) & ~still & ~big).sum(axis=1) >= len(groups[g])
        # ... and at that place in every frame, also where the markers are not seen
        drop = big | at_places(b, fixed_places(b, still & moving[:, None]))
        distractors[g] = int(drop.sum())
        blobs[g] = _drop(b, drop)
    tg = next((g for g in order if {"shoulder", "hip"} <= set(groups[g])), None)
    legs = [g for g in order if not {"shoulder", "hip"} & set(groups[g])]
    if tg is not None and legs:
        # the shoulder and hip stand above the legs' middle (a floor in the trunk's
        # colour lies below it)
        leg_v = np.concatenate([blobs[g][..., 1] for g in legs], axis=1)
        seen_legs = np.isfinite(leg_v).any(axis=1)
        middle = np.full(len(leg_v), np.inf)
        middle[seen_legs] = np.nanmedian(leg_v[seen_legs], axis=1)
        low = blobs[tg][..., 1] > middle[:, None]
        distractors[tg] += int(low.sum())
        blobs[tg] = _drop(blobs[tg], low)
    return blobs, distractors, tg


def _first_model(blobs: dict, tg, rows: np.ndarray, markers, disc_area: float):
    """The first pass's structure, from body proportions scaled by the trunk's length
    (its disc-like blobs, else the tagged shoulder and hip), with wide tolerances, and
    the reach of a leg's markers from the hip, px."""
    # the trunk's length sets the scale of the first pass
    if tg is not None:
        disc_like = np.abs(np.log(blobs[tg][..., 2] / disc_area)) < DISC_AREA_LOG_TOL
        trunk_px = _trunk_length_px(_drop(blobs[tg], ~disc_like))
    else:
        s, h = (rows[:, markers.index(m), :2] for m in ("shoulder", "hip"))
        d = np.linalg.norm(s - h, axis=-1)
        trunk_px = float(np.nanmedian(d)) if np.isfinite(d).any() else None
    if trunk_px is None:
        raise BadInput("the trunk's markers (shoulder above hip) are not found in the clip")
    prior = prior_lengths_px(trunk_px)
    # wide first tolerances: body proportions vary, and markers sit off their landmarks
    placement_px = PLACEMENT_FRACTION * trunk_px / LENGTH_FRACTIONS["trunk"]
    model = StructureModel(prior, {p: 0.2 * v + 2.0 + placement_px for p, v in prior.items()})
    reach = REACH_FACTOR * sum(
        prior[p] for p in (("hip", "knee_l"), ("knee_l", "ankle_l"), ("heel_l", "toe_l"))
    )
    return model, reach


def _labelled(b: np.ndarray, names, model: StructureModel, anchors: dict, reach: float):
    """One group's blobs ``(n, k, c)`` labelled (:func:`.chain.label_group`) among its
    most plausible ones (a leg's: nearest the hip, within ``reach``; the trunk's: of
    the usual size): the detections each marker took, ``(n, len(names), c)``, NaN
    where not seen, and the labels."""
    hip = anchors.get("hip")
    if hip is not None and not {"hip", "shoulder"} & set(names):
        d = np.linalg.norm(b[..., :2] - hip[:, None, :], axis=-1)
        b = _drop(b, d > reach)
        score = d
    else:
        area = b[..., 2]
        score = np.abs(np.log(area / np.nanmedian(area)))
    b = _keep_most_plausible(b, score)
    labels = label_group(b[..., :2], names, model, anchors=anchors)
    picked = np.take_along_axis(
        b, np.maximum(labels.index, 0)[..., None].repeat(b.shape[-1], -1), axis=1
    )
    picked[labels.index < 0] = np.nan
    return picked, labels


def label_clip(
    dets: dict[str, list[np.ndarray]],
    groups: dict[str, list[str]],
    *,
    markers: tuple[str, ...],
    fps: float,
    known: np.ndarray | None = None,
) -> ClipLabels:
    """Label every colour group of a clip.

    Parameters
    ----------
    dets : group key -> per frame ``(k_t, c)`` detections (u, v, area, ...)
    groups : group key -> its marker names
    markers : every marker name, the order of the output
    known : (n_frames, n_markers, c) float; markers found otherwise (tags), NaN else
    """
    width = max((d.shape[1] for frames in dets.values() for d in frames), default=3)
    n = len(next(iter(dets.values()))) if dets else len(known)
    rows = np.full((n, len(markers), width), np.nan)
    if known is not None:
        rows[..., : known.shape[-1]] = known
    order = sorted(groups, key=lambda g: not ({"hip", "shoulder"} & set(groups[g])))
    padded, disc_area = _padded_blobs(dets, groups, order, width)
    blobs, distractors, tg = _without_distractors(padded, groups, order, fps, disc_area)
    model, reach = _first_model(blobs, tg, rows, markers, disc_area)
    ambiguous = np.zeros((n, len(markers)), bool)
    margin = np.full((n, len(markers)), np.inf)
    cost = np.zeros((n, len(markers)))
    # first with body proportions, then the clip's lengths; again while the joints'
    # ranges narrow (a first pass with many wrong labels leaves them wide open)
    for n_pass in range(MAX_PASSES):
        out = rows.copy()
        for g in order:
            names = groups[g]
            cols = [markers.index(x) for x in names]
            anchors = {
                m: out[:, i, :2]
                for i, m in enumerate(markers)
                if m not in names and np.isfinite(out[:, i, 0]).any()
            }
            picked, labels = _labelled(blobs[g], names, model, anchors, reach)
            out[:, cols] = picked
            ambiguous[:, cols] = labels.ambiguous[:, None]
            margin[:, cols] = labels.margin[:, None]
            cost[:, cols] = labels.cost[:, None]
        labelled = {m: out[:, i, :2] for i, m in enumerate(markers)}
        used, model = model, _refined(model, labelled, fps)
        if n_pass > 0:
            if not _narrowed(used, model):
                break
            continue
        # the clip's own rendering of each colour, from the discs labelled so far
        for g in order:
            cols = [markers.index(x) for x in groups[g]]
            off = off_colour(blobs[g], out[:, cols])
            distractors[g] += int(off.sum())
            blobs[g] = _drop(blobs[g], off)
    return ClipLabels(
        rows=out,
        ambiguous=ambiguous,
        margin=margin,
        cost=cost,
        model=model,
        distractors=distractors,
    )
