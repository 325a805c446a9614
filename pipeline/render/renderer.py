"""Offscreen moderngl renderer: backdrop, ground, stairs and instanced capsules, MSAA."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .context import gl_context
from .shaders import (
    BACKDROP_FS,
    BACKDROP_VS,
    CAPSULE_FS,
    CAPSULE_VS,
    COMPOSITE_FS,
    COMPOSITE_VS,
)
from .view import View

# One capsule instance: p0 (2), p1 (2), radius, depth, rgba (4), mode -> 11 float32.
INSTANCE_FLOATS = 11
MODE_SHADED, MODE_SOFT, MODE_FLAT = 0.0, 1.0, 2.0
_ARC_SEGMENTS = 16
REGION_UNIT = 2  # texture unit of the resolved MSAA region (0, 1: wall and floor)


def capsule_row(p0, p1, radius_m: float, depth: float, rgba, mode: float = MODE_SHADED):
    """One instance row (see ``INSTANCE_FLOATS``); ``depth`` in (0, 1), smaller is nearer."""
    return [p0[0], p0[1], p1[0], p1[1], radius_m, depth, *rgba, mode]


def _capsule_template() -> tuple[np.ndarray, np.ndarray]:
    """Triangle-fan template: a midpoint and two half circles, as vertices and indices."""
    half = np.linspace(-np.pi / 2, np.pi / 2, _ARC_SEGMENTS + 1)
    rim = [(1.0, a) for a in half] + [(0.0, a + np.pi) for a in half]
    verts = np.array([(-1.0, 0.0), *rim], dtype="f4")
    k = len(rim)
    idx = np.array([(0, 1 + i, 1 + (i + 1) % k) for i in range(k)], dtype="i4")
    return verts, idx


@dataclass(frozen=True)
class Backdrop:
    """Colours of the wall and floor; optional wall / floor textures (uint8 RGB arrays)."""

    sky_top: tuple[float, float, float] = (0.88, 0.90, 0.93)
    sky_bottom: tuple[float, float, float] = (0.88, 0.90, 0.93)
    floor_near: tuple[float, float, float] = (0.55, 0.56, 0.58)
    floor_far: tuple[float, float, float] = (0.72, 0.73, 0.74)
    stair_colour: tuple[float, float, float] = (0.62, 0.60, 0.57)
    grid_m: float = 0.5
    wall_texture: np.ndarray | None = None
    floor_texture: np.ndarray | None = None
    texture_tile_m: float = 2.0


class Renderer:
    """Draws frames of ``width`` x ``height`` px and reads them back as arrays.

    Parameters
    ----------
    width, height : int
        Frame size in pixels.
    samples : int
        MSAA samples (clamped to what the driver offers).
    ctx : moderngl.Context, optional
        Where to draw (a window's context); default the headless EGL one.
    """

    def __init__(
        self,
        width: int,
        height: int,
        *,
        samples: int = 4,
        backdrop: Backdrop | None = None,
        ctx=None,
    ) -> None:
        if width < 16 or height < 16:
            raise ValueError(f"frame size {width}x{height} is too small")
        self.width, self.height = int(width), int(height)
        self.backdrop = backdrop or Backdrop()
        ctx = self.ctx = ctx if ctx is not None else gl_context()
        self.samples = int(min(samples, ctx.max_samples)) if samples > 1 else 0
        # the whole frame at one sample; with MSAA the figure's bounding box is drawn
        # again, multisampled, and pasted in (a full-frame MSAA target costs ~2x here)
        self._plain = ctx.framebuffer(color_attachments=[ctx.renderbuffer((width, height), 4)])
        self._region_size = (0, 0)
        self._caps = ctx.program(vertex_shader=CAPSULE_VS, fragment_shader=CAPSULE_FS)
        self._comp = ctx.program(vertex_shader=COMPOSITE_VS, fragment_shader=COMPOSITE_FS)
        self._comp_quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
        self._comp_vao = ctx.vertex_array(self._comp, [(self._comp_quad, "2f", "pos")])
        self._comp["region"].value = REGION_UNIT
        if self.samples:
            self._comp["samples"].value = self.samples
        self._back = ctx.program(vertex_shader=BACKDROP_VS, fragment_shader=BACKDROP_FS)
        verts, idx = _capsule_template()
        self._tmpl = ctx.buffer(verts.tobytes())
        self._idx = ctx.buffer(idx.tobytes())
        self._inst = ctx.buffer(reserve=INSTANCE_FLOATS * 4 * 256, dynamic=True)
        self._inst_capacity = 256
        self._caps_vao = self._make_capsule_vao()
        self._quad = ctx.buffer(reserve=7 * 4 * 6 * 512, dynamic=True)
        self._back_vao = ctx.vertex_array(
            self._back, [(self._quad, "2f 4f 1f", "pos", "colour", "tex")]
        )
        self._textures = []
        b = self.backdrop
        if b.wall_texture is not None and b.floor_texture is not None:
            for unit, img in ((0, b.wall_texture), (1, b.floor_texture)):
                tex = ctx.texture(
                    (img.shape[1], img.shape[0]),
                    3,
                    np.ascontiguousarray(img[::-1], dtype=np.uint8).tobytes(),
                )
                tex.repeat_x = tex.repeat_y = True
                tex.build_mipmaps()
                self._textures.append((unit, tex))
        self._set_backdrop_uniforms()

    def _make_capsule_vao(self):
        return self.ctx.vertex_array(
            self._caps,
            [
                (self._tmpl, "2f", "tmpl"),
                (self._inst, "2f 2f 1f 4x 4f 1f/i", "p0", "p1", "radius", "colour", "mode"),
            ],
            index_buffer=self._idx,
        )

    def _set_backdrop_uniforms(self) -> None:
        if self._textures:
            self._back["wall_tex"].value, self._back["floor_tex"].value = 0, 1
            self._back["tex_m"].value = float(self.backdrop.texture_tile_m)
        light = np.array([-0.45, 0.65, 0.62])
        self._caps["light_dir"].value = tuple(light / np.linalg.norm(light))

    def _backdrop_vertices(
        self, view: View, ground_y_m: float, treads: list[tuple[float, float, float]]
    ) -> np.ndarray:
        """Triangles of wall, floor, grid, ground line and stairs: ``(k, 7)`` pos, rgba, tex."""
        b = self.backdrop
        px = 1.0 / view.px_per_m
        cx, cy = view.centre_xy_m
        x0, x1 = cx - (self.width / 2 + 2) * px, cx + (self.width / 2 + 2) * px
        y0, y1 = cy - (self.height / 2 + 2) * px, cy + (self.height / 2 + 2) * px
        tex_wall, tex_floor = (1.0, 2.0) if self._textures else (0.0, 0.0)
        tris: list[list[float]] = []

        def quad(xa, xb, ya, yb, c_bottom, c_top, tex=0.0):
            lo = [*c_bottom, tex]
            hi = [*c_top, tex]
            tris.extend(
                [
                    [xa, ya, *lo],
                    [xb, ya, *lo],
                    [xa, yb, *hi],
                    [xb, ya, *lo],
                    [xb, yb, *hi],
                    [xa, yb, *hi],
                ]
            )

        g = min(max(ground_y_m, y0), y1)
        if self._textures or b.sky_top != b.sky_bottom:
            quad(x0, x1, g, y1, (*b.sky_bottom, 1.0), (*b.sky_top, 1.0), tex_wall)
        # (a plain wall is the clear colour: a full-screen MSAA fill costs ~6 ms on llvmpipe)
        quad(x0, x1, y0, g, (*b.floor_near, 1.0), (*b.floor_far, 1.0), tex_floor)
        if b.grid_m > 0:
            for k in range(int(np.floor(x0 / b.grid_m)), int(np.ceil(x1 / b.grid_m)) + 1):
                x = k * b.grid_m
                quad(x - 0.5 * px, x + 0.5 * px, y0, g, (0, 0, 0, 0.15), (0, 0, 0, 0.15))
        line = (0.0, 0.0, 0.0, 0.45)
        quad(x0, x1, ground_y_m - 0.75 * px, ground_y_m + 0.75 * px, line, line)
        for xa, xb, h in treads:
            quad(xa, xb, ground_y_m, h, (*b.stair_colour, 1.0), (*b.stair_colour, 1.0))
            quad(xa, xb, h - 0.75 * px, h + 0.75 * px, line, line)
            quad(xa - 0.75 * px, xa + 0.75 * px, ground_y_m, h, line, line)
        return np.asarray(tris, dtype="f4")

    def _upload(self, rows: np.ndarray) -> int:
        rows = np.ascontiguousarray(rows, dtype="f4").reshape(-1, INSTANCE_FLOATS)
        if rows.shape[0] > self._inst_capacity:
            self._inst_capacity = int(2 ** np.ceil(np.log2(rows.shape[0])))
            self._inst.orphan(self._inst_capacity * INSTANCE_FLOATS * 4)
        self._inst.write(rows.tobytes())
        return rows.shape[0]

    def _draw_instances(self, rows: np.ndarray | None) -> None:
        if rows is None or len(rows) == 0:
            return
        n = self._upload(rows)
        self._caps_vao.render(instances=n)

    def draw(
        self,
        view: View,
        opaque: np.ndarray,
        *,
        translucent: np.ndarray | None = None,
        overlay: np.ndarray | None = None,
        ground_y_m: float = 0.0,
        treads: list[tuple[float, float, float]] = (),
    ) -> None:
        """Draw one frame (read it with :meth:`read`).

        Parameters
        ----------
        view : View
        opaque : (n, 11) float
            Capsule rows (:func:`capsule_row`).
        translucent : (m, 11) float, optional
            Rows with alpha < 1 (ghost figure, shadows). All rows are drawn back to
            front by their depth (painter's algorithm) and alpha-blended.
        overlay : (k, 11) float, optional
            Rows drawn last, over everything, at one sample with the shader's edge
            anti-aliasing (a ghost figure: it then adds nothing to the MSAA area).
        treads : list of (x0_m, x1_m, height_m)
            Stair treads drawn as solid blocks down to the ground.
        """
        import moderngl

        ctx = self.ctx
        scale, offset = view.ndc_scale_offset()
        # drawn upside down, so that read-back rows come top first with no flip copy
        scale, offset = scale * (1.0, -1.0), offset * (1.0, -1.0)
        self._caps["px_m"].value = 1.0 / view.px_per_m
        for unit, tex in self._textures:
            tex.use(location=unit)
        verts = self._backdrop_vertices(view, ground_y_m, list(treads)[:64])
        if verts.nbytes > self._quad.size:
            self._quad.orphan(2 * verts.nbytes)
        self._quad.write(verts.tobytes())
        # painter's algorithm: every row back to front (no depth buffer: on llvmpipe
        # its MSAA clear and per-sample tests cost more than sorting ~50 rows)
        rows = [np.asarray(opaque, "f4").reshape(-1, INSTANCE_FLOATS)]
        if translucent is not None and len(translucent):
            rows.append(np.asarray(translucent, "f4").reshape(-1, INSTANCE_FLOATS))
        rows = np.concatenate(rows)
        rows = rows[np.argsort(-rows[:, 5], kind="stable")]
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        region = self._figure_box(view, rows) if self.samples and len(rows) else None
        self._pass(
            self._plain,
            (self.width, self.height),
            scale,
            offset,
            len(verts),
            None if region else rows,
        )
        if region is not None:
            self._draw_region(region, rows, scale, offset)
        if overlay is not None and len(overlay):
            top = np.asarray(overlay, "f4").reshape(-1, INSTANCE_FLOATS)
            self._plain.use()
            ctx.viewport = (0, 0, self.width, self.height)
            self._caps["scale"].value = tuple(scale)
            self._caps["offset"].value = tuple(offset)
            self._draw_instances(top[np.argsort(-top[:, 5], kind="stable")])

    def _draw_region(self, region, rows: np.ndarray, scale, offset) -> None:
        """The figure's ``rows`` in the pixel box ``region`` (col, row, w, h) of the
        frame: multisampled, resolved and laid over the frame drawn so far."""
        import moderngl

        ctx = self.ctx
        # the figure alone, multisampled over transparency (premultiplied colour and
        # coverage), resolved and laid over the frame in one shader pass: the
        # backdrop is never drawn at 4 samples, and a resolving blit (slow on
        # llvmpipe) is not needed
        c0, r0, w, h = region
        msaa, texture = self._region_fbo(w, h)
        k = np.array([self.width / w, self.height / h])
        corner = np.array([2 * c0 / self.width - 1, 2 * r0 / self.height - 1])
        ctx.blend_func = (
            moderngl.SRC_ALPHA,
            moderngl.ONE_MINUS_SRC_ALPHA,
            moderngl.ONE,
            moderngl.ONE_MINUS_SRC_ALPHA,
        )
        self._pass(msaa, (w, h), scale * k, (offset - corner) * k - 1, 0, rows, transparent=True)
        self._plain.use()
        ctx.viewport = (c0, r0, w, h)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        texture.use(location=REGION_UNIT)
        self._comp["origin"].value = (c0, r0)
        self._comp_vao.render(moderngl.TRIANGLE_STRIP)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA

    def _pass(
        self, fbo, size, scale, offset, n_back: int, rows, *, transparent: bool = False
    ) -> None:
        """Into ``fbo``: the backdrop's first ``n_back`` vertices, then ``rows``; cleared to
        the sky colour, or to transparent black (``transparent``)."""
        import moderngl

        ctx = self.ctx
        fbo.use()
        ctx.viewport = (0, 0, *size)
        if transparent:
            ctx.clear(0.0, 0.0, 0.0, 0.0)
        else:
            ctx.clear(*self.backdrop.sky_top, 1.0)
        for prog in (self._caps, self._back):
            prog["scale"].value = tuple(scale)
            prog["offset"].value = tuple(offset)
        if n_back:
            self._back_vao.render(moderngl.TRIANGLES, vertices=n_back)
        if rows is not None and len(rows):
            self._draw_instances(rows)

    def _figure_box(self, view: View, rows: np.ndarray) -> tuple[int, int, int, int] | None:
        """Pixel box ``(col, row, w, h)`` holding every capsule (+ a 4 px margin)."""
        r = rows[:, 4:5]
        lo = np.minimum(rows[:, 0:2], rows[:, 2:4]) - r
        hi = np.maximum(rows[:, 0:2], rows[:, 2:4]) + r
        a = view.to_px(lo.min(axis=0))
        b = view.to_px(hi.max(axis=0))
        c0 = int(np.clip(np.floor(min(a[0], b[0])) - 4, 0, self.width))
        c1 = int(np.clip(np.ceil(max(a[0], b[0])) + 5, 0, self.width))
        r0 = int(np.clip(np.floor(min(a[1], b[1])) - 4, 0, self.height))
        r1 = int(np.clip(np.ceil(max(a[1], b[1])) + 5, 0, self.height))
        if c1 - c0 < 2 or r1 - r0 < 2:
            return None
        return c0, r0, c1 - c0, r1 - r0

    def _region_fbo(self, w: int, h: int):
        """The MSAA framebuffer and its multisampled texture, at least ``w`` x ``h`` (grown
        in 64 px steps)."""
        if w > self._region_size[0] or h > self._region_size[1]:
            size = (
                (max(w, self._region_size[0]) + 63) // 64 * 64,
                (max(h, self._region_size[1]) + 63) // 64 * 64,
            )
            size = (min(size[0], self.width), min(size[1], self.height))
            if self._region_size != (0, 0):
                for obj in self._region_pair:
                    obj.release()
            ctx = self.ctx
            texture = ctx.texture(size, 4, samples=self.samples)
            self._region_pair = (ctx.framebuffer(color_attachments=[texture]), texture)
            self._region_size = size
        return self._region_pair

    def read(self) -> np.ndarray:
        """The last drawn frame, ``(height, width, 3)`` uint8, row 0 at the top."""
        import cv2

        # RGBA is what the framebuffer holds: read as is and dropped to RGB by OpenCV,
        # ~3x faster than llvmpipe packing RGB
        data = self._plain.read(components=4, alignment=1)
        rgba = np.frombuffer(data, dtype=np.uint8).reshape(self.height, self.width, 4)
        return cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)

    def copy_to(self, texture) -> None:
        """The last drawn frame into ``texture`` (``width`` x ``height``, same context);
        its texel row 0 is the image's top row."""
        self.ctx.copy_framebuffer(texture, self._plain)

    def render(self, view: View, opaque: np.ndarray, **kwargs) -> np.ndarray:
        """:meth:`draw` then :meth:`read`."""
        self.draw(view, opaque, **kwargs)
        return self.read()

    def release(self) -> None:
        if self._region_size != (0, 0):
            for obj in self._region_pair:
                obj.release()
        for obj in (
            self._plain,
            self._comp_vao,
            self._comp_quad,
            self._comp,
            self._tmpl,
            self._idx,
            self._inst,
            self._quad,
            self._caps_vao,
            self._back_vao,
            self._caps,
            self._back,
        ):
            obj.release()
        for _, tex in self._textures:
            tex.release()
