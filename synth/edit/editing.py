"""``rotosynth edit``: compose motion edits by displacement on a captured gait.

Order of the edits: retarget (new segment lengths, feet re-planted), step length
(the legs' knot states scaled about the vertical, feet re-planted), clearance (the
swing legs' SS knots displaced), rate (the result re-sampled to the new time).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from pipeline import SEGMENTS, SIDES, Motion, Skeleton
from pipeline.core.phases import ContactRule, gait_events, gait_phases
from pipeline.core.resample import resampled
from pipeline.formats.model_io import ModelFile

from ..control.primitives import PrimitiveMovement, knots_of, primitive_movements
from .bounds import MODEL_FRACTION, DisplacementBounds, edit_bounds
from .clearance import SwingEdit, clear_swings
from .displacement import EditInfeasible, PulseShape, displacement_operator
from .footplant import plant_feet, replant

LEG_DOFS = tuple(s for s in SEGMENTS if s != "trunk")


def check_gait_changes(clearance_m, step_length_scale: float, rate_scale: float) -> None:
    """The ranges an edit's and a synthesis's gait changes share (``ValueError`` naming
    the value): a clearance of at least 0 and under 0.5 m (None: none), a step-length scale of 0.5 to 1.6,
    a rate scale of 0.25 to 4."""
    if clearance_m is not None and not 0.0 <= clearance_m < 0.5:
        raise ValueError(f"clearance must be at least 0 and under 0.5 m, got {clearance_m}")
    if not 0.5 <= step_length_scale <= 1.6:
        raise ValueError(f"step-length scale must be 0.5 to 1.6, got {step_length_scale}")
    if not 0.25 <= rate_scale <= 4.0:
        raise ValueError(f"rate scale must be 0.25 to 4, got {rate_scale}")


@dataclass(frozen=True)
class EditOptions:
    """What to change; ``None`` / 1.0 leave a quantity as captured.

    ``du_max_radps2`` / ``du_rate_max_radps3`` declare the bounds of ``Δu`` and ``Δu̇``
    for every DOF; ``None`` takes each leg DOF's own: with a model (``edit_motion``'s
    ``model``) ``model_fraction`` of the range of its identified swing control, else its
    own peak ``|q̈|`` / ``|q⃛|`` in the capture (:func:`synth.edit.bounds.edit_bounds`).
    A swing the bounds cannot lift to ``clearance_m`` is lifted as far as they allow
    and reported (:meth:`EditResult.shortfalls`); ``strict`` refuses the edit instead.
    """

    clearance_m: float | None = None
    step_length_scale: float = 1.0
    rate_scale: float = 1.0
    skeleton: Skeleton | None = None
    shape: PulseShape = field(default_factory=PulseShape)
    du_max_radps2: float | None = None
    du_rate_max_radps3: float | None = None
    max_change_rad: float = 0.2
    model_fraction: float = MODEL_FRACTION
    plant_feet: bool = False
    strict: bool = False

    def __post_init__(self) -> None:
        check_gait_changes(self.clearance_m, self.step_length_scale, self.rate_scale)
        if not 0.0 < self.model_fraction <= 10.0:
            raise ValueError(
                f"model fraction must be over 0, at most 10, got {self.model_fraction}"
            )


@dataclass(frozen=True)
class EditResult:
    motion: Motion
    displaced: Motion
    movements: dict[str, list[PrimitiveMovement]]
    swings: list[SwingEdit]
    bounds: DisplacementBounds
    timings_s: dict
    captured: Motion | None = None

    def shortfalls(self) -> list[str]:
        """One line per swing that does not reach the wanted clearance."""
        t = self.displaced.time_s
        return [s.shortfall(t) for s in self.swings if not s.reached]


def captured_bounds(
    motion: Motion, options: EditOptions, *, model: ModelFile | None = None
) -> DisplacementBounds:
    """The declared ``Δu`` bounds per leg DOF: given, or from ``model`` (a checked
    ``model.json`` document) where it identifies the DOF's swing, else the capture's own
    peaks (:func:`synth.edit.bounds.edit_bounds`; no floors)."""
    return edit_bounds(
        motion,
        model=model,
        fraction=options.model_fraction,
        du_max_radps2=options.du_max_radps2,
        du_rate_max_radps3=options.du_rate_max_radps3,
        max_change_rad=options.max_change_rad,
    )


def scale_step_length(
    motion: Motion, movements: dict[str, list[PrimitiveMovement]], *, scale: float, shape
) -> np.ndarray:
    """Angles with every leg knot state scaled about the vertical by ``scale``.

    At each knot of a thigh or shank, ``q + π/2`` and ``q̇`` are multiplied by
    ``scale``; feet keep their angles. Returns ``(n_frames, 7)`` rad.
    """
    angles = motion.angles_rad.copy()
    velocity = np.gradient(motion.angles_rad, motion.time_s, axis=0)
    for dof in LEG_DOFS:
        if dof.startswith("foot"):
            continue
        j = SEGMENTS.index(dof)
        knots = knots_of(movements[dof])
        x = np.zeros(2 * len(knots))
        x[0::2] = (scale - 1.0) * (motion.angles_rad[knots, j] + np.pi / 2)
        x[1::2] = (scale - 1.0) * velocity[knots, j]
        op = displacement_operator(motion.time_s, knots, shape=shape)
        angles[:, j] += op.dq @ x
    return angles


def retime(motion: Motion, *, rate_scale: float) -> Motion:
    """The motion played ``rate_scale`` times faster, re-sampled at its own frame rate."""
    t0 = motion.time_s[0]
    dt = 1.0 / motion.fps
    n = int(np.floor((motion.time_s[-1] - t0) / rate_scale / dt + 1e-9)) + 1
    new_t = np.arange(n) * dt
    events = {k: [x / rate_scale for x in v] for k, v in motion.events.items()}
    return resampled(motion, t0 + new_t * rate_scale, time_s=t0 + new_t).with_(events=events)


#: The phase labels of DESIGN.md.
PHASES = ("DS", "TO", "SS", "L")


def with_foot_phases(motion: Motion) -> tuple[Motion, str | None]:
    """The motion with contacts, phases and events from its feet (the tracker's
    :class:`~pipeline.core.phases.ContactRule`) where its own are missing or coarse.

    Missing: no single support, labels other than DS / TO / SS / L, or no foot ever in
    contact. Coarse: only DS and SS (no TO or L), as a tool that knows no sub-phases
    writes. Returns the motion and what was derived (None, ``"missing"``, ``"coarse"``);
    a motion on stairs keeps its own.
    """
    labels = set(np.asarray(motion.phase).astype(str))
    contact = np.asarray(motion.contact)
    missing = not labels <= set(PHASES) or "SS" not in labels or contact.max(initial=0) == 0
    coarse = not missing and not labels & {"TO", "L"}
    if motion.stairs or not (missing or coarse):
        return motion, None
    contact, phase = gait_phases(
        motion.points(), motion.time_s, rule=ContactRule(), ground_m=motion.ground_height_m
    )
    events = gait_events(motion.time_s, contact)
    return motion.with_(contact=contact, phase=phase, events=events), (
        "missing" if missing else "coarse"
    )


def edit_motion(
    motion: Motion, options: EditOptions, *, model: ModelFile | None = None
) -> EditResult:
    """Apply the edits of ``options`` to a captured gait; ``model``: the subject's
    identified ``model.json`` document, which bounds ``Δu`` (:func:`captured_bounds`).

    Raises
    ------
    EditInfeasible
        When the motion has no steps, or an edit cannot be met within the bounds.
    """
    motion, derived = with_foot_phases(motion)
    contact = np.asarray(motion.contact)
    if not (np.any(np.asarray(motion.phase) == "SS") and contact.min(axis=0).max() == 0):
        raise EditInfeasible("the motion has no detectable steps (no single support phase)")
    timings = {}
    started = time.perf_counter()
    movements = primitive_movements(motion)
    timings["primitives_s"] = time.perf_counter() - started
    bounds = captured_bounds(motion, options, model=model)
    edited = motion
    if options.skeleton is not None:
        edited = replant(edited.with_(skeleton=options.skeleton), reference=motion)
    if options.step_length_scale != 1.0:
        angles = scale_step_length(
            edited, movements, scale=options.step_length_scale, shape=options.shape
        )
        edited = replant(edited.with_(angles_rad=angles), reference=motion)
    # a new skeleton or stride moves the feet: stance legs are re-solved to hold them
    if options.plant_feet or options.skeleton is not None or options.step_length_scale != 1.0:
        t0 = time.perf_counter()
        edited = plant_feet(edited)
        timings["plant_feet_s"] = time.perf_counter() - t0
    swings: list[SwingEdit] = []
    if options.clearance_m is not None:
        t0 = time.perf_counter()
        angles, swings = clear_swings(
            edited, movements, clearance_m=options.clearance_m, shape=options.shape, bounds=bounds
        )
        edited = edited.with_(angles_rad=angles)
        timings["clearance_s"] = time.perf_counter() - t0
        short = [s.shortfall(edited.time_s) for s in swings if not s.reached]
        if options.strict and short:
            raise EditInfeasible(
                short[0] + (f" (and {len(short) - 1} more)" if len(short) > 1 else "")
            )
    _check_geometry(edited, captured=motion)
    displaced = edited
    if options.rate_scale != 1.0:
        edited = retime(edited, rate_scale=options.rate_scale)
    timings["total_s"] = time.perf_counter() - started
    edits = {
        "clearance_m": options.clearance_m,
        "step_length_scale": options.step_length_scale,
        "rate_scale": options.rate_scale,
        "retarget": None if options.skeleton is None else dict(options.skeleton.segment_lengths_m),
        "bounds_from": bounds.source,
        "phases_from": f"the feet (the motion's own were {derived})" if derived else "the motion",
        "plant_feet": bool(
            options.plant_feet or options.skeleton is not None or options.step_length_scale != 1.0
        ),
    }
    edited = edited.with_(source={**motion.source, "edited": edits})
    return EditResult(edited, displaced, movements, swings, bounds, timings, captured=motion)


def _check_geometry(motion: Motion, *, captured: Motion) -> None:
    """An edit that bends a knee backwards past 5 degrees of hyperextension (further than
    the capture already does there) makes no posture."""
    for side in SIDES:
        knee = motion.angle(f"thigh_{side}") - motion.angle(f"shank_{side}")
        was = captured.angle(f"thigh_{side}") - captured.angle(f"shank_{side}")
        if len(was) != len(knee):
            was = np.full_like(knee, np.inf)
        worse = (knee < np.radians(-5.0)) & (knee < was - np.radians(0.5))
        if worse.any():
            frame = int(np.flatnonzero(worse)[np.argmin(knee[worse])])
            raise EditInfeasible(
                f"the edit bends the {side} knee backwards ({np.degrees(knee[frame]):.0f} deg) "
                f"at {motion.time_s[frame]:.2f} s"
            )
