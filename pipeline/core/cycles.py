"""Gait cycles of a contact record: its changes moved to given event times (a lab
file's own), and the share of the cycle spent in double support, from the contact or
from the events alone."""

from __future__ import annotations

import itertools

import numpy as np

from .skeleton import SIDES


def contact_with_events(
    contact: np.ndarray,
    events: dict[str, list[float]],
    time_s: np.ndarray,
    *,
    max_shift_s: float,
) -> tuple[np.ndarray, list[tuple[str, float]]]:
    """Per-foot contact with its onsets and ends moved to given event times.

    Each given heel strike (toe off) moves the nearest contact onset (end) of its side
    within ``max_shift_s`` to its frame; the other transitions stay (a lab's files
    often mark only the events near their force plates). Returns the contact,
    ``(n_frames, 2)`` int8, and the given events no transition was found near.

    Parameters
    ----------
    contact : (n_frames, 2) int
    events : ``heel_strike_l`` ... ``toe_off_r`` -> times, s
    time_s : (n_frames,) float, s
    """
    t = np.asarray(time_s, float)
    out = np.asarray(contact).astype(np.int8).copy()
    unmatched = []
    for i, side in enumerate(SIDES):
        for kind, onset in (("heel_strike", 1), ("toe_off", -1)):
            for when in events.get(f"{kind}_{side}", []):
                edges = np.flatnonzero(np.diff(out[:, i].astype(int)) == onset) + 1
                if edges.size == 0 or np.min(np.abs(t[edges] - when)) > max_shift_s:
                    unmatched.append((f"{kind}_{side}", float(when)))
                    continue
                d = int(edges[np.argmin(np.abs(t[edges] - when))])
                k = int(np.argmin(np.abs(t - when)))
                # the frames between the event (k) and the detected change (d) take the
                # state after the change if the event comes first, else the one before
                after = 1 if onset == 1 else 0
                out[min(d, k) : max(d, k), i] = after if k < d else 1 - after
    return out, unmatched


def double_support_fraction(
    contact: np.ndarray, events: dict[str, list[float]], time_s: np.ndarray
) -> float | None:
    """The share of whole gait cycles spent with both feet down.

    Over the frames from a side's first heel strike to its last (the side with more
    cycles); None without two heel strikes of one side.

    Parameters
    ----------
    contact : (n_frames, 2) int
    events : ``heel_strike_l`` ... -> times, s
    time_s : (n_frames,) float, s
    """
    strikes = max((events.get(f"heel_strike_{s}", []) for s in SIDES), key=len)
    if len(strikes) < 2:
        return None
    a, b = np.searchsorted(time_s, [strikes[0] - 1e-9, strikes[-1] - 1e-9])
    return float(np.mean(np.asarray(contact)[a:b].sum(axis=1) == 2))


def events_double_support(events: dict[str, list[float]]) -> float | None:
    """The share of the gait cycle in double support that the events alone give.

    Over every whole cycle the events bound (a heel strike to the next of the same
    side, with the other side's toe off, its heel strike and this side's toe off in
    that order inside it): the two double-support spans (the strike to the other
    foot's toe off, and the other foot's strike to this one's toe off) summed over all
    such cycles of both sides, over their summed length; None without one.

    Parameters
    ----------
    events : ``heel_strike_l`` ... ``toe_off_r`` -> times, s
    """
    ds_s = cycle_s = 0.0
    for side, other in zip(SIDES, SIDES[::-1], strict=True):
        strikes = sorted(events.get(f"heel_strike_{side}", []))
        for a, b in itertools.pairwise(strikes):
            off_other = _first_between(events.get(f"toe_off_{other}", []), a, b)
            on_other = _first_between(events.get(f"heel_strike_{other}", []), off_other, b)
            off_self = _first_between(events.get(f"toe_off_{side}", []), on_other, b)
            if off_self is None:
                continue
            ds_s += (off_other - a) + (off_self - on_other)
            cycle_s += b - a
    return ds_s / cycle_s if cycle_s > 0 else None


def _first_between(times: list[float], a: float | None, b: float) -> float | None:
    """The first of ``times`` after ``a`` and before ``b`` (None if none, or ``a`` None)."""
    if a is None:
        return None
    inside = [x for x in sorted(times) if a < x < b]
    return inside[0] if inside else None
