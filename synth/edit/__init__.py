"""Motion edits by displacement on a captured gait (``rotosynth edit`` and ``blend``): the
swing clearance, foot plants, the bounds of the control change ``Δu``, and their reports.

Built on :mod:`synth.control`; imports neither :mod:`synth.gait` nor :mod:`synth.stairs`."""

from pipeline.core.lazy import lazy_names

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "EditOptions": ".editing",
    "edit_motion": ".editing",
    "retime": ".editing",
    "EditInfeasible": ".displacement",
    "ModelUnusable": ".bounds",
    "edit_bounds": ".bounds",
    "edit_report": ".report",
    "plot_edit": ".report",
    "BlendOptions": ".blend",
    "blend_motions": ".blend",
    "blend_report": ".blend",
    "plot_blend": ".blend",
}

__all__ = list(_LAZY)


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
