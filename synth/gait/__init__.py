"""A gait re-synthesised from its identified model (``rotosynth synth``): the task moved
from the capture, every primitive movement solved by the learner, and the report.

Built on :mod:`synth.control` and :mod:`synth.edit` (the foot plant and the edit's report)."""

from importlib import import_module

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "SynthInfeasible": ".resynth",
    "SynthOptions": ".resynth",
    "synthesise_gait": ".resynth",
    "plot_synth": ".report",
    "synth_report": ".report",
}

__all__ = list(_LAZY)


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value
