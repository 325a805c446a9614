"""Drawing the ImGui panels: only the rectangles that changed since the last frame.

On llvmpipe every pixel is paid for: a 1280x720 frame of panels costs tens of ms, while
a frame of playback changes the two pictures, the timeline and a few lines. Where the
window's back buffer keeps its content over a swap (checked once,
:func:`back_buffer_kept`), :class:`PanelRenderer` redraws the damaged rectangles alone
(:func:`studio.damage.damage`); elsewhere every frame whole.
"""

from __future__ import annotations

import ctypes

import numpy as np
from imgui_bundle import imgui
from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer

from .damage import VERTEX, damage, intersect, list_shot


def back_buffer_kept(wnd) -> bool:
    """Whether what is drawn into ``wnd``'s back buffer is still there after a swap (a
    copying swap, as Mesa's software drivers do; a flipping one gives the older buffer
    back). Draws two frames to find out."""
    ctx = wnd.ctx
    w, h = wnd.buffer_size
    if w < 4 or h < 4:
        return False
    wnd.use()
    ctx.scissor = None
    ctx.clear(1.0, 0.0, 0.0, 1.0)
    wnd.swap_buffers()
    ctx.clear(0.0, 1.0, 0.0, 1.0, viewport=(0, 0, w // 2, h))
    wnd.swap_buffers()
    data = wnd.fbo.read(components=3, alignment=1)
    px = np.frombuffer(data, np.uint8).reshape(h, w, 3)[h // 2]
    return bool((px[w // 4] == (0, 255, 0)).all() and (px[3 * w // 4] == (255, 0, 0)).all())


class PanelRenderer(ModernglWindowRenderer):
    """moderngl-window's ImGui renderer (its events, fonts and textures) drawing only
    what changed: :meth:`render` takes the textures rewritten since the last frame.

    Parameters
    ----------
    partial : bool
        Redraw the damaged rectangles alone (the back buffer must be kept over swaps);
        False: every frame whole.
    clear_colour : (r, g, b)
        Behind the panels.

    Textures named in :attr:`opaque` are drawn without blending, and an image of one
    that fills a damaged rectangle hides what is drawn before it there.
    """

    def __init__(self, window, *, partial: bool, clear_colour=(0.12, 0.12, 0.13)) -> None:
        super().__init__(window)
        self.partial, self.clear_colour = partial, tuple(clear_colour)
        #: textures drawn without blending (opaque images: their alpha is ignored)
        self.opaque: set[int] = set()
        self._prev = self._prev_whole = None
        self._prev_size = None
        self.full_next = True
        self.drawn_px = 0  # pixels redrawn by the last frame
        self._vbo = self.ctx.buffer(reserve=VERTEX.itemsize * 65536, dynamic=True)
        self._ibo = self.ctx.buffer(reserve=4 * 65536, dynamic=True)
        self._vao32 = self.ctx.vertex_array(
            self._prog,
            [(self._vbo, "2f 2f 4f1", "Position", "UV", "Color")],
            index_buffer=self._ibo,
            index_element_size=4,
        )

    def render(self, draw_data, *, changed_textures=()) -> list[tuple[int, int, int, int]]:
        """Draw ``draw_data`` where it differs from the last frame (textures in
        ``changed_textures`` count as changed); returns the rectangles drawn."""
        io = self.io
        dw, dh = io.display_size
        sx, sy = io.display_framebuffer_scale
        fb = (int(dw * sx), int(dh * sy))
        if fb[0] == 0 or fb[1] == 0:
            return []
        shots, wholes, vtx, idx = self._command_lists(draw_data, scale=(sx, sy))
        if not self.partial or self.full_next or fb != self._prev_size:
            rects = [(0, 0, *fb)]
        else:
            rects = damage(self._prev, shots, size=fb, changed_textures=changed_textures)
        self._prev, self._prev_whole = shots, wholes
        self._prev_size, self.full_next = fb, False
        self._last_rects = rects
        self.drawn_px = sum((r[2] - r[0]) * (r[3] - r[1]) for r in rects)
        if not rects:
            return []
        self._upload(b"".join(vtx), np.concatenate(idx) if idx else np.zeros(0, np.uint32))
        self.projMat.value = (2.0 / dw, 0, 0, 0, 0, -2.0 / dh, 0, 0, 0, 0, -1, 0, -1, 1, 0, 1)
        self._draw_rects(rects, shots, idx, fb_height=fb[1])
        return rects

    def _command_lists(self, draw_data, *, scale):
        """The frame's ImGui command lists: their snapshots (:func:`list_shot`, the last
        frame's reused where a list is as it was), their raw contents (to compare next
        frame), vertex bytes and indices (offset into one buffer)."""
        shots, wholes, vtx, idx = [], [], [], []
        base = 0
        index_type = np.uint16 if imgui.INDEX_SIZE == 2 else np.uint32
        for cl in draw_data.cmd_lists:
            nv, ni = cl.vtx_buffer.size(), cl.idx_buffer.size()
            v = ctypes.string_at(cl.vtx_buffer.data_address(), nv * VERTEX.itemsize)
            i = np.frombuffer(
                ctypes.string_at(cl.idx_buffer.data_address(), ni * imgui.INDEX_SIZE), index_type
            )
            cmds = [
                (_rect4(c.clip_rect), int(c.texture_id), c.idx_offset, c.elem_count)
                for c in cl.cmd_buffer
            ]
            whole = (v, i.tobytes(), tuple(cmds), scale)
            k, prev = len(shots), self._prev_whole or ()
            same = k < len(prev) and prev[k] == whole  # the list as it was: its snapshot too
            shots.append(
                self._prev[k] if same else list_shot(v, i, cmds, scale=scale, opaque=self.opaque)
            )
            wholes.append(whole)
            vtx.append(v)
            idx.append(i.astype(np.uint32) + base)
            base += nv
        return shots, wholes, vtx, idx

    def _draw_rects(self, rects, shots, idx, *, fb_height: int) -> None:
        """Draw, inside each damaged rectangle, the commands that touch it, in order."""
        import moderngl

        ctx = self.ctx
        ctx.enable_only(moderngl.BLEND)
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        firsts = np.cumsum([0] + [len(i) for i in idx])
        # every command of the frame, in drawing order, as flat arrays
        boxes = np.concatenate([sh.boxes for sh in shots] + [np.zeros((0, 4))])
        clips = np.concatenate([sh.clips for sh in shots] + [np.zeros((0, 4))])
        covers = np.concatenate([sh.covers for sh in shots] + [np.zeros((0, 4))])
        textures = [t for sh in shots for t in sh.textures]
        starts = [int(f) + o for sh, f in zip(shots, firsts, strict=False) for o in sh.offsets]
        counts = [c for sh in shots for c in sh.counts]
        opaque = np.array([t in self.opaque for t in textures], bool)
        for rect in rects:
            hit = np.flatnonzero(_touches(boxes, rect))
            # an opaque image that fills the rectangle hides what is drawn before it
            c = covers[hit]
            fill = opaque[hit] & (c[:, 0] <= rect[0]) & (c[:, 1] <= rect[1])
            fill &= (c[:, 2] >= rect[2]) & (c[:, 3] >= rect[3])
            if fill.any():
                hit = hit[np.flatnonzero(fill)[-1] :]
            else:
                ctx.scissor = None
                ctx.clear(*self.clear_colour, 1.0, viewport=_gl_box(rect, fb_height))
            for k in hit.tolist():
                clip = intersect(clips[k], rect)
                ctx.scissor = _gl_box(tuple(round(v) for v in clip), fb_height)
                if opaque[k]:
                    ctx.disable(moderngl.BLEND)
                self._textures[textures[k]].use(0)
                self._vao32.render(moderngl.TRIANGLES, vertices=counts[k], first=starts[k])
                if opaque[k]:
                    ctx.enable(moderngl.BLEND)
        ctx.scissor = None

    def _upload(self, vtx: bytes, idx: np.ndarray) -> None:
        # a fresh store each frame: llvmpipe need not wait for the last frame's draws
        for buf, data in ((self._vbo, vtx), (self._ibo, idx.tobytes())):
            buf.orphan(max(len(data), buf.size))
            buf.write(data)

    def shutdown(self) -> None:
        for obj in (self._vao32, self._vbo, self._ibo):
            obj.release()
        super().shutdown()


def _touches(boxes: np.ndarray, rect) -> np.ndarray:
    """Which ``boxes`` overlap ``rect``."""
    return (
        (boxes[:, 0] < rect[2])
        & (boxes[:, 2] > rect[0])
        & (boxes[:, 1] < rect[3])
        & (boxes[:, 3] > rect[1])
    )


def _gl_box(rect, fb_height: int) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` y down as OpenGL's ``(x, y, w, h)`` y up."""
    x0, y0, x1, y1 = (int(v) for v in rect)
    return x0, fb_height - y1, x1 - x0, y1 - y0


def _rect4(v) -> tuple[float, float, float, float]:
    return (v.x, v.y, v.z, v.w)
