"""``rotosynth film``: a virtual side-view camera that films a motion as a real capture would.

The figure gets limb volume and the coloured disc markers of DESIGN.md; the far leg
is drawn behind the trunk and the near leg (so its markers hide when the legs
cross); the wall and floor are textured, the lighting uneven; each frame
integrates several sub-frame renders over the shutter time (motion blur), gets
sensor noise, and the clip is H.264-compressed. The truth beside the video:

* ``<stem>_truth.csv``: markers.csv layout; ``u_px, v_px`` the true disc centre
  (mean over the exposure) in the video's pixels, ``x_m, y_m`` the world point,
  ``ok`` 1 where the disc's centre and at least half the disc are visible, 0 where
  it is hidden;
* ``<stem>_motion.csv`` + ``.json``: the motion filmed (world frame, x forward);
* ``<stem>_film.json``: the camera (scale, centre, direction) and the options.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..core.motion import Motion, forward_kinematics
from ..core.phases import belt_speed_mps
from ..core.resample import states_at
from ..core.skeleton import MARKER_PLACEMENT, MARKERS, SEGMENT_POINTS
from ..formats.video import VideoWriter
from ..render.clip import treads_of
from ..render.renderer import MODE_SOFT, Backdrop, Renderer
from ..render.scene import FigureStyle, figure_rows, head_top, marker_layer
from ..render.view import View, framing_views
from ..track.calibrate import facing_rotation
from .camera import (
    camera_maps,
    camera_px,
    focal_px,
    nearer_view,
    tilt_shift_px,
    walking_plane_normal,
)
from .truth import write_truth
from .variation import FilmLook, lighting_field, textures

MAX_OFFSET_M = 0.05  # a disc stuck this far off its point, at most


@dataclass(frozen=True)
class FilmOptions:
    """The virtual camera's settings (validated at the CLI edge)."""

    width: int = 960
    height: int = 540
    fps: float | None = None  # None: the motion's own rate
    direction: str = "ltr"  # "ltr": walks left to right; "rtl": right to left
    walk: str = "as-is"  # "as-is", "overground" or "treadmill"
    noise_dn: float = 2.5  # sensor noise, std of 8-bit levels
    blur_subframes: int = 3  # renders averaged per frame
    shutter: float = 0.5  # exposure as a fraction of the frame interval
    marker_diameter_frac: float = 0.028  # disc diameter / subject height
    lighting: float = 0.35  # depth of the uneven lighting (0: flat)
    crf: int = 22
    seed: int = 0
    lens_k1: float = 0.0  # radial distortion (OpenCV k1; focal length = image width)
    roll_deg: float = 0.0  # the camera turned about its axis (the floor tilts in the image)
    # the camera pitched down (+) or up (-) at the walk, set higher or lower to frame it:
    # verticals converge and the scale changes with height in the picture
    tilt_deg: float = 0.0
    # the camera nearer than the framing of the whole walk (1: all of it in view; more:
    # the subject walks into the picture and out of it), and raised (+) or lowered (-)
    # by this fraction of the picture's height (the figure lower or higher in it)
    zoom: float = 1.0
    camera_raise_frac: float = 0.0
    # discs stuck off their points: (marker, along_m, across_m) in its segment's frame
    marker_offsets_m: tuple = ()

    def __post_init__(self) -> None:
        if self.direction not in ("ltr", "rtl"):
            raise ValueError("direction must be 'ltr' or 'rtl'")
        if self.walk not in ("as-is", "overground", "treadmill"):
            raise ValueError("walk must be 'as-is', 'overground' or 'treadmill'")
        if self.width % 2 or self.height % 2 or self.width < 64 or self.height < 64:
            raise ValueError(
                f"size must be even and at least 64x64, got {self.width}x{self.height}"
            )
        if self.blur_subframes < 1 or not 0 <= self.shutter <= 1 or self.noise_dn < 0:
            raise ValueError("blur_subframes >= 1, 0 <= shutter <= 1, noise >= 0")
        if not abs(self.lens_k1) <= 0.3:
            raise ValueError(f"lens_k1 must lie in [-0.3, 0.3], got {self.lens_k1}")
        if not abs(self.roll_deg) <= 20:
            raise ValueError(f"roll_deg must lie in [-20, 20], got {self.roll_deg}")
        if not abs(self.tilt_deg) <= 20:
            raise ValueError(f"tilt_deg must lie in [-20, 20], got {self.tilt_deg}")
        if not 1.0 <= self.zoom <= 4.0 or not abs(self.camera_raise_frac) <= 0.3:
            raise ValueError("zoom must lie in [1, 4] and camera_raise_frac in [-0.3, 0.3]")
        for name, *off in self.marker_offsets_m:
            if name not in MARKERS or not all(abs(float(x)) <= MAX_OFFSET_M for x in off):
                raise ValueError(
                    f"marker offsets: a marker name and two offsets within {MAX_OFFSET_M} m"
                )

    def lens(self) -> dict | None:
        """The lens as a calibration file gives it (``camera_matrix``, ``dist_coeffs``),
        None for a pinhole without distortion."""
        return None if self.lens_k1 == 0.0 else self._pinhole()

    def calibration(self) -> dict | None:
        """What ``rotosynth calibrate`` gives for this camera (``track --calibration``): its
        lens, and for a pitched camera the rotation that faces the walking plane; None for
        a level pinhole without distortion (a roll is the floor's to show)."""
        if self.tilt_deg == 0.0:
            return self.lens()
        normal = walking_plane_normal(self.tilt_deg, self.roll_deg)
        return {**self._pinhole(), "facing_rotation": facing_rotation(normal).tolist()}

    def _pinhole(self) -> dict:
        f, cx, cy = focal_px(self.width), (self.width - 1) / 2.0, (self.height - 1) / 2.0
        return {
            "camera_matrix": [[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]],
            "dist_coeffs": [self.lens_k1, 0.0, 0.0, 0.0, 0.0],
        }


FILM_STYLE = FigureStyle(
    near_rgb=(0.20, 0.23, 0.32),
    far_rgb=(0.14, 0.16, 0.22),
    trunk_rgb=(0.42, 0.42, 0.46),
    joint_rgb=(0.20, 0.23, 0.32),
    head_rgb=(0.72, 0.56, 0.45),
    joints=False,
)


def prepare_motion(motion: Motion, walk: str) -> Motion:
    """Convert between treadmill and overground walking for filming."""
    if walk == "as-is":
        return motion
    pts = motion.points()
    belt = belt_speed_mps(pts, motion.time_s)
    t = motion.time_s - motion.time_s[0]
    hip = motion.hip_xy_m.copy()
    if walk == "overground":
        hip[:, 0] += -belt * t
    else:
        hip[:, 0] -= (hip[-1, 0] - hip[0, 0]) / max(t[-1], 1e-9) * t
    source = {**motion.source, "treadmill": walk == "treadmill"}
    return motion.with_(hip_xy_m=hip, source=source)


def placed_discs(points: dict[str, np.ndarray], offsets_m) -> dict[str, np.ndarray]:
    """The marker discs' centres, name -> ``(..., 2)`` m: each marker's point moved by
    its ``(name, along_m, across_m)`` of ``offsets_m`` in the frame of the segment it
    sits on (``MARKER_PLACEMENT``; along: proximal to distal, across: a quarter turn
    counter-clockwise), as markers stuck a little off the joint."""
    out = {m: points[m] for m in MARKERS}
    for name, along_m, across_m in offsets_m:
        p0, p1 = (points[k] for k in SEGMENT_POINTS[MARKER_PLACEMENT[name][0]])
        d = (p1 - p0) / np.linalg.norm(p1 - p0, axis=-1, keepdims=True)
        normal = np.stack([-d[..., 1], d[..., 0]], axis=-1)
        out[name] = points[name] + float(along_m) * d + float(across_m) * normal
    return out


def mirror_points(points: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: v * np.array([-1.0, 1.0]) for k, v in points.items()}


def disc_visibility(
    centre: np.ndarray, radius_m: float, depth: float, capsules: np.ndarray, *, n_samples: int = 61
) -> float:
    """Fraction of a marker disc not covered by anything nearer the camera.

    Returns 0 when the disc's centre itself is covered: a disc counts as seen
    only with its centre in view.

    ``capsules`` are renderer rows ``(k, 11)``; limbs and other marker discs with a
    smaller depth hide (shadow blobs do not).
    """
    golden = np.pi * (3 - np.sqrt(5))
    k = np.arange(n_samples)
    r = radius_m * np.sqrt((k + 0.5) / n_samples)
    pts = centre + np.stack([r * np.cos(k * golden), r * np.sin(k * golden)], -1)
    pts = np.vstack([centre[None], pts])
    nearer = capsules[(capsules[:, 5] < depth - 1e-6) & (capsules[:, 10] != MODE_SOFT)]
    covered = np.zeros(n_samples + 1, dtype=bool)
    for row in nearer:
        p0, p1, rad = row[0:2], row[2:4], row[4]
        ba = p1 - p0
        h = np.clip(((pts - p0) @ ba) / max(ba @ ba, 1e-12), 0, 1)
        covered |= np.linalg.norm(pts - p0 - h[:, None] * ba, axis=-1) < rad
    return 0.0 if covered[0] else float(1 - covered[1:].mean())


@dataclass(frozen=True)
class _FilmSet:
    """What every frame of one film shares: the camera's ``view`` (the level pinhole's),
    the ``canvas`` the renderer draws (the view widened by what a tilted, rolled or
    distorting camera sees beyond it) and the ``maps`` from it into the picture (None: the
    canvas is the picture), the stairs' ``treads`` (mirrored with the film), the
    ``renderer``, the ``light`` field (H, W, 1), the figure's ``style``, and the
    background objects: the ``bare`` backdrop, the same ``painted`` and their pixel
    ``boxes`` on the canvas (none: ``boxes`` empty)."""

    view: View
    canvas: View
    maps: tuple | None
    treads: list
    renderer: Renderer
    light: np.ndarray
    style: FigureStyle
    bare: np.ndarray | None = None
    painted: np.ndarray | None = None
    boxes: tuple = ()


def _film_set(motion: Motion, world: dict, options: FilmOptions, look: FilmLook | None):
    """The :class:`_FilmSet` of filming ``motion`` (``world``: its points at the film's
    frames, name -> (n, 2) m) with ``options`` and ``look``."""
    mirrored = options.direction == "rtl"
    sk = motion.skeleton
    shown = mirror_points(world) if mirrored else world
    framed = {**shown, "head_top": head_top(shown, sk)}
    view = framing_views(
        framed, width=options.width, height=options.height, follow=False, margin=0.06
    )[0]
    view = nearer_view(view, options, figure_top_m=float(np.nanmax(framed["head_top"][:, 1])))
    if options.tilt_deg:  # the framing kept where the pitched camera's centre looks
        shift_m = tilt_shift_px(options.tilt_deg, width=options.width) / view.px_per_m
        view = replace(view, centre_xy_m=(view.centre_xy_m[0], view.centre_xy_m[1] + shift_m))
    treads = treads_of(motion)
    if mirrored:
        treads = [(-x1, -x0, h) for x0, x1, h in treads]
    canvas, maps = _canvas(view, camera_maps(options))
    wall, floor = textures(options.seed)
    renderer = Renderer(
        canvas.width,
        canvas.height,
        samples=4,
        backdrop=Backdrop(grid_m=0.0, wall_texture=wall, floor_texture=floor, texture_tile_m=1.6),
    )
    light = lighting_field(options.width, options.height, depth=options.lighting, seed=options.seed)
    style = replace(FILM_STYLE, marker_diameter_frac=options.marker_diameter_frac)
    if look is None:
        return _FilmSet(view, canvas, maps, treads, renderer, light, style)
    style = replace(style, marker_colours=dict(look.marker_rgb))
    if look.clothing_rgb is not None:
        near, far, trunk = look.clothing_rgb
        style = replace(style, near_rgb=near, far_rgb=far, joint_rgb=near, trunk_rgb=trunk)
    # background objects painted over the backdrop, behind the figure: where a
    # frame's pixel is the bare backdrop's
    bare, painted, boxes = None, None, ()
    if look.objects:
        bare = renderer.render(
            canvas, np.zeros((0, 11), "f4"), ground_y_m=motion.ground_height_m, treads=treads
        ).astype(np.float32)
        footprint = _footprint(canvas, maps)
        painted = look.backdrop(bare, footprint)
        boxes = tuple(look.object_boxes(canvas.width, canvas.height, footprint))
    light = light * look.response(options.width, options.height)
    return _FilmSet(view, canvas, maps, treads, renderer, light, style, bare, painted, boxes)


def _footprint(canvas: View, maps: tuple | None) -> tuple[int, int, int, int]:
    """The picture's part of the canvas, ``(x0, y0, w, h)`` px: where the background
    objects, placed in fractions of the picture, are painted."""
    if maps is None:
        return 0, 0, canvas.width, canvas.height
    mx, my = maps
    x0, y0 = int(np.floor(mx.min())), int(np.floor(my.min()))
    return x0, y0, int(np.ceil(mx.max())) - x0, int(np.ceil(my.max())) - y0


def _canvas(view: View, maps: tuple | None) -> tuple[View, tuple | None]:
    """The level view widened to every pixel the camera's ``maps`` (picture -> level
    pinhole pixels) reach, and the maps into that canvas."""
    if maps is None:
        return view, None
    mx, my = maps
    pad_x = int(np.ceil(max(0.0, -float(mx.min()), float(mx.max()) - (view.width - 1)))) + 2
    pad_y = int(np.ceil(max(0.0, -float(my.min()), float(my.max()) - (view.height - 1)))) + 2
    canvas = replace(view, width=view.width + 2 * pad_x, height=view.height + 2 * pad_y)
    return canvas, (mx + np.float32(pad_x), my + np.float32(pad_y))


def _shutter_offsets(options: FilmOptions, fps: float) -> np.ndarray:
    """The sub-frames' times within one frame's exposure, s (one: no blur)."""
    spread = (
        np.linspace(-0.5, 0.5, options.blur_subframes)
        if options.blur_subframes > 1
        else np.zeros(1)
    )
    return spread * options.shutter / fps


def _exposure(motion: Motion, sub_times: np.ndarray, scene: _FilmSet, options: FilmOptions):
    """One frame integrated over its sub-frames at ``sub_times`` (s): the summed
    renders (H, W, 3) float32, the discs' centres over the exposure (name -> (k, 2) m,
    mirrored with the film), and the middle sub-frame's discs and figure rows."""
    mirrored = options.direction == "rtl"
    near_side = "l" if mirrored else "r"
    sk = motion.skeleton
    acc = np.zeros((scene.canvas.height, scene.canvas.width, 3), np.float32)
    sub_h, sub_a = states_at(motion, sub_times)
    sub_pts = forward_kinematics(sub_a, sub_h, sk)
    sub_discs = placed_discs(sub_pts, options.marker_offsets_m)
    if mirrored:
        sub_pts, sub_discs = mirror_points(sub_pts), mirror_points(sub_discs)
    for j in range(len(sub_times)):
        frame = {k: v[j] for k, v in sub_pts.items()}
        discs = {k: v[j] for k, v in sub_discs.items()}
        rows = np.asarray(
            figure_rows(frame, sk, near_side=near_side, style=scene.style, marker_points=discs),
            "f4",
        )
        sub = scene.renderer.render(
            scene.canvas, rows, ground_y_m=motion.ground_height_m, treads=scene.treads
        ).astype(np.float32)
        for y0, y1, x0, x1 in scene.boxes:
            here = sub[y0:y1, x0:x1]
            still = np.abs(here - scene.bare[y0:y1, x0:x1]).max(axis=-1) < 1.0
            here[still] = scene.painted[y0:y1, x0:x1][still]
        acc += sub
        if j == len(sub_times) // 2:
            mid_rows, mid = rows, discs
    return acc, sub_discs, mid, mid_rows


def film_motion(
    motion: Motion,
    video_path: str | os.PathLike,
    *,
    options: FilmOptions = FilmOptions(),
    look: FilmLook | None = None,
    progress=None,
) -> dict:
    """Film ``motion`` to ``video_path`` and write its truth files beside it.

    ``look``: another camera's colour rendering, clothing and background objects
    (:mod:`.variation`); default: DESIGN.md's colours on a plain backdrop.
    """
    motion = prepare_motion(motion, options.walk)
    fps = options.fps or motion.fps
    n = int(np.floor((motion.time_s[-1] - motion.time_s[0]) * fps + 1e-9)) + 1
    times = motion.time_s[0] + np.arange(n) / fps
    near_side = "l" if options.direction == "rtl" else "r"
    hip, ang = states_at(motion, times)
    world = forward_kinematics(ang, hip, motion.skeleton)
    scene = _film_set(motion, world, options, look)
    rng = np.random.default_rng(options.seed)
    offsets = _shutter_offsets(options, fps)
    uv = np.zeros((n, len(MARKERS), 2))
    visible = np.zeros((n, len(MARKERS)))
    marker_r = 0.5 * options.marker_diameter_frac * motion.skeleton.height_m
    try:
        with VideoWriter(
            video_path, width=options.width, height=options.height, fps=fps, crf=options.crf
        ) as writer:
            for i, t in enumerate(times):
                acc, sub_discs, mid, mid_rows = _exposure(motion, t + offsets, scene, options)
                sub_uv = scene.view.to_px(np.stack([sub_discs[m] for m in MARKERS], 1))
                uv[i] = camera_px(sub_uv, options).mean(0)
                inside = (
                    (uv[i, :, 0] >= 0)
                    & (uv[i, :, 0] <= options.width - 1)
                    & (uv[i, :, 1] >= 0)
                    & (uv[i, :, 1] <= options.height - 1)
                )
                for k, m in enumerate(MARKERS):
                    visible[i, k] = inside[k] * disc_visibility(
                        mid[m], marker_r, marker_layer(m, near_side), mid_rows
                    )
                if scene.maps is not None:
                    acc = cv2.remap(
                        acc, *scene.maps, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE
                    )
                img = acc / len(offsets) * scene.light
                img += rng.normal(0.0, options.noise_dn, img.shape).astype(np.float32)
                writer.write(np.clip(img + 0.5, 0, 255).astype(np.uint8))
                if progress is not None:
                    progress(1)
    finally:
        scene.renderer.release()
    discs_world = placed_discs(world, options.marker_offsets_m)
    return write_truth(
        video_path, motion, times, hip, ang, discs_world, uv, visible, scene.view, options
    )
