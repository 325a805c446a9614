"""What the studio's plots show, as arrays: angles before / after, the swing soles'
clearance, and ``Δu`` against its bounds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.core.motion import Motion
from pipeline.core.skeleton import SEGMENTS, SIDES

LEG_DOFS = tuple(s for s in SEGMENTS if s != "trunk")


@dataclass(frozen=True, eq=False)
class PlotData:
    """One edit's plots, frame for frame with the captured motion (before re-timing).

    Attributes
    ----------
    time_s : (n,) float, s
    before_deg, after_deg : (n, 7) float, deg
        Segment angles (``SEGMENTS`` order) captured and edited.
    clearance_m : dict side -> (n,) float, m
        The lower of heel and toe above the ground, NaN while that foot bears.
    du_radps2 : (n, 6) float, rad/s², or None
        ``Δu = Δq̈`` of the leg DOFs (``LEG_DOFS``), by central differences of the
        displacement; None when the edit changes the frame count.
    du_bound_radps2 : dict dof -> float, rad/s², or None
        Each leg DOF's own bound of ``|Δu|`` (``DisplacementBounds.of``: what the edit
        applied to it); None for the capture unedited.
    """

    time_s: np.ndarray
    before_deg: np.ndarray
    after_deg: np.ndarray
    clearance_m: dict
    du_radps2: np.ndarray | None
    du_bound_radps2: dict | None


def sole_clearance_m(motion: Motion) -> dict[str, np.ndarray]:
    """Per side the lower of heel and toe above the ground, NaN where the foot is in
    contact: ``(n_frames,)`` m each."""
    pts = motion.points()
    contact = np.asarray(motion.contact).astype(bool)
    out = {}
    for k, side in enumerate(SIDES):
        low = np.minimum(pts[f"heel_{side}"][:, 1], pts[f"toe_{side}"][:, 1])
        out[side] = np.where(contact[:, k], np.nan, low - motion.ground_height_m)
    return out


def plot_data(captured: Motion, result=None) -> PlotData:
    """The plots of ``result`` (an ``EditResult``; None: the capture unedited)."""
    shown = captured if result is None else result.displaced
    du = None
    if shown.n_frames == captured.n_frames:
        legs = [SEGMENTS.index(d) for d in LEG_DOFS]
        dq = shown.angles_rad[:, legs] - captured.angles_rad[:, legs]
        t = captured.time_s
        du = np.gradient(np.gradient(dq, t, axis=0), t, axis=0)
    return PlotData(
        time_s=captured.time_s - captured.time_s[0],
        before_deg=np.degrees(captured.angles_rad),
        after_deg=np.degrees(shown.angles_rad[: captured.n_frames]),
        clearance_m=sole_clearance_m(shown),
        du_radps2=du,
        du_bound_radps2=None
        if result is None
        else {d: float(result.bounds.of(d)[0]) for d in LEG_DOFS},
    )


def du_shown(p: PlotData, dof: str) -> tuple[list[tuple[str, np.ndarray]], float | None]:
    """What the ``Δu`` plot draws with ``dof`` shown: ``([(name, (n,) rad/s²)], bound)``.

    A leg DOF: its own ``Δu`` against its own bound (the one the edit applied to it);
    the trunk (not displaced): every leg DOF's ``Δu``, and no bound (theirs differ).
    """
    if p.du_radps2 is None:
        series = []
    elif dof in LEG_DOFS:
        series = [(dof, np.ascontiguousarray(p.du_radps2[:, LEG_DOFS.index(dof)]))]
    else:
        series = [(d, np.ascontiguousarray(p.du_radps2[:, k])) for k, d in enumerate(LEG_DOFS)]
    bound = p.du_bound_radps2.get(dof) if p.du_bound_radps2 else None
    return series, bound
