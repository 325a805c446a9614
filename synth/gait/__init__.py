"""A gait re-synthesised from its identified model (``rotosynth synth``): the task moved
from the capture, every primitive movement solved by the learner, and the report.

Built on :mod:`synth.control` and :mod:`synth.edit` (the foot plant and the edit's report)."""

from pipeline.core.lazy import lazy_names

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "SynthInfeasible": ".resynth",
    "SynthOptions": ".resynth",
    "synthesise_gait": ".resynth",
    "plot_synth": ".report",
    "synth_report": ".report",
}

__all__ = list(_LAZY)


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
