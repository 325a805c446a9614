"""Write files so that a failure never leaves a half-written result on disk."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_paths(*targets: str | os.PathLike) -> Iterator[list[Path]]:
    """Yield temporary paths beside ``targets``; rename them all into place on success.

    The parent folders are created. On any exception the temporaries are removed
    and the targets keep whatever they held before.
    """
    finals = [Path(t) for t in targets]
    temps: list[Path] = []
    try:
        for final in finals:
            final.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(
                prefix=f".{final.name}.", suffix=final.suffix or ".tmp", dir=final.parent
            )
            os.close(fd)
            os.chmod(name, 0o666 & ~_UMASK)
            temps.append(Path(name))
        yield temps
        for tmp, final in zip(temps, finals, strict=True):
            os.replace(tmp, final)
        temps = []
    finally:
        for tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename."""
    with atomic_paths(path) as (tmp,):
        tmp.write_text(text, encoding="utf-8")
