"""Randomised variety for the virtual camera: what real footage does differently.

:func:`random_film` draws, from one seed, a film's settings (:class:`FilmOptions`:
size, frame rate, shutter and its sub-frame copies, noise, compression, disc size,
direction, treadmill or overground, lens distortion, camera roll and pitch, distance (the
subject walking into the picture and out of it) and height, each disc's offset from
its point) and its :class:`FilmLook` (each marker colour's
rendering: hue offset, saturation, white balance; vignetting; clothing colours;
background objects in the marker colours), and the subject (body proportions, the
ankle's height above the sole, walking speed). Our own camera otherwise renders discs
in exactly the tracker's default colours; the stress suite
(``benchmarks/track_stress.py``) films clips drawn here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from scipy import ndimage

from ..core.motion import Motion
from ..core.skeleton import MARKER_COLOURS_RGB, MARKERS, SEGMENTS

SIZES = ((640, 360), (960, 540), (1280, 720))
FRAME_RATES = (25.0, 30.0, 50.0, 60.0, 100.0, 120.0)
LENS_K1_MAX = 0.1  # radial distortion, both signs (barrel and pincushion)
ROLL_MAX_DEG = 4.0  # the camera set up not quite level
ALONG_MAX_M = 0.02  # a disc stuck off its joint along its segment ...
ACROSS_MAX_M = 0.015  # ... and across it
ANKLE_HEIGHT_SPREAD = 0.25  # the ankle's height above the sole, +- this fraction
ZOOM_MAX = 1.8  # the camera nearer than the whole walk's framing: the subject walks in, out
RAISE_MAX_FRAC = 0.15  # the camera higher or lower: the figure lower or higher in the picture
TILT_MAX_DEG = 6.0  # the camera pitched down or up at the walk (set higher or lower)
CRF_RANGE = (18, 32)  # H.264 compression, both ends drawn
HUE_MAX = 10.0  # a marker colour's hue as the camera renders it, +- OpenCV units
SATURATION_RANGE = (0.55, 1.0)  # ... and its saturation's scale


@dataclass(frozen=True)
class FilmLook:
    """How a film renders colours and what else is in the picture.

    ``marker_rgb``: marker name -> RGB 0..255 as this camera renders it;
    ``white_balance``: per-channel gains of the whole image; ``vignetting``: the
    corners' darkening (0 none); ``clothing_rgb``: near leg, far leg, trunk (0..1);
    ``objects``: background objects ``(kind, rgb, u, v, w, h)`` in fractions of the
    image (``kind`` ``"rect"`` or ``"ellipse"``), static in the image.
    """

    marker_rgb: dict = field(default_factory=lambda: dict(MARKER_COLOURS_RGB))
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    vignetting: float = 0.0
    clothing_rgb: tuple | None = None
    objects: tuple = ()

    def response(self, width: int, height: int) -> np.ndarray:
        """The camera's per-pixel, per-channel gain ``(h, w, 3)``: white balance and
        vignetting (multiplies the exposed image)."""
        v, u = np.mgrid[0:height, 0:width].astype(np.float32)
        r2 = ((u - width / 2) / (width / 2)) ** 2 + ((v - height / 2) / (height / 2)) ** 2
        fall = 1.0 - self.vignetting * r2 / 2.0
        return fall[..., None] * np.asarray(self.white_balance, np.float32)

    def _placed(self, width: int, height: int, frame=None):
        """Each object's ``(kind, rgb, centre, half axes)`` in pixels of an image
        ``width`` x ``height`` whose picture is its part ``frame`` ``(x0, y0, w, h)``
        (None: the whole image): the objects' places are fractions of the picture."""
        x0, y0, fw, fh = frame if frame is not None else (0, 0, width, height)
        for kind, rgb, u, v, bw, bh in self.objects:
            centre = (int(x0 + u * fw), int(y0 + v * fh))
            axes = (max(2, int(bw * fw / 2)), max(2, int(bh * fh / 2)))
            yield kind, rgb, centre, axes

    def object_boxes(self, width: int, height: int, frame=None) -> list[tuple[int, int, int, int]]:
        """Each background object's pixel box ``(y0, y1, x0, x1)`` (with a margin)."""
        boxes = []
        for _, _, (cu, cv), (ax, ay) in self._placed(width, height, frame):
            boxes.append(
                (
                    max(cv - ay - 2, 0),
                    min(cv + ay + 3, height),
                    max(cu - ax - 2, 0),
                    min(cu + ax + 3, width),
                )
            )
        return boxes

    def backdrop(self, img: np.ndarray, frame=None) -> np.ndarray:
        """``img`` with the background objects painted in (before the figure); ``frame``:
        as :meth:`object_boxes`."""
        h, w = img.shape[:2]
        out = img.copy()
        for kind, rgb, centre, axes in self._placed(w, h, frame):
            c = tuple(float(x) for x in rgb)
            if kind == "ellipse":
                cv2.ellipse(out, centre, axes, 0, 0, 360, c, -1, cv2.LINE_AA)
            else:
                p0 = (centre[0] - axes[0], centre[1] - axes[1])
                p1 = (centre[0] + axes[0], centre[1] + axes[1])
                cv2.rectangle(out, p0, p1, c, -1, cv2.LINE_AA)
        return out


def rendered_colour(rgb, *, hue_offset: float, saturation: float) -> tuple[int, int, int]:
    """``rgb`` (0..255) with its hue moved by ``hue_offset`` (OpenCV units, of 180) and
    its saturation scaled by ``saturation``."""
    hsv = cv2.cvtColor(np.uint8([[list(rgb)]]), cv2.COLOR_RGB2HSV)[0, 0].astype(float)
    hsv[0] = (hsv[0] + hue_offset) % 180
    hsv[1] = np.clip(hsv[1] * saturation, 0, 255)
    out = cv2.cvtColor(np.uint8([[np.round(hsv)]]), cv2.COLOR_HSV2RGB)[0, 0]
    return tuple(int(c) for c in out)


def vary_subject(motion: Motion, rng: np.random.Generator) -> Motion:
    """The same gait by another body and pace: each segment ±8 %, speed × 0.75–1.3."""
    lengths = {s: v * rng.uniform(0.92, 1.08) for s, v in motion.skeleton.segment_lengths_m.items()}
    for seg in ("thigh", "shank", "foot"):  # both legs alike
        lengths[f"{seg}_r"] = lengths[f"{seg}_l"]
    assert set(lengths) == set(SEGMENTS)
    skeleton = type(motion.skeleton)(lengths, motion.skeleton.ankle_in_foot_m)
    pace = rng.uniform(0.75, 1.3)
    # the hip rises or sinks with the legs, so the feet keep to the floor
    hip = motion.hip_xy_m + np.array([0.0, skeleton.leg_length_m - motion.skeleton.leg_length_m])
    events = {k: [t / pace for t in v] for k, v in motion.events.items()}
    return motion.with_(skeleton=skeleton, hip_xy_m=hip, time_s=motion.time_s / pace, events=events)


def random_film(seed: int, motion: Motion):
    """A film's options, look and subject drawn from ``seed``.

    Returns ``(options, look, motion)``: :class:`~pipeline.film.filming.FilmOptions`, a
    :class:`FilmLook` and ``motion`` by another body and pace.
    """
    from .filming import FilmOptions

    rng = np.random.default_rng(seed)
    width, height = SIZES[rng.integers(len(SIZES))]
    fps = float(rng.choice(FRAME_RATES))
    options = FilmOptions(
        width=width,
        height=height,
        fps=fps,
        direction=str(rng.choice(["ltr", "rtl"])),
        walk=str(rng.choice(["overground", "treadmill"])),
        noise_dn=float(rng.uniform(1.0, 6.0)),
        blur_subframes=int(rng.integers(3, 6)),
        shutter=float(rng.uniform(0.5, 1.0)),
        marker_diameter_frac=float(rng.uniform(0.018, 0.034)),
        lighting=float(rng.uniform(0.1, 0.5)),
        crf=int(rng.integers(CRF_RANGE[0], CRF_RANGE[1] + 1)),
        seed=int(seed),
    )
    groups: dict = {}
    for name, rgb in MARKER_COLOURS_RGB.items():
        groups.setdefault(tuple(rgb), []).append(name)
    marker_rgb = _marker_rendering(rng, groups)
    clothing = tuple(
        tuple(float(c) for c in rng.uniform(0.08, 0.45) * (1 + rng.uniform(-0.25, 0.25, 3)))
        for _ in range(3)
    )
    objects = []
    for rgb in groups:  # one object in each marker colour, up on the wall or in a corner
        kind = str(rng.choice(["rect", "ellipse"]))
        u = float(rng.choice([rng.uniform(0.05, 0.25), rng.uniform(0.75, 0.95)]))
        v = float(rng.uniform(0.08, 0.3))
        size = float(rng.uniform(0.04, 0.1))
        objects.append((kind, tuple(rgb), u, v, size * 0.6, size))
    look = FilmLook(
        marker_rgb=marker_rgb,
        white_balance=tuple(float(g) for g in rng.uniform(0.9, 1.1, 3)),
        vignetting=float(rng.uniform(0.0, 0.4)),
        clothing_rgb=clothing,
        objects=tuple(objects),
    )
    subject = vary_subject(motion, rng)
    # drawn last, so that a seed's other draws stay as they were before lenses
    options = replace(options, lens_k1=float(rng.uniform(-LENS_K1_MAX, LENS_K1_MAX)))
    options = replace(options, roll_deg=float(rng.uniform(-ROLL_MAX_DEG, ROLL_MAX_DEG)))
    # then each disc stuck a little off its point, and the ankle's height above the sole
    offsets = tuple(
        (
            name,
            float(rng.uniform(-ALONG_MAX_M, ALONG_MAX_M)),
            float(rng.uniform(-ACROSS_MAX_M, ACROSS_MAX_M)),
        )
        for name in MARKERS
    )
    options = replace(options, marker_offsets_m=offsets)
    along, height = subject.skeleton.ankle_in_foot_m
    spread = float(rng.uniform(1 - ANKLE_HEIGHT_SPREAD, 1 + ANKLE_HEIGHT_SPREAD))
    skeleton = type(subject.skeleton)(subject.skeleton.segment_lengths_m, (along, height * spread))
    # the hip rises or sinks with the ankle, so the feet keep to the floor
    lift = np.array([0.0, skeleton.leg_length_m - subject.skeleton.leg_length_m])
    subject = subject.with_(skeleton=skeleton, hip_xy_m=subject.hip_xy_m + lift)
    # then the camera's distance and height
    options = replace(
        options,
        zoom=float(rng.uniform(1.0, ZOOM_MAX)),
        camera_raise_frac=float(rng.uniform(-RAISE_MAX_FRAC, RAISE_MAX_FRAC)),
    )
    # last, the camera's pitch (a seed's other draws stay as they were)
    options = replace(options, tilt_deg=float(rng.uniform(-TILT_MAX_DEG, TILT_MAX_DEG)))
    return options, look, subject


def _marker_rendering(rng: np.random.Generator, groups: dict) -> dict:
    """Marker name -> RGB as this camera renders each marker colour (one hue offset and
    saturation scale per colour, drawn from ``rng``)."""
    shown = {}
    for rgb, names in groups.items():
        colour = rendered_colour(
            rgb,
            hue_offset=rng.uniform(-HUE_MAX, HUE_MAX),
            saturation=rng.uniform(*SATURATION_RANGE),
        )
        shown.update({n: colour for n in names})
    return shown


def film_random_clip(seed: int, gait: Motion, video, *, seconds: float) -> dict:
    """Film the first ``seconds`` of ``gait`` with the camera, look and subject of
    ``seed`` (:func:`random_film`) to ``video``; returns the film's description (the
    truth files lie beside it, as :func:`~pipeline.film.filming.film_motion` writes them)."""
    from .filming import film_motion

    options, look, motion = random_film(seed, gait)
    motion = motion.frames(0, int(seconds * motion.fps) + 1)
    info = film_motion(motion, video, options=options, look=look)
    disc_px = options.marker_diameter_frac * motion.skeleton.height_m * info["px_per_m"]
    return {
        "size": f"{options.width}x{options.height}",
        "fps": options.fps,
        "shutter": round(options.shutter, 2),
        "subframes": options.blur_subframes,
        "disc_px": round(disc_px, 1),
        "direction": options.direction,
        "walk": options.walk,
        "lens_k1": round(options.lens_k1, 3),
        "roll_deg": round(options.roll_deg, 1),
        "px_per_m": info["px_per_m"],
        "tilt_deg": round(options.tilt_deg, 1),
        "lens": options.calibration(),
    }


# the plain set every film starts from: textured wall and floor, uneven light


def _smooth_noise(rng: np.random.Generator, size: int, scales: tuple[float, ...]) -> np.ndarray:
    """Tileable multi-octave noise in [0, 1], ``(size, size)``."""
    out = np.zeros((size, size))
    for k, sigma in enumerate(scales):
        layer = ndimage.gaussian_filter(rng.normal(size=(size, size)), sigma, mode="wrap")
        out += layer / (layer.std() + 1e-9) / (k + 1)
    out -= out.min()
    return out / max(out.max(), 1e-9)


def textures(seed: int, size: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """A plaster-and-panel wall and a wooden floor, uint8 RGB ``(size, size, 3)`` each."""
    rng = np.random.default_rng(seed)
    n = _smooth_noise(rng, size, (24.0, 6.0, 1.5))
    wall = 0.55 + 0.35 * n
    wall[:: size // 4, :] *= 0.8  # panel seams
    wall_rgb = np.stack([wall * 0.95, wall * 0.90, wall * 0.82], -1)
    grain = _smooth_noise(rng, size, (1.0, 3.0))
    planks = (np.arange(size)[None, :] // (size // 8)) % 2
    wood = 0.45 + 0.25 * grain + 0.08 * planks
    floor_rgb = np.stack([wood * 0.85, wood * 0.62, wood * 0.42], -1)
    to8 = lambda a: np.clip(a * 255, 0, 255).astype(np.uint8)  # noqa: E731
    return to8(wall_rgb), to8(floor_rgb)


def lighting_field(width: int, height: int, *, depth: float, seed: int) -> np.ndarray:
    """Multiplicative illumination ``(height, width, 1)``: a soft off-centre light and falloff."""
    rng = np.random.default_rng(seed + 7919)
    v, u = np.mgrid[0:height, 0:width].astype(float)
    cu, cv = rng.uniform(0.2, 0.8) * width, rng.uniform(0.0, 0.4) * height
    spot = np.exp(-(((u - cu) / (0.6 * width)) ** 2 + ((v - cv) / (0.9 * height)) ** 2))
    field = (1 - depth) + depth * 1.35 * spot
    return field[..., None].astype(np.float32)
