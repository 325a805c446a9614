"""``rotosynth film`` and the sample videos: a virtual side-view camera that films a motion
as a real capture would (its geometry, randomised variety and truth files), and the sample
walks made from the OpenSim trial (read by :mod:`pipeline.exchange.reference`)."""

from importlib import import_module

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "FilmOptions": ".filming",
    "film_motion": ".filming",
    "film_random_clip": ".variation",
    "walk_gaits": ".samples",
}

__all__ = list(_LAZY)


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value
