"""``rotosynth film`` and the sample videos: a virtual side-view camera that films a motion
as a real capture would (its geometry, randomised variety and truth files), and the sample
walks made from the OpenSim trial (read by :mod:`pipeline.exchange.reference`)."""

from ..core.lazy import lazy_names

#: the public names, and the module each comes from (imported when first used)
_LAZY = {
    "FilmOptions": ".filming",
    "film_motion": ".filming",
    "film_random_clip": ".variation",
    "walk_gaits": ".samples",
}

__all__ = list(_LAZY)


__getattr__, __dir__ = lazy_names(__name__, _LAZY)
