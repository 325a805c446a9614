"""Offscreen rendering: pixels land where the geometry projects; clips are real H.264."""

import numpy as np
import pytest

from pipeline.core.motion import forward_kinematics
from pipeline.core.skeleton import SEGMENT_POINTS
from pipeline.formats.video import iter_frames, probe_video
from pipeline.render.clip import RenderOptions, render_motion
from pipeline.render.renderer import Backdrop, Renderer
from pipeline.render.scene import FigureStyle, figure_rows
from pipeline.render.view import View, framing_views

from .conftest import standing_motion


def _chroma(rgb):
    v = np.asarray(rgb, float)
    v = v - v.mean()
    return v / (np.linalg.norm(v) + 1e-9)


def test_view_round_trip_and_pixel_centres():
    view = View((1.0, 0.9), 200.0, 640, 480)
    xy = np.array([[1.0, 0.9], [0.2, -0.1]])
    assert np.allclose(view.to_world(view.to_px(xy)), xy)
    # the world point at the image centre sits between the two middle pixel centres
    assert np.allclose(view.to_px(xy[:1]), [[319.5, 239.5]])


def test_segment_midpoints_have_the_body_colour():
    m = standing_motion(2)
    pts = forward_kinematics(m.angles_rad, m.hip_xy_m, m.skeleton)
    frame = {k: v[0] for k, v in pts.items()}
    view = framing_views(pts, width=320, height=240, follow=False)[0]
    style = FigureStyle(joints=False, head=False)
    renderer = Renderer(320, 240, samples=4, backdrop=Backdrop(grid_m=0))
    img = renderer.render(view, np.asarray(figure_rows(frame, m.skeleton, style=style), "f4"))
    renderer.release()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    colours = {"trunk": style.trunk_rgb, "thigh_r": style.near_rgb, "shank_r": style.near_rgb}
    for seg, rgb in colours.items():
        a, b = SEGMENT_POINTS[seg]
        u, v = np.round(view.to_px(0.5 * (frame[a] + frame[b]))).astype(int)
        assert _chroma(img[v, u]) @ _chroma(rgb) > 0.95, seg
    # a far background pixel is the wall, not the body
    corner = img[2, 2].astype(float)
    assert np.abs(corner - 255 * np.array(Backdrop().sky_top)).max() < 12
    assert _chroma(corner) @ _chroma(style.near_rgb) < 0.5


def test_render_clip_is_h264_with_the_motion_timing(tmp_path):
    m = standing_motion(15)
    out = tmp_path / "clip.mp4"
    info = render_motion(m, out, options=RenderOptions(width=256, height=144), ghost=m)
    assert info["frames"] == 15
    meta = probe_video(out)
    assert (meta["width"], meta["height"], meta["codec"]) == (256, 144, "h264")
    assert meta["fps"] == pytest.approx(60.0, rel=1e-3)
    times = [t for t, _ in iter_frames(out)]
    assert len(times) == 15
    assert np.allclose(np.diff(times), 1 / 60, atol=1e-3)


def test_render_at_another_rate(tmp_path):
    m = standing_motion(31)  # 0.5 s
    info = render_motion(m, tmp_path / "c.mp4", options=RenderOptions(width=128, height=96, fps=30))
    assert info["frames"] == 16


def test_hud_and_png_frames(tmp_path):
    from pipeline.render.clip import clip_frames

    m = standing_motion(8)
    plain = next(iter(clip_frames(m, options=RenderOptions(width=320, height=180, samples=0))))
    hud = next(
        iter(clip_frames(m, options=RenderOptions(width=320, height=180, samples=0, hud=True)))
    )
    # the HUD darkens a panel in the top-left corner and leaves the rest as drawn
    corner = (slice(0, 40), slice(0, 100))
    assert hud[corner].mean() < plain[corner].mean() - 30
    np.testing.assert_array_equal(hud[100:], plain[100:])
    pngs = tmp_path / "frames"
    pngs.mkdir()
    (pngs / "old.txt").write_text("earlier frames")
    options = RenderOptions(width=160, height=96, samples=0)
    info = render_motion(m, tmp_path / "c.mp4", options=options, png_dir=pngs)
    names = sorted(p.name for p in pngs.iterdir())
    assert names == [f"frame_{k:05d}.png" for k in range(info["frames"])]
    first = next(iter(iter_frames(tmp_path / "c.mp4")))[1]
    import cv2

    png = cv2.imread(str(pngs / "frame_00000.png"))[..., ::-1]
    assert png.shape == first.shape
    assert np.abs(png.astype(int) - first).mean() < 4  # H.264 vs lossless


def test_interrupted_render_leaves_nothing_half_written(tmp_path):
    m = standing_motion(20)
    out = tmp_path / "c.mp4"
    out.write_bytes(b"earlier clip")
    pngs = tmp_path / "frames"
    pngs.mkdir()
    (pngs / "frame_00000.png").write_bytes(b"earlier frame")

    def interrupt(k, seen=[]):  # noqa: B006 - counts calls
        seen.append(k)
        if len(seen) == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_motion(
            m,
            out,
            options=RenderOptions(width=160, height=96, samples=0),
            png_dir=pngs,
            progress=interrupt,
        )
    assert out.read_bytes() == b"earlier clip"
    assert [p.name for p in pngs.iterdir()] == ["frame_00000.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.mp4", "frames"]


@pytest.mark.parametrize("size", [(480, 270), (962, 542)])
def test_h264_frame_sizes_not_a_multiple_of_four(tmp_path, size):
    """Frame heights of 2 mod 4 (480×270, half of 960×540): the I420 planes follow each
    other in memory, a chroma plane starting inside a row; the colours come back."""
    from pipeline.formats.video import VideoWriter, iter_frames

    w, h = size
    frame = np.zeros((h, w, 3), np.uint8)
    frame[:, : w // 2] = (200, 40, 40)
    frame[:, w // 2 :] = (40, 40, 200)
    path = tmp_path / "odd.mp4"
    with VideoWriter(path, width=w, height=h, fps=10) as writer:
        for _ in range(3):
            writer.write(frame)
    (_, back), *_ = list(iter_frames(path))
    assert back.shape == frame.shape
    for u in (w // 4, 3 * w // 4):
        assert np.abs(back[h // 2, u].astype(int) - frame[h // 2, u]).max() <= 6
