"""The headless OpenGL context (EGL on Mesa), with a one-line message when it is missing."""

from __future__ import annotations

import functools

from ..core.errors import BadInput

INSTALL_HINT = (
    "no OpenGL driver for headless rendering: install Mesa's EGL "
    "(Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri)"
)


class RenderingUnavailable(BadInput):
    """No EGL / OpenGL 3.3 context could be created on this machine."""


@functools.lru_cache(maxsize=1)
def gl_context():
    """A standalone moderngl context (OpenGL >= 3.3) on EGL, created once per process."""
    try:
        import moderngl

        return moderngl.create_standalone_context(require=330, backend="egl")
    except Exception as exc:  # moderngl / glcontext raise plain Exceptions
        raise RenderingUnavailable(f"{INSTALL_HINT} ({str(exc).splitlines()[0][:120]})") from None
