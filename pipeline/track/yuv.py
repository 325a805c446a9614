"""RGB of chosen pixels straight from a decoded 4:2:0 frame, as PyAV would give them.

Detection reads a whole frame only at 1/3 resolution (its candidate colour masks) and
full-resolution pixels only in small windows around candidate blobs, yet converting a
whole 960x540 frame to RGB (``frame.to_ndarray(format="rgb24")``, swscale) costs more
than detecting in it. The conversion is pointwise: with 4:2:0 chroma each pixel's RGB
is a function of its own luma and its 2x2 block's chroma sample. So it is tabulated
once per pixel format and colour tags, by converting a synthetic frame holding every
``(Y, U, V)`` through the very same call, and looked up for the pixels detection
reads: the RGB is bit-identical to the whole-frame conversion's. The candidate masks
(a function of the RGB) are tabulated alike. :func:`checked_tables` confirms the
tables on a video's first frame; a frame they do not fit is converted whole.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

#: pixel formats whose RGB is tabulated (8-bit planar 4:2:0)
FORMATS = ("yuv420p", "yuvj420p")
_CHUNK_U = 16  # U values per synthetic frame (256 x 4096 luma)
_cache: dict[tuple, Tables | None] = {}
_lock = threading.Lock()


@dataclass(frozen=True)
class Tables:
    """RGB and candidate colours of every ``(Y, U, V)``, uint8.

    ``r (256, 256)`` by ``[V, Y]`` (red does not depend on U), ``g (256, 256, 256)`` by
    ``[U, V, Y]``, ``b (256, 256)`` by ``[U, Y]`` (blue does not depend on V), and
    ``cand (256, 256, 256)`` by ``[U, V, Y]``: bit ``j`` set where the RGB lies in
    colour ``j``'s candidate band; ``chroma (256, 256)`` bool by ``[U, V]``: whether any
    ``Y`` of that chroma is a candidate (most pixels, greyish, are passed over on it).
    32 MB in all, kept for the process's later videos.
    """

    r: np.ndarray
    g: np.ndarray
    b: np.ndarray
    cand: np.ndarray
    chroma: np.ndarray


def _build(fmt: str, colorspace, color_range, classify) -> Tables | None:
    """The tables by converting synthetic frames; ``None`` when red or blue do depend on
    the other chroma. ``classify``: ``(k, n, 3)`` uint8 RGB -> ``(k, n)`` uint8 bits.

    The synthetic frames' pixel at row ``16 U + (Y >> 4)``, column ``16 V + (Y & 15)``
    holds ``(Y, U, V)``.
    """
    import av

    rows = 16 * _CHUNK_U
    luma = (16 * (np.arange(rows)[:, None] % 16) + np.arange(4096)[None] % 16).astype(np.uint8)
    v_plane = (np.arange(2048) // 8).astype(np.uint8)[None]
    g = np.empty((256, 256, 256), np.uint8)
    cand = np.empty((256, 256, 256), np.uint8)
    blue = []
    red = None

    def by_uvy(a: np.ndarray) -> np.ndarray:
        # (rows, 4096) synthetic layout -> (U, V, Y)
        return a.reshape(_CHUNK_U, 16, 256, 16).transpose(0, 2, 1, 3).reshape(_CHUNK_U, 256, 256)

    for u0 in range(0, 256, _CHUNK_U):
        frame = av.VideoFrame(4096, rows, fmt)
        y_p, u_p, v_p = (p[:, :w] for p, w in zip(planes(frame), (4096, 2048, 2048), strict=True))
        y_p[:] = luma
        u_p[:] = (u0 + np.arange(rows // 2) // 8).astype(np.uint8)[:, None]
        v_p[:] = v_plane
        frame.colorspace, frame.color_range = colorspace, color_range
        rgb = frame.to_ndarray(format="rgb24")  # (rows, 4096, 3)
        g[u0 : u0 + _CHUNK_U] = by_uvy(rgb[..., 1])
        cand[u0 : u0 + _CHUNK_U] = by_uvy(classify(rgb))
        r_chunk = rgb[..., 0].reshape(_CHUNK_U, 16, 4096)  # (U, Y >> 4, 16 V + (Y & 15))
        b_chunk = rgb[..., 2].reshape(rows, 256, 16)  # (16 U + (Y >> 4), V, Y & 15)
        red = r_chunk[0].copy() if red is None else red
        # red of every U equals U = 0's, blue of every V equals V = 0's
        if not (r_chunk == red[None]).all() or not (b_chunk == b_chunk[:, :1]).all():
            return None
        blue.append(b_chunk[:, 0].reshape(_CHUNK_U, 256))
    red = red.reshape(16, 256, 16).transpose(1, 0, 2).reshape(256, 256)
    return Tables(
        r=np.ascontiguousarray(red),
        g=g,
        b=np.concatenate(blue),
        cand=cand,
        chroma=cand.any(axis=2),
    )


def tables(frame, key: tuple, classify: Callable[[np.ndarray], np.ndarray]) -> Tables | None:
    """The tables of ``frame``'s format and colour tags and of the candidate colours
    ``classify`` (named by ``key``), built once; ``None`` when its RGB cannot be
    tabulated (another pixel format, odd size)."""
    fmt = frame.format.name
    if fmt not in FORMATS or frame.width % 2 or frame.height % 2:
        return None
    full_key = (fmt, frame.colorspace, frame.color_range, key)
    with _lock:
        if full_key not in _cache:
            _cache[full_key] = _build(fmt, frame.colorspace, frame.color_range, classify)
        return _cache[full_key]


def checked_tables(frame, key: tuple, classify) -> Tables | None:
    """:func:`tables`, if they reproduce ``frame``'s whole RGB conversion
    (``frame.to_ndarray(format="rgb24")``) and its candidate colours; else ``None``."""
    tabs = tables(frame, key, classify)
    if tabs is None:
        return None
    h, w = frame.height, frame.width
    mine = np.empty((h, w, 3), np.uint8)
    bits = np.empty((1, h, w), np.uint8)
    fill_boxes(*planes(frame), tabs.r, tabs.g, tabs.b, np.array([[0, h, 0, w]]), mine)
    rgb = frame.to_ndarray(format="rgb24")
    _bits(*planes(frame), tabs.cand, np.arange(h), np.arange(w), bits)
    return tabs if np.array_equal(mine, rgb) and np.array_equal(bits[0], classify(rgb)) else None


def same_kind(frame, first) -> bool:
    """Whether ``frame`` has ``first``'s pixel format, size and colour tags."""
    return (
        frame.format.name == first.format.name
        and frame.width == first.width
        and frame.height == first.height
        and frame.colorspace == first.colorspace
        and frame.color_range == first.color_range
    )


def planes(frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``frame``'s planes, no copy: Y ``(h, line_size)``, U and V ``(h / 2, line_size)``
    uint8 views (valid while ``frame`` lives), whole lines: the columns past the
    frame's width (``w``, or ``w / 2``) are padding, never read. Contiguous, so that
    the compiled readers index them without a column stride."""
    out = []
    for plane, h in zip(
        frame.planes, (frame.height, frame.height // 2, frame.height // 2), strict=True
    ):
        buf = np.frombuffer(plane, np.uint8)
        out.append(buf[: h * plane.line_size].reshape(h, plane.line_size))
    return out[0], out[1], out[2]


@njit(cache=True, nogil=True)
def fill_boxes(Y, U, V, r, g, b, boxes, out) -> None:
    """Write the RGB of each box's pixels into ``out``.

    Parameters
    ----------
    Y : (h, w) uint8; U, V : (h / 2, w / 2) uint8
    r, g, b : the tables of :class:`Tables`
    boxes : (k, >= 4) int64, rows ``y0, y1, x0, x1`` (half-open, full-resolution px)
    out : (h, w, 3) uint8, RGB; only the boxes' pixels are written
    """
    for i in range(boxes.shape[0]):
        for yy in range(boxes[i, 0], boxes[i, 1]):
            for xx in range(boxes[i, 2], boxes[i, 3]):
                y = Y[yy, xx]
                u = U[yy >> 1, xx >> 1]
                v = V[yy >> 1, xx >> 1]
                out[yy, xx, 0] = r[v, y]
                out[yy, xx, 1] = g[u, v, y]
                out[yy, xx, 2] = b[u, y]


@njit(cache=True, nogil=True)
def _bits(Y, U, V, cand, rows, cols, out) -> None:
    """``out[0, i, j]``: the candidate bits of pixel ``(rows[i], cols[j])``."""
    for i in range(rows.size):
        yy = rows[i]
        for j in range(cols.size):
            xx = cols[j]
            out[0, i, j] = cand[U[yy >> 1, xx >> 1], V[yy >> 1, xx >> 1], Y[yy, xx]]


@njit(cache=True, nogil=True)
def _masks(Y, U, V, cand, chroma, rows, cols, out) -> None:
    """``out[j, i, k]``: 255 where pixel ``(rows[i], cols[k])`` has candidate bit ``j``,
    else 0; the table is read only where ``chroma`` says the pixel's chroma may be."""
    out[:] = 0
    for i in range(rows.size):
        yy = rows[i]
        for k in range(cols.size):
            xx = cols[k]
            u = U[yy >> 1, xx >> 1]
            v = V[yy >> 1, xx >> 1]
            if not chroma[u, v]:
                continue
            bits = cand[u, v, Y[yy, xx]]
            if bits:
                for j in range(out.shape[0]):
                    if (bits >> j) & 1:
                        out[j, i, k] = 255


class RgbReader:
    """Per-thread scratch images of one video's frames, filled from their planes.

    Parameters
    ----------
    shape : (h, w) of the frames
    tabs : :class:`Tables`
    factor : the reduction of :meth:`masks`, as ``cv2.resize(..., fx=1 / factor,
        fy=1 / factor, interpolation=cv2.INTER_NEAREST)`` makes it
    n_colours : candidate colours (bits) in ``tabs.cand``
    """

    def __init__(self, shape: tuple[int, int], tabs: Tables, factor: int, n_colours: int) -> None:
        h, w = shape
        self.shape = (h, w)
        self.tabs = tabs
        self.factor = factor
        # the reduced image's source rows and columns, as cv2.resize picks them:
        # min(floor(i / fx), size - 1) over round(size * fx) samples
        fx = 1 / factor
        self._rows = np.minimum(np.floor(np.arange(round(h * fx)) * (1.0 / fx)), h - 1)
        self._cols = np.minimum(np.floor(np.arange(round(w * fx)) * (1.0 / fx)), w - 1)
        self._rows, self._cols = self._rows.astype(np.int64), self._cols.astype(np.int64)
        # candidate masks, (n_colours, h / f, w / f) uint8 0/255
        self._masks = np.zeros((n_colours, self._rows.size, self._cols.size), np.uint8)
        # RGB, (h, w, 3) uint8: only the pixels of the latest boxes are current
        self._full = np.zeros((h, w, 3), np.uint8)

    def masks(self, yuv) -> np.ndarray:
        """Each colour's candidate mask of the reduced image (valid until the next call)."""
        _masks(*yuv, self.tabs.cand, self.tabs.chroma, self._rows, self._cols, self._masks)
        return self._masks

    def boxes(self, yuv, boxes: np.ndarray) -> np.ndarray:
        """The full-resolution RGB image, current inside ``boxes`` ``(k, >= 4)``
        (rows ``y0, y1, x0, x1``) only; valid until the next call."""
        fill_boxes(*yuv, self.tabs.r, self.tabs.g, self.tabs.b, boxes, self._full)
        return self._full
