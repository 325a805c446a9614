"""Redrawing only what changed: where one ImGui frame's draw data differs from the last.

Pure functions on snapshots of the draw lists (:class:`ListShot`). A rectangle is
``(x0, y0, x1, y1)`` framebuffer pixels, y down, ``x1``/``y1`` exclusive. Redrawing every
draw command clipped to the damaged rectangles gives, pixel for pixel, the full redraw:
outside them nothing drawn has changed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: ImGui's ``ImDrawVert``: position, texture coordinate, packed colour (20 bytes).
VERTEX = np.dtype([("pos", "<f4", 2), ("uv", "<f4", 2), ("col", "<u4")])


@dataclass(frozen=True, eq=False)
class ListShot:
    """One draw list of a frame.

    Attributes
    ----------
    keys : tuple of bytes
        Per command, what it draws (its vertices, its indices relative to its first
        vertex, its clip rectangle and texture): equal keys draw equal pixels.
    boxes : (n, 4) float
        Per command, the pixels it can touch: its vertices' extent within its clip
        rectangle (empty boxes have ``x1 <= x0``).
    textures : tuple of int
        Per command, the texture it samples.
    clips : (n, 4) float
        Per command, its clip rectangle.
    covers : (n, 4) float
        Per command that is one axis-aligned rectangle (an image), the pixels it fills
        all of; empty otherwise.
    offsets, counts : tuple of int
        Per command, its first index and its number of indices.
    """

    keys: tuple[bytes, ...]
    boxes: np.ndarray
    textures: tuple[int, ...]
    clips: np.ndarray
    covers: np.ndarray
    offsets: tuple[int, ...]
    counts: tuple[int, ...]


def list_shot(vtx: bytes, idx: np.ndarray, cmds, *, scale=(1.0, 1.0), opaque=None) -> ListShot:
    """Snapshot of a draw list: ``vtx`` its vertex bytes (:data:`VERTEX`), ``idx`` its
    indices, ``cmds`` ``(clip_rect, texture_id, idx_offset, elem_count)`` per command,
    in index order; ``scale`` display to framebuffer pixels. ``covers`` is worked out
    for the commands drawing a texture of ``opaque`` (default: any)."""
    cmds = [c for c in cmds if c[3] > 0]
    opaque = _Every() if opaque is None else opaque
    k = np.asarray(scale, float)
    clips = np.array([c[0] for c in cmds], float).reshape(-1, 4) * np.tile(k, 2)
    boxes = clips.copy()
    covers = np.zeros_like(clips)
    keys = []
    if cmds:
        idx = np.asarray(idx, np.int64)
        pos = np.frombuffer(vtx, VERTEX)["pos"].astype(float) * k
        corners = pos[idx]
        starts = np.array([c[2] for c in cmds])
        # reduceat runs each command to the next one's first index
        lo = np.minimum.reduceat(corners, starts)
        hi = np.maximum.reduceat(corners, starts)
        # a pixel is drawn when its centre is inside: these hold every one drawn
        boxes[:, :2] = np.maximum(clips[:, :2], np.floor(lo))
        boxes[:, 2:] = np.minimum(clips[:, 2:], np.ceil(hi))
        for n, c in enumerate(cmds):
            if c[3] == 6 and c[1] in opaque and _fills(corners[c[2] : c[2] + 6], lo[n], hi[n]):
                covers[n, :2] = np.maximum(np.ceil(lo[n] - 0.5), np.ceil(clips[n, :2]))
                covers[n, 2:] = np.minimum(np.ceil(hi[n] - 0.5), np.floor(clips[n, 2:]))
        first = np.minimum.reduceat(idx, starts)
        last = np.maximum.reduceat(idx, starts)
        size = VERTEX.itemsize
        for c, clip, a, b in zip(cmds, clips, first, last, strict=True):
            own = idx[c[2] : c[2] + c[3]] - a
            head = np.array([*clip, c[1]], np.float64).tobytes()
            keys.append(b"".join((head, vtx[a * size : (b + 1) * size], own.tobytes())))
    return ListShot(
        keys=tuple(keys),
        boxes=boxes,
        textures=tuple(int(c[1]) for c in cmds),
        clips=clips,
        covers=covers,
        offsets=tuple(int(c[2]) for c in cmds),
        counts=tuple(int(c[3]) for c in cmds),
    )


class _Every:
    def __contains__(self, item) -> bool:
        return True


def _fills(tris: np.ndarray, lo, hi) -> bool:
    """Whether two triangles (``(6, 2)`` corners) fill the rectangle ``lo``-``hi``: all
    their corners are its, and they share one of its diagonals."""
    if not (
        np.isin(tris[:, 0], (lo[0], hi[0])).all() and np.isin(tris[:, 1], (lo[1], hi[1])).all()
    ):
        return False
    a, b = ({tuple(p) for p in t} for t in (tris[:3], tris[3:]))
    shared = list(a & b)
    if len(a) != 3 or len(b) != 3 or len(shared) != 2:
        return False
    (x0, y0), (x1, y1) = shared
    return x0 != x1 and y0 != y1


def _live(rows: np.ndarray) -> np.ndarray:
    return rows[(rows[:, 2] > rows[:, 0]) & (rows[:, 3] > rows[:, 1])]


def _changed(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The pixels that commands drawn at ``old`` boxes and now at ``new`` ones (row for
    row) may have changed: each pair's union where they overlap (a line that moved, a
    text that changed), both boxes where they do not."""
    old, new = np.asarray(old).reshape(-1, 4), np.asarray(new).reshape(-1, 4)
    lo, hi = np.maximum(old[:, :2], new[:, :2]), np.minimum(old[:, 2:], new[:, 2:])
    touch = (lo < hi).all(axis=1)
    union = np.concatenate(
        [np.minimum(old[:, :2], new[:, :2]), np.maximum(old[:, 2:], new[:, 2:])], 1
    )
    return np.concatenate([union[touch], _live(old[~touch]), _live(new[~touch])])


def damage(prev, cur, *, size, changed_textures=()) -> list[tuple[int, int, int, int]]:
    """The rectangles to redraw going from frame ``prev`` to ``cur`` (lists of
    :class:`ListShot`); ``changed_textures`` are textures rewritten since ``prev`` was
    drawn. No ``prev``, or another number of lists: the whole ``size`` (w, h).

    A list with as many commands as before damages the boxes of the commands that
    changed (old and new); another number of commands, all of its boxes.
    """
    w, h = size
    if prev is None or len(prev) != len(cur):
        return [(0, 0, int(w), int(h))]
    rects = [np.zeros((0, 4))]
    changed = set(changed_textures)
    for old, new in zip(prev, cur, strict=True):
        if len(old.keys) != len(new.keys):
            rects += [_live(old.boxes), _live(new.boxes)]
            continue
        moved = np.array([a != b for a, b in zip(old.keys, new.keys, strict=True)], bool)
        if moved.any():
            rects.append(_changed(old.boxes[moved], new.boxes[moved]))
        if changed:
            rewritten = np.array([t in changed for t in new.textures], bool) & ~moved
            rects.append(_live(new.boxes[rewritten]))
    return merge_rects(np.concatenate(rects), size=size)


def _areas(r: np.ndarray) -> np.ndarray:
    return np.maximum(r[..., 2] - r[..., 0], 0) * np.maximum(r[..., 3] - r[..., 1], 0)


def merge_rects(rects, *, size, max_rects: int = 8, slack_px: float = 512.0):
    """``rects`` clipped to ``size``, rounded out to whole pixels, and merged: two that
    overlap, or whose union costs at most ``slack_px`` more pixels than the two, become
    one; at most ``max_rects`` are left (the cheapest merges first)."""
    w, h = size
    if not len(rects):
        return []
    r = np.asarray(rects, float).reshape(-1, 4)
    r = np.concatenate([np.floor(r[:, :2]), np.ceil(r[:, 2:])], axis=1)
    r = np.clip(r, 0, [w, h, w, h])
    r = np.unique(r[(r[:, 2] > r[:, 0]) & (r[:, 3] > r[:, 1])], axis=0)
    while len(r) > 1:
        # the cost of every pair's union: its pixels beyond the two rectangles'
        lo = np.minimum(r[:, None, :2], r[None, :, :2])
        hi = np.maximum(r[:, None, 2:], r[None, :, 2:])
        area = _areas(r)
        extra = _areas(np.concatenate([lo, hi], axis=-1)) - area[:, None] - area[None, :]
        extra[np.tril_indices(len(r))] = np.inf
        i, j = np.unravel_index(np.argmin(extra), extra.shape)
        if extra[i, j] > slack_px and len(r) <= max_rects:
            break
        union = np.concatenate([lo[i, j], hi[i, j]])
        r = np.vstack([np.delete(r, [i, j], axis=0), union])
    return [tuple(int(v) for v in row) for row in r]


def intersect(a, b):
    """The overlap of two rectangles, or None."""
    r = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return r if r[2] > r[0] and r[3] > r[1] else None
