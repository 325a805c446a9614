"""Sub-pixel disc centres from full-resolution windows, compiled (numba, no GIL held).

Each candidate blob (found on a reduced image) is refined in its full-resolution window:
per pixel the disc colour's coverage: the pixel's chroma (its offset from the grey axis)
along the disc's hue, less its chroma across it. Blur, chroma subsampling and
compression mix a disc's colour linearly with its surroundings, and a neutral
background (bright wall or dark limb) adds no chroma, so the coverage falls off alike
on every side of the disc; HSV saturation would not (mixing with white lowers it,
mixing with black does not), which biased centres towards a dark limb. The disc's
core is grown from the pixel of most coverage over ``threshold`` of it (8-connected,
so a neighbouring disc of the same colour is left out), widened by a rim of
``rim_px`` pixels, and the centre weighted by the coverage (relative to the seed's)
less ``floor``. A window is a disc only if it holds a pixel of the disc's HSV
membership (hue, saturation, brightness) >= 0.5. Gaps up to ``bridge_px`` wide inside
the core are bridged, so a fast disc split into sub-frame copies over the shutter is
one measurement at mid-exposure.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: columns of a window row: y0, y1, x0, x1 (the window), then sy0, sy1, sx0, sx1 (the
#: candidate's own box, where the core's seed is looked for), all full-resolution px
WINDOW_COLUMNS = 8
#: columns of a colour row: hue, hue_tol, sat_min, val_min
COLOUR_COLUMNS = 4


@njit(cache=True, inline="always")
def _membership(r: float, g: float, b: float, hue0, hue_tol, sat_min, val_min) -> float:
    hi = max(r, max(g, b))
    lo = min(r, min(g, b))
    if hi <= 0.0:
        return 0.0
    diff = hi - lo
    sat = 255.0 * diff / hi
    if diff <= 0.0:
        hue = 0.0
    elif hi == r:
        hue = 60.0 * (g - b) / diff
    elif hi == g:
        hue = 120.0 + 60.0 * (b - r) / diff
    else:
        hue = 240.0 + 60.0 * (r - g) / diff
    if hue < 0.0:
        hue += 360.0
    dh = abs(0.5 * hue - hue0)
    dh = min(dh, 180.0 - dh)
    # full weight within 60 % of the tolerance, none beyond it (a footage's own
    # rendering of a colour may sit several units off the nominal hue)
    w_hue = min(max((hue_tol - dh) / (0.4 * hue_tol), 0.0), 1.0)
    # markers are vivid: full weight from sat_min + 40 up, none below sat_min
    w_sat = min(max((sat - sat_min) / 40.0, 0.0), 1.0)
    w_val = min(max((hi - val_min) / 40.0, 0.0), 1.0)
    return w_hue * w_sat * w_val


@njit(cache=True, inline="always")
def _coverage(r: float, g: float, b: float, d1: float, d2: float) -> float:
    """The disc colour's share of a pixel, up to the disc's own chroma (unnormalised)."""
    # chroma: the colour's offset from the grey axis, on two opponent axes
    c1 = r - 0.5 * (g + b)
    c2 = 0.8660254037844386 * (g - b)
    along = c1 * d1 + c2 * d2
    across = abs(c2 * d1 - c1 * d2)
    return along - across


@njit(cache=True, inline="always")
def _seed(frame, window, colour, cover):
    """The candidate box's pixel of most disc colour (``ref``, its ``sy, sx`` in the
    window) and the box's highest HSV membership (``peak``)."""
    y0, x0 = window[0], window[2]
    y1, x1 = window[1], window[3]
    ref, peak, sy, sx = 0.0, 0.0, 0, 0
    for y in range(max(window[4], y0) - y0, min(window[5], y1) - y0):
        for x in range(max(window[6], x0) - x0, min(window[7], x1) - x0):
            px = frame[y0 + y, x0 + x]
            member = _membership(
                float(px[0]),
                float(px[1]),
                float(px[2]),
                colour[0],
                colour[1],
                colour[2],
                colour[3],
            )
            peak = max(peak, member)
            if cover[y, x] > ref:
                ref, sy, sx = cover[y, x], y, x
    return ref, peak, sy, sx


@njit(cache=True, inline="always")
def _core(cover, sy, sx, level, bridge_px):
    """The pixels over ``level`` of coverage 8-connected to the seed (gaps up to
    ``bridge_px`` bridged): a ``(h, w)`` uint8 mask and its area."""
    hh, ww = cover.shape
    core = np.zeros((hh, ww), np.uint8)
    stack = np.empty((hh * ww, 2), np.int64)
    stack[0, 0], stack[0, 1] = sy, sx
    core[sy, sx] = 1
    top, area = 1, 0
    while top > 0:
        top -= 1
        cy, cx = stack[top, 0], stack[top, 1]
        area += 1
        for ny in range(max(cy - 1 - bridge_px, 0), min(cy + 2 + bridge_px, hh)):
            for nx in range(max(cx - 1 - bridge_px, 0), min(cx + 2 + bridge_px, ww)):
                if core[ny, nx] == 0 and cover[ny, nx] > level:
                    core[ny, nx] = 1
                    stack[top, 0], stack[top, 1] = ny, nx
                    top += 1
    return core, area


@njit(cache=True, inline="always")
def _centre(frame, window, cover, core, ref, floor, rim_px, peak, area, row) -> None:
    """``row`` (5,): the centroid over the core widened by ``rim_px``, weighted by the
    coverage (relative to the seed's) less ``floor``, the area, peak and core hue."""
    y0, x0 = window[0], window[2]
    hh, ww = cover.shape
    # the core widened by its rim
    near = np.zeros((hh, ww), np.uint8)
    for y in range(hh):
        for x in range(ww):
            if core[y, x]:
                near[max(y - rim_px, 0) : y + rim_px + 1, max(x - rim_px, 0) : x + rim_px + 1] = 1
    # the centroid over it, weighted by coverage above the floor
    s0 = s_u = s_v = s_c1 = s_c2 = 0.0
    for y in range(hh):
        for x in range(ww):
            wgt = min(cover[y, x] / ref, 1.0) - floor
            if near[y, x] and wgt > 0.0:
                s0 += wgt
                s_u += wgt * x
                s_v += wgt * y
                if core[y, x]:
                    px = frame[y0 + y, x0 + x]
                    r, g, b = float(px[0]), float(px[1]), float(px[2])
                    s_c1 += wgt * (r - 0.5 * (g + b))
                    s_c2 += wgt * 0.8660254037844386 * (g - b)
    if s0 > 0.0:
        row[0] = x0 + s_u / s0
        row[1] = y0 + s_v / s0
        row[2] = area
        row[3] = peak
        row[4] = (np.degrees(np.arctan2(s_c2, s_c1)) % 360.0) / 2.0


@njit(cache=True, nogil=True)
def refine_blobs(
    frame: np.ndarray,
    windows: np.ndarray,
    colours: np.ndarray,
    threshold: float,
    floor: float,
    min_area: int,
    rim_px: int,
    bridge_px: int,
) -> np.ndarray:
    """Centres of the candidate blobs of one frame.

    Parameters
    ----------
    frame : (h, w, 3) uint8, RGB
    windows : (k, 8) int64, see :data:`WINDOW_COLUMNS`
    colours : (k, 4) float, each window's colour, see :data:`COLOUR_COLUMNS`

    bridge_px : gaps up to this wide inside a disc's core are bridged (the sub-frame
        copies of a fast disc, smeared over the shutter, make one measurement)

    Returns
    -------
    (k, 5) float: ``u, v`` (px, pixel centres at integers), core area (px), peak
    membership and the core's hue (OpenCV units, 0..180); a row of NaN where the
    window holds no disc.
    """
    k = windows.shape[0]
    out = np.full((k, 5), np.nan)
    for i in range(k):
        y0, y1, x0, x1 = windows[i, 0], windows[i, 1], windows[i, 2], windows[i, 3]
        hh, ww = y1 - y0, x1 - x0
        cover = np.empty((hh, ww))
        d1 = np.cos(np.radians(2.0 * colours[i, 0]))
        d2 = np.sin(np.radians(2.0 * colours[i, 0]))
        for y in range(hh):
            for x in range(ww):
                px = frame[y0 + y, x0 + x]
                cover[y, x] = _coverage(float(px[0]), float(px[1]), float(px[2]), d1, d2)
        # the seed: the candidate box's pixel of most disc colour; a disc it is only if
        # the box holds a pixel of the disc's hue, saturation and brightness
        ref, peak, sy, sx = _seed(frame, windows[i], colours[i], cover)
        if peak < 0.5 or ref <= 0.0:
            continue
        core, area = _core(cover, sy, sx, threshold * ref, bridge_px)
        if area < min_area:
            continue
        _centre(frame, windows[i], cover, core, ref, floor, rim_px, peak, area, out[i])
    return out
