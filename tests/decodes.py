"""Counting the video frames a command decodes: ``av.open`` wrapped so that each
container's ``decode`` call is recorded (shared by ``tests/test_config_edge.py`` and
``benchmarks/config_edge.py``)."""

from __future__ import annotations


def counting_open(real_open, calls: list):
    """``av.open`` as ``real_open`` does, its containers' ``decode`` calls appended to
    ``calls``."""

    class Counted:
        def __init__(self, container) -> None:
            self._c = container

        def __getattr__(self, name):
            return getattr(self._c, name)

        def __enter__(self):
            self._c.__enter__()
            return self

        def __exit__(self, *exc):
            return self._c.__exit__(*exc)

        def decode(self, *args, **kwargs):
            calls.append(args)
            return self._c.decode(*args, **kwargs)

    return lambda *args, **kwargs: Counted(real_open(*args, **kwargs))
