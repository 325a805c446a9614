"""Scalar shooting by bisection (bracket found automatically, monotonicity checked),
and a safeguarded Newton step for the paired system."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class ShootingError(ValueError):
    """No bracket, or the shooting map is not monotonic on the bracket.

    ``reached`` is the (lowest, highest) output seen while searching, when known.
    """

    def __init__(self, message: str, *, reached: tuple[float, float] | None = None):
        super().__init__(message)
        self.reached = reached


def bisect(
    fn: Callable[[float], float],
    target: float,
    lo: float,
    hi: float,
    *,
    tol: float = 1e-13,
    max_iter: int = 200,
) -> tuple[float, float]:
    """Solve ``fn(p) = target`` for ``p`` in ``[lo, hi]`` by bisection.

    ``fn(lo) - target`` and ``fn(hi) - target`` must differ in sign. Returns ``(p,
    fn(p))`` with ``|fn(p) - target| <= tol`` or the bracket shrunk to rounding.
    """
    f_lo = fn(lo) - target
    f_hi = fn(hi) - target
    if f_lo == 0:
        return lo, target
    if f_hi == 0:
        return hi, target
    if f_lo * f_hi > 0:
        raise ShootingError("no sign change on the bracket")
    value = target
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        value = fn(mid)
        g = value - target
        if abs(g) <= tol or mid in (lo, hi):
            return mid, value
        if g * f_lo > 0:
            lo, f_lo = mid, g
        else:
            hi = mid
    return 0.5 * (lo + hi), value


def expand_bracket(
    fn_many: Callable[[np.ndarray], np.ndarray],
    target: float,
    start: float,
    *,
    grow: float = 1.6,
    max_steps: int = 40,
    lower: float = 0.0,
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Grow ``[lower, hi]`` from ``hi = start`` until ``fn`` crosses ``target``.

    ``fn_many`` maps an array of parameters to outputs (one batched simulation); a
    NaN output (no event) stops the growth. Returns the bracket and the sampled
    ``(p, fn(p))`` used for the monotonicity check.
    """
    hi = start
    seen: list[float] = [0.0]
    for _ in range(max_steps):
        grid = np.linspace(lower, hi, 9)[1:]
        values = fn_many(grid)
        ok = np.isfinite(values)
        seen += values[ok].tolist()
        crossed = ok & ((values - target) >= 0)
        if crossed.any():
            j = int(np.argmax(crossed))
            return (grid[j - 1] if j else lower), grid[j], grid[: j + 1], values[: j + 1]
        if not ok.all():
            raise ShootingError(
                "the movement cannot be stopped within the bounds", reached=(min(seen), max(seen))
            )
        hi *= grow
    raise ShootingError("the target is out of reach", reached=(min(seen), max(seen)))


def check_monotonic(values: np.ndarray, *, increasing: bool = True, rtol: float = 1e-9) -> None:
    """Raise :class:`ShootingError` unless ``values`` are monotonic (sampled bracket)."""
    d = np.diff(values)
    scale = rtol * max(1.0, float(np.max(np.abs(values))))
    if (increasing and np.any(d < -scale)) or (not increasing and np.any(d > scale)):
        raise ShootingError("the shooting map is not monotonic on the bracket")


def newton(
    residual_many: Callable[[np.ndarray], np.ndarray],
    p0: np.ndarray,
    *,
    tol: float = 1e-11,
    max_iter: int = 40,
    rel_step: float = 1e-7,
    broyden: bool = False,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Safeguarded Newton for ``r(p) = 0``, ``p : (k,)``, ``r : (k,)``.

    ``residual_many`` evaluates a batch ``(m, k) -> (m, k)`` in one simulation call:
    the point and its ``k`` forward-difference neighbours. Each step backtracks until
    ``max |r|`` decreases. ``broyden``: after a full step is accepted the Jacobian is
    updated by Broyden's rank-one formula instead of differenced again (one simulation
    per step); a step it fails to make re-differences the Jacobian. Returns ``(p, r(p),
    iterations)``.
    """
    p = np.asarray(p0, dtype=float).copy()
    k = p.size
    r = residual_many(p[None])[0]
    jac = None
    for it in range(1, max_iter + 1):
        if not np.all(np.isfinite(r)):
            raise ShootingError("the simulation diverged")
        if np.max(np.abs(r)) <= tol:
            return p, r, it - 1
        fresh = jac is None
        if fresh:
            steps = rel_step * np.maximum(1.0, np.abs(p))
            batch = np.repeat(p[None], k, axis=0) + np.diag(steps)
            jac = (residual_many(batch) - r[None]).T / steps[None]
        try:
            delta = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            delta = np.linalg.lstsq(jac, -r, rcond=None)[0]
        # the full step first; if it does not reduce max |r|, halvings in one batch
        current = np.max(np.abs(r))
        trial = p + delta
        r_trial = residual_many(trial[None])[0]
        if np.all(np.isfinite(r_trial)) and np.max(np.abs(r_trial)) < current:
            if broyden:
                # the secant condition J delta = r_trial - r, least change to J
                jac = jac + np.outer(r_trial - r - jac @ delta, delta) / (delta @ delta)
            else:
                jac = None
            p, r = trial, r_trial
            continue
        jac = None
        if not fresh:
            continue  # an updated Jacobian failed: difference it at the same point
        alphas = 0.5 ** np.arange(1, 9)
        trials = p[None] + alphas[:, None] * delta[None]
        rs = residual_many(trials)
        norms = np.where(np.all(np.isfinite(rs), axis=1), np.max(np.abs(rs), axis=1), np.inf)
        j = int(np.argmin(norms))
        if norms[j] >= current:
            raise ShootingError("Newton made no progress")
        p, r = trials[j], rs[j]
    if np.max(np.abs(r)) <= tol * 1e3:
        return p, r, max_iter
    raise ShootingError("Newton did not converge")
