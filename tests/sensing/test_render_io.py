"""Renderer conventions, frames in HDF5 and the animation writer."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.sensing import (
    RenderConfig,
    Renderer,
    SurfaceLine,
    animate,
    frames_from_hdf5,
    frames_to_hdf5,
)
from cosim.sensing.render import AIR, LIQUID


def _surface_row(img: np.ndarray, inside: np.ndarray, col: int) -> int:
    """First liquid row (from the top) inside the tank in a column."""
    return int(np.argmax((img[:, col] < (AIR + LIQUID) / 2) & inside[:, col]))


def test_image_convention(tank):
    """theta > 0 rises towards +y (vehicle left), which is the image LEFT; z up is the top."""
    r = Renderer(tank, RenderConfig(noise_sigma=0.0))
    img = r.render(SurfaceLine.level(tank, 0.5, math.radians(10.0)))
    g = r.geometry
    left, _ = g.to_pixels(0.8, 0.0)
    right, _ = g.to_pixels(-0.8, 0.0)
    assert left < right
    inside = r.tank_cover > 0.99
    assert _surface_row(img, inside, int(left)) < _surface_row(img, inside, int(right))  # higher on the left
    y, z = g.to_tank(*g.to_pixels(0.3, -0.2))
    assert (y, z) == pytest.approx((0.3, -0.2))


def test_noise_is_reproducible(tank):
    r1, r2 = Renderer(tank), Renderer(tank)
    s = SurfaceLine.level(tank, 0.5, 0.1)
    a = r1.render(s, np.random.default_rng(5))
    b = r2.render(s, np.random.default_rng(5))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, Renderer(tank, RenderConfig(noise_sigma=0.0)).render(s))


def test_render_config_errors():
    with pytest.raises(ParameterError, match="render.width_px"):
        RenderConfig(width_px=10)


def test_frames_hdf5_round_trip(tank, tmp_path, rng):
    r = Renderer(tank)
    frames = np.stack([r.render(SurfaceLine.level(tank, 0.5, a), rng) for a in np.linspace(-0.2, 0.2, 6)])
    times = np.arange(6) * 0.01
    with h5py.File(tmp_path / "run.h5", "w") as f:
        frames_to_hdf5(f.create_group("sensing"), frames, times, geometry=r.geometry)
    with h5py.File(tmp_path / "run.h5", "r") as f:
        got, t = frames_from_hdf5(f["sensing"])
        assert f["sensing/frames"].attrs["px_per_m"] == pytest.approx(r.geometry.px_per_m)
    assert np.array_equal(got, frames) and np.array_equal(t, times)


def test_animate_writes_a_file(tank, tmp_path, rng):
    r = Renderer(tank)
    frames = np.stack([r.render(SurfaceLine.level(tank, 0.5, a), rng) for a in np.linspace(-0.2, 0.2, 10)])
    out = animate(frames, 10.0, tmp_path / "run.mp4")
    assert out.exists() and out.stat().st_size > 0 and out.suffix in (".mp4", ".gif")
    gif = animate(frames, 10.0, tmp_path / "run.gif")
    assert gif.suffix == ".gif" and gif.stat().st_size > 0


def test_animate_rejects_bad_frames(tmp_path):
    with pytest.raises(ValueError, match="animate"):
        animate(np.zeros((3, 4, 4), np.float32), 10.0, tmp_path / "x.mp4")


def test_animate_falls_back_to_gif_without_codec(tank, tmp_path, rng, monkeypatch):
    class NoCodec:
        def __init__(self, *args, **kwargs) -> None:
            pass

        def isOpened(self) -> bool:  # noqa: N802 - OpenCV's name
            return False

        def release(self) -> None:
            pass

    monkeypatch.setattr("cv2.VideoWriter", NoCodec)  # render imports OpenCV when it draws
    frames = np.stack([Renderer(tank).render(SurfaceLine.level(tank, 0.5, 0.1), rng)] * 3)
    out = animate(frames, 5.0, tmp_path / "run.mp4")
    assert out.suffix == ".gif" and out.stat().st_size > 0


@pytest.mark.parametrize("noise", [0.0, 4.0])
def test_compiled_renderer_draws_the_numpy_frames(tank, noise):
    """The C per-pixel path and the NumPy path: the same frames for straight, curved and
    field surfaces, up to one gray level where float rounding straddles an integer."""
    from cosim.sensing.surface import SurfaceField, SurfacePolyline

    cfg = RenderConfig(noise_sigma=noise)
    fast, ref = Renderer(tank, cfg), Renderer(tank, cfg, native=False)
    if not fast.native:
        pytest.skip("no C compiler: the compiled renderer is unavailable (NumPy path in use)")
    y = np.linspace(-1.1, 1.1, 60)
    yy, zz = np.meshgrid(np.linspace(-1.3, 1.3, 40), np.linspace(-1.0, 1.0, 30))
    surfaces = [SurfaceLine.level(tank, 0.5, math.radians(a)) for a in (-25.0, -3.0, 0.0, 7.0, 30.0)]
    surfaces += [SurfacePolyline(y, 0.06 * np.sin(4.0 * y) + 0.2 * y - 0.1)]
    surfaces += [SurfaceField((zz < 0.15 * yy).astype(float), -1.3, -1.0, 2.6 / 40, 2.0 / 30)]
    differing = 0
    for k, s in enumerate(surfaces):
        a, b = fast.render(s, np.random.default_rng(k)), ref.render(s, np.random.default_rng(k))
        assert np.abs(a.astype(int) - b.astype(int)).max() <= 1, k
        differing += np.count_nonzero(a != b)
    assert differing <= 1e-3 * a.size * len(surfaces)


@pytest.mark.parametrize("native", [True, False])
def test_a_window_is_the_same_pixels_as_the_whole_frame(tank, native):
    """``render(..., window)``: exactly the whole frame's pixels there (same noise draws), for
    straight, curved and field surfaces; the generator left in the same state; the image
    pipeline reads the window as it reads the frame. A window outside the frame is refused."""
    from cosim.sensing import BoardGeometry, ImagePipeline
    from cosim.sensing.pipeline import surface_band_m
    from cosim.sensing.surface import SurfaceField, SurfacePolyline

    r, r_win = Renderer(tank, native=native), Renderer(tank, native=native)  # each draws its noise bank
    pipe = ImagePipeline(tank, r.geometry)
    L = BoardGeometry().board_length_m(tank, 0.5)
    band = surface_band_m(tank, 0.5, L)
    win = pipe.window(L, band)
    assert (win[1] - win[0]) * (win[3] - win[2]) < 0.5 * r.geometry.height_px * r.geometry.width_px
    y = np.linspace(-1.3, 1.3, 200)
    yy, zz = np.meshgrid(np.linspace(-1.3, 1.3, 40), np.linspace(-1.0, 1.0, 30))
    surfaces = [SurfaceLine.level(tank, 0.5, math.radians(a)) for a in (-17.0, 0.0, 9.0)]
    surfaces += [SurfacePolyline(y, 0.05 * np.sin(6.0 * y) + 0.1 * y)]
    surfaces += [SurfaceField((zz < 0.15 * yy).astype(float), -1.3, -1.0, 2.6 / 40, 2.0 / 30)]
    for k, s in enumerate(surfaces):
        g_full, g_win = np.random.default_rng(k), np.random.default_rng(k)
        full, part = r.render(s, g_full), r_win.render(s, g_win, win)
        assert np.array_equal(part, full[win[0]:win[1], win[2]:win[3]]), k
        assert g_full.bit_generator.state == g_win.bit_generator.state
        a, b = pipe.process(full, L, band), pipe.process(part, L, band)
        assert (a.quality_ok, a.flags, a.n_points) == (b.quality_ok, b.flags, b.n_points)
        assert a.theta_fit_rad == b.theta_fit_rad or (math.isnan(a.theta_fit_rad) and math.isnan(b.theta_fit_rad))
    with pytest.raises(ValueError, match="outside the"):
        r.render(surfaces[0], np.random.default_rng(0), (0, r.geometry.height_px + 1, 0, 10))
    with pytest.raises(ValueError, match="neither the"):
        pipe.process(np.zeros((7, 9), np.uint8), L, band)
