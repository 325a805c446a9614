"""What the studio's plots show, as arrays: angles before / after, the swing soles'
clearance, and ``Δu`` against its bounds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.core.motion import Motion
from pipeline.core.phases import surface_height_m
from pipeline.core.skeleton import SEGMENTS, SIDES

LEG_DOFS = tuple(s for s in SEGMENTS if s != "trunk")


@dataclass(frozen=True, eq=False)
class PlotData:
    """One edit's plots, frame for frame with the captured motion (before re-timing), or
    a synthesis task's, on its own frames (``m`` of them).

    Attributes
    ----------
    time_s : (n,) float, s
        The captured frames' times, from 0.
    before_deg : (n, 7) float, deg, or None
        Captured segment angles (``SEGMENTS`` order); None for a climb (not comparable).
    after_time_s : (m,) float, s
        The shown motion's times, from 0 (``time_s`` for an edit).
    after_deg : (m, 7) float, deg
        Its segment angles.
    clearance_m : dict side -> (m,) float, m
        The lower of heel and toe above the ground or the tread under it, NaN while that
        foot bears.
    du_radps2 : (n, 6) float, rad/s², or None
        ``Δu = Δq̈`` of the leg DOFs (``LEG_DOFS``), by central differences of the
        displacement; None when the edit changes the frame count.
    du_bound_radps2 : dict dof -> float, rad/s², or None
        Each leg DOF's own bound of ``|Δu|`` (``DisplacementBounds.of``: what the edit
        applied to it); None for the capture unedited.
    """

    time_s: np.ndarray
    before_deg: np.ndarray | None
    after_time_s: np.ndarray
    after_deg: np.ndarray
    clearance_m: dict
    du_radps2: np.ndarray | None
    du_bound_radps2: dict | None


def sole_clearance_m(motion: Motion) -> dict[str, np.ndarray]:
    """Per side the lower of heel and toe above the ground (or the tread under each),
    NaN where the foot is in contact: ``(n_frames,)`` m each."""
    pts = motion.points()
    contact = np.asarray(motion.contact).astype(bool)
    out = {}
    for k, side in enumerate(SIDES):
        heel, toe = pts[f"heel_{side}"], pts[f"toe_{side}"]
        low = np.minimum(
            *(
                p[:, 1] - surface_height_m(p[:, 0], motion.stairs, ground_m=motion.ground_height_m)
                for p in (heel, toe)
            )
        )
        out[side] = np.where(contact[:, k], np.nan, low)
    return out


def task_plot_data(captured: Motion, result) -> PlotData:
    """The plots of a synthesis task's result (a :class:`studio.tasks.TaskResult`): a
    gait's angles beside the capture's, a climb's alone; no ``Δu`` (no displacement)."""
    shown = result.motion
    return PlotData(
        time_s=captured.time_s - captured.time_s[0],
        before_deg=np.degrees(captured.angles_rad) if result.task == "synth" else None,
        after_time_s=shown.time_s - shown.time_s[0],
        after_deg=np.degrees(shown.angles_rad),
        clearance_m=sole_clearance_m(shown),
        du_radps2=None,
        du_bound_radps2=None,
    )


def plot_data(captured: Motion, result=None) -> PlotData:
    """The plots of ``result`` (an ``EditResult``, a task's result; None: the capture
    unedited)."""
    if getattr(result, "task", "edit") != "edit":
        return task_plot_data(captured, result)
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
        after_time_s=(captured.time_s - captured.time_s[0])[: shown.n_frames],
        after_deg=np.degrees(shown.angles_rad[: captured.n_frames]),
        clearance_m={k: v[: captured.n_frames] for k, v in sole_clearance_m(shown).items()},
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
