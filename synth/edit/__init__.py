"""Motion edits by displacement on a captured gait (``rotosynth edit`` and ``blend``): the
swing clearance, foot plants, the bounds of the control change ``Δu``, and their reports.

Built on :mod:`synth.control`; imports neither :mod:`synth.gait` nor :mod:`synth.stairs`."""

from importlib import import_module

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


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value
