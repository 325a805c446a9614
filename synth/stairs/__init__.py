"""Direct synthesis of walking up or down stairs (``rotosynth stairs``): the staircase, the
key postures on it, the learned movements between them, and the report.

Built on :mod:`synth.control` only."""

from importlib import import_module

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


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value
