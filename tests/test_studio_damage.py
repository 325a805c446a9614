"""The studio's partial redraw (studio.damage): what changed between two ImGui frames."""

from __future__ import annotations

import numpy as np

from studio.damage import VERTEX, damage, list_shot, merge_rects

SIZE = (200, 100)


def _quad(x0, y0, x1, y1):
    """Vertices of an axis-aligned rectangle and its two triangles' indices (as ImGui's
    PrimRect lays them)."""
    v = np.zeros(4, VERTEX)
    v["pos"] = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return v, np.array([0, 1, 2, 0, 2, 3])


def _list(*quads, textures=None, clip=(0, 0, 200, 100)):
    """A draw list with one command per quad."""
    verts, idx, cmds = [], [], []
    for k, q in enumerate(quads):
        v, i = _quad(*q)
        cmds.append((clip, (textures or {}).get(k, 1), 6 * k, 6))
        idx.append(i + 4 * k)
        verts.append(v)
    return list_shot(np.concatenate(verts).tobytes(), np.concatenate(idx).astype(np.uint16), cmds)


def test_merge_rects_clips_rounds_and_merges_what_overlaps():
    assert merge_rects([], size=SIZE) == []
    out = merge_rects([(-5, 2.5, 10.2, 8), (5, 5, 20, 9)], size=SIZE)
    assert out == [(0, 2, 20, 9)]  # overlapping: one, rounded out, clipped at 0
    far = merge_rects([(0, 0, 10, 10), (150, 50, 160, 60)], size=SIZE, slack_px=10)
    assert sorted(far) == [(0, 0, 10, 10), (150, 50, 160, 60)]
    many = [(20 * k, 0, 20 * k + 5, 5) for k in range(10)]
    assert len(merge_rects(many, size=SIZE, max_rects=3, slack_px=0)) == 3


def test_damage_is_the_changed_commands_boxes_alone():
    a = _list((10, 10, 30, 20), (100, 40, 150, 90))
    assert damage(None, [a], size=SIZE) == [(0, 0, 200, 100)]
    assert damage([a], [a], size=SIZE) == []
    moved = _list((12, 10, 32, 20), (100, 40, 150, 90))  # the first one moved 2 px
    assert damage([a], [moved], size=SIZE) == [(10, 10, 32, 20)]
    # a texture rewritten: the commands drawing it, nothing else
    b = _list((10, 10, 30, 20), (100, 40, 150, 90), textures={1: 7})
    assert damage([b], [b], size=SIZE, changed_textures={7}) == [(100, 40, 150, 90)]
    # another number of lists or commands: everything they draw
    assert damage([a], [a, a], size=SIZE) == [(0, 0, 200, 100)]
    one = _list((10, 10, 30, 20))
    assert sorted(damage([a], [one], size=SIZE)) == [(10, 10, 30, 20), (100, 40, 150, 90)]


def test_a_quad_covers_its_pixels_and_a_clip_cuts_boxes():
    shot = _list((10.0, 10.0, 30.0, 20.0), clip=(0, 0, 25, 100))
    assert tuple(shot.boxes[0]) == (10, 10, 25, 20)
    assert tuple(shot.covers[0]) == (10, 10, 25, 20)
    # two triangles that do not share a diagonal leave part of the box unfilled
    v, _ = _quad(10, 10, 30, 20)
    odd = list_shot(
        v.tobytes(), np.array([0, 1, 2, 1, 2, 3], np.uint16), [((0, 0, 200, 100), 1, 0, 6)]
    )
    assert tuple(odd.covers[0]) == (0, 0, 0, 0)
