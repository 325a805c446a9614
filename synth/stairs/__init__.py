"""Direct synthesis of walking up or down stairs (``rotosynth stairs``): the staircase, the
key postures on it, the learned movements between them, and the report.

Built on :mod:`synth.control` only."""

from pipeline.core.lazy import lazy_names

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "StairSpec": ".climb",
    "StairsInfeasible": ".climb",
    "climb_stairs": ".climb",
    "identified_swing_terms": ".climb",
    "climb_fault": ".report",
    "plot_climb": ".report",
    "stairs_report": ".report",
}

__all__ = list(_LAZY)


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
