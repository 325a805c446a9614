"""The render's frames kept as textures while one motion is shown: a playing loop draws
each frame once (llvmpipe pays several ms a frame for the renderer), then shows it again
from here."""

from __future__ import annotations

from collections.abc import Hashable


class ViewCache:
    """Textures of ``size`` (``components`` 8-bit channels, nearest texels) keyed by
    what they show, at most ``budget_bytes`` of them; a texture freed by :meth:`clear`
    is reused.

    ``on_new(texture)`` and ``on_release(texture)`` are called as textures are made and
    released (the window registers them with its ImGui renderer).
    """

    def __init__(
        self, ctx, size, *, components: int = 4, budget_bytes: int = 128 << 20, on_new, on_release
    ) -> None:
        self.ctx, self.size, self.components = ctx, tuple(size), components
        # (llvmpipe keeps 3 channels in 4 bytes)
        self.capacity = max(1, budget_bytes // (4 * self.size[0] * self.size[1]))
        self._on_new, self._on_release = on_new, on_release
        self._kept: dict[Hashable, object] = {}
        self._free: list = []

    def __len__(self) -> int:
        return len(self._kept)

    def get(self, key: Hashable):
        """The texture showing ``key``, or None."""
        return self._kept.get(key)

    def slot(self, key: Hashable):
        """A texture to draw ``key`` into (kept under ``key`` from now on); None when
        the budget is spent."""
        if key in self._kept:
            return self._kept[key]
        if self._free:
            tex = self._free.pop()
        elif len(self._kept) < self.capacity:
            import moderngl

            tex = self.ctx.texture(self.size, self.components)
            tex.filter = moderngl.NEAREST, moderngl.NEAREST
            self._on_new(tex)
        else:
            return None
        self._kept[key] = tex
        return tex

    def clear(self) -> None:
        """Forget every frame kept (their textures are reused)."""
        self._free += self._kept.values()
        self._kept.clear()

    def release(self) -> None:
        self.clear()
        for tex in self._free:
            self._on_release(tex)
            tex.release()
        self._free = []
