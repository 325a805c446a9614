"""Gravity terms of model (3) from Winter's anthropometry (no identification needed).

A segment turning about its proximal joint, centre of mass ``l_c`` along it and
radius of gyration ``rho L`` about the centre of mass, has
``q_ddot = u - g l_c / (l_c^2 + (rho L)^2) cos(q)`` (non-dimensional: per unit inertia).
Turning about its distal end (a stance shank or thigh), ``l_d = L - l_c`` takes the
place of ``l_c`` and the sign turns: ``q_ddot = u + g l_d / (l_d^2 + (rho L)^2) cos(q)``.
"""

from __future__ import annotations

from collections.abc import Mapping

from pipeline.core.skeleton import ANTHROPOMETRY, GRAVITY_MPS2  # the biped's Winter table


def gravity_coefficient(kind: str, length_m: float) -> float:
    """``g l_c / (l_c^2 + (rho L)^2)`` of a segment kind (``thigh``...), 1/s^2."""
    lc = ANTHROPOMETRY[kind]["com_from_proximal"] * length_m
    rg = ANTHROPOMETRY[kind]["gyration_about_com"] * length_m
    return GRAVITY_MPS2 * lc / (lc**2 + rg**2)


def gravity_coefficient_distal(kind: str, length_m: float) -> float:
    """``-g l_d / (l_d^2 + (rho L)^2)``: the ``cos(q)`` coefficient of ``f`` for a segment
    turning about its distal end, 1/s^2."""
    ld = (1.0 - ANTHROPOMETRY[kind]["com_from_proximal"]) * length_m
    rg = ANTHROPOMETRY[kind]["gyration_about_com"] * length_m
    return -GRAVITY_MPS2 * ld / (ld**2 + rg**2)


def gravity_terms(segment_lengths_m: Mapping[str, float]) -> dict[str, list[tuple[str, float]]]:
    """``f`` terms ``{segment: [("cos(segment)", c)]}`` for each segment given."""
    return {
        name: [(f"cos({name})", gravity_coefficient(name.split("_")[0], length))]
        for name, length in segment_lengths_m.items()
    }
