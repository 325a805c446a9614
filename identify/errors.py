"""The identifier's refusals: what the motion, its control or the options given make
impossible. A :class:`~pipeline.core.errors.BadInput` (the commands' exit 2) and a
``ValueError`` (for callers of the library); any other exception is a fault of ours."""

from pipeline.core.errors import BadInput


class IdentifyRefused(BadInput, ValueError):
    """The motion, control or options cannot be identified, in words the user can act on."""
