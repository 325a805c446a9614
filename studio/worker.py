"""Re-solving edits off the UI thread: the latest request wins, stale results are dropped.

The solve runs in the worker's thread, or (``process=True``) in a process of its own
that the thread waits on: the window's thread then never shares the interpreter's lock
with a solve.
"""

from __future__ import annotations

import copyreg
import io
import pickle
import threading
import time
import types
from collections import OrderedDict
from dataclasses import dataclass

from pipeline.core.errors import BadInput
from pipeline.core.motion import Motion

from .state import Settings


@dataclass(frozen=True, eq=False)
class Solved:
    """One finished request: ``result`` (a ``synth.edit.editing.EditResult``, or for a
    synthesis task a :class:`studio.tasks.TaskResult`) or ``error``, the one line its
    command would refuse it with (after ``rotosynth edit:``, ``synth:``, ``stairs:``).

    ``generation`` numbers the requests (1, 2, …); ``seconds`` the solve's wall time
    (0 for a result kept from an earlier request with the same settings).
    """

    generation: int
    settings: Settings
    result: object | None
    error: str | None
    seconds: float


def solve_edit(motion: Motion, settings: Settings, *, where: str, model_path: str | None = None):
    """What the command of ``settings.task`` computes on ``motion``
    (:func:`studio.tasks.solve_task`); a refusal raises :class:`BadInput` with its line."""
    from .tasks import solve_task

    return solve_task(motion, settings, where=where, model_path=model_path)


def _mapping_proxy(items: dict) -> types.MappingProxyType:
    return types.MappingProxyType(items)


def dumps(obj) -> bytes:
    """``obj`` pickled, read-only mappings (a motion's ``source``) included."""
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = copyreg.dispatch_table | {
        types.MappingProxyType: lambda m: (_mapping_proxy, (dict(m),))
    }
    pickler.dump(obj)
    return buf.getvalue()


def _attempt(
    motion: Motion, settings: Settings, where: str, model_path: str | None = None
) -> tuple[object | None, str | None]:
    """``(result, None)``, or ``(None, the refusal)``."""
    try:
        return solve_edit(motion, settings, where=where, model_path=model_path), None
    except BadInput as exc:
        return None, str(exc)
    except Exception as exc:  # an internal fault: said as such, never as the user's
        return None, f"internal error: {type(exc).__name__}: {exc}"


def _serve(conn, motion: bytes, where: str, model_path: str | None = None) -> None:
    """The solving process: one pickled :class:`Settings` in, ``(result, error)`` out,
    until an empty message."""
    motion = pickle.loads(motion)
    conn.send_bytes(b"ready")
    while message := conn.recv_bytes():
        conn.send_bytes(dumps(_attempt(motion, pickle.loads(message), where, model_path)))


class _Process:
    """A spawned process that solves edits of one motion (see :func:`_serve`)."""

    def __init__(self, motion: Motion, where: str, model_path: str | None = None) -> None:
        import multiprocessing

        context = multiprocessing.get_context("spawn")  # never fork a GL/X process
        self._conn, child = context.Pipe()
        self._proc = context.Process(
            target=_serve,
            args=(child, dumps(motion), where, model_path),
            name="studio-solve",
            daemon=True,
        )
        self._proc.start()
        child.close()
        self._ready = False

    @property
    def ready(self) -> bool:
        """Whether the process has started (its imports take seconds)."""
        if not self._ready and self._conn.poll(0):
            self._ready = self._conn.recv_bytes() == b"ready"
        return self._ready

    def solve(self, settings: Settings) -> tuple[object | None, str | None]:
        self._conn.send_bytes(pickle.dumps(settings))
        return pickle.loads(self._conn.recv_bytes())

    def close(self) -> None:
        try:
            self._conn.send_bytes(b"")
        except OSError:
            pass
        self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=10)
        self._conn.close()


class Worker:
    """A thread that solves the latest submitted edit of ``motion``.

    :meth:`submit` never blocks: it replaces any request not yet started. A result that
    a newer request has overtaken is dropped (never published), so what :meth:`poll`
    returns is always for the newest settings solved. The last ``keep`` distinct
    settings' results are kept, so going back to one is immediate.

    Parameters
    ----------
    where : str
        What refusals name (the motion's path, as ``rotosynth edit`` names it).
    process : bool
        Solve in a process of its own (started here; until it has, in the thread)
        rather than in the thread.
    model_path : str, optional
        The source's ``model.json`` the synthesis tasks use without ``settings.model``.
    """

    def __init__(
        self,
        motion: Motion,
        *,
        where: str,
        keep: int = 8,
        process: bool = False,
        model_path: str | None = None,
    ) -> None:
        self.motion, self.where, self.keep, self.model_path = motion, where, keep, model_path
        self._process = _Process(motion, where, model_path) if process else None
        self._lock = threading.Condition()
        self._pending: tuple[int, Settings] | None = None
        self._generation = 0
        self._running: int | None = None
        self._done: Solved | None = None
        self._unread = False
        self._cache: OrderedDict[Settings, tuple[object, str | None]] = OrderedDict()
        self._closed = False
        self.dropped = 0  # results overtaken by a newer request
        #: why the solving process was given up (None while it is fine): the window's
        #: error line; the solves go on in this thread
        self.fault: str | None = None
        self._thread = threading.Thread(target=self._loop, name="studio-solve", daemon=True)
        self._thread.start()

    def submit(self, settings: Settings) -> int:
        """Ask for ``settings``; returns the request's generation."""
        with self._lock:
            self._generation += 1
            self._pending = (self._generation, settings)
            self._lock.notify_all()
            return self._generation

    @property
    def busy(self) -> bool:
        """Whether a request is waiting or being solved."""
        with self._lock:
            return self._pending is not None or self._running is not None

    @property
    def latest(self) -> Solved | None:
        """The newest published result (read or not)."""
        with self._lock:
            return self._done

    def poll(self) -> Solved | None:
        """The newest result not returned before, or None."""
        with self._lock:
            if not self._unread:
                return None
            self._unread = False
            return self._done

    def wait_news(self, timeout_s: float) -> bool:
        """Block until a result not yet read is published (or ``timeout_s``); returns
        whether there is one."""
        with self._lock:
            return self._lock.wait_for(lambda: self._unread or self._closed, timeout_s)

    def wait(self, generation: int, *, timeout_s: float = 60.0) -> Solved:
        """Block until request ``generation`` (or a newer one) is published."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while self._done is None or self._done.generation < generation:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no solve within {timeout_s} s")
                self._lock.wait(left)
            self._unread = False
            return self._done

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._pending = None
            self._lock.notify_all()
        self._thread.join(timeout=30)
        if self._process is not None:
            self._process.close()

    def _loop(self) -> None:
        while True:
            with self._lock:
                while self._pending is None and not self._closed:
                    self._lock.wait()
                if self._closed:
                    return
                generation, settings = self._pending
                self._pending, self._running = None, generation
                cached = self._cache.get(settings)
            t0 = time.perf_counter()
            if cached is None:
                try:
                    cached = self._solve(settings)
                except Exception as exc:  # the thread must live on: said, never raised
                    cached = None, f"internal error: {type(exc).__name__}: {exc}"
            seconds = time.perf_counter() - t0
            with self._lock:
                self._running = None
                self._cache[settings] = cached
                self._cache.move_to_end(settings)
                while len(self._cache) > self.keep:
                    self._cache.popitem(last=False)
                if generation < self._generation:  # overtaken: never shown
                    self.dropped += 1
                    continue
                self._done = Solved(generation, settings, cached[0], cached[1], seconds)
                self._unread = True
                self._lock.notify_all()

    def _solve(self, settings: Settings) -> tuple[object | None, str | None]:
        # until the process has started, here (the window's first motion is not held up);
        # once it has died (before or after its "ready"), here from then on, and said
        try:
            if self._process is None or not self._process.ready:
                return _attempt(self.motion, settings, self.where, self.model_path)
            return self._process.solve(settings)
        except (EOFError, OSError) as exc:
            self._lose_process(exc)
            return _attempt(self.motion, settings, self.where, self.model_path)

    def _lose_process(self, exc: BaseException) -> None:
        """The solving process ended: note it in ``fault`` and solve in the thread."""
        process, self._process = self._process, None
        self.fault = (
            f"internal error: the solving process ended ({type(exc).__name__}); "
            "solving in the window's process from now on"
        )
        try:
            process.close()
        except Exception:  # it is gone already; what is left of it goes with the window
            pass
