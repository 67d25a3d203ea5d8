"""Image pipeline: known straight surfaces are recovered; broken / splashing surfaces are flagged."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from cosim.sensing import (
    BoardGeometry,
    ImagePipeline,
    RenderConfig,
    Renderer,
    SurfaceField,
    SurfaceLine,
    SurfacePolyline,
    ideal_board_reading,
)
from cosim.sensing.render import LIQUID

ANGLES_DEG = np.arange(-20.0, 20.01, 2.5)
FILLS = (0.25, 0.4, 0.5, 0.7, 0.9)


def _errors_deg(tank, cfg: RenderConfig, rng) -> np.ndarray:
    r = Renderer(tank, cfg)
    p = ImagePipeline(tank, r.geometry)
    board = BoardGeometry()
    errs = []
    for fill in FILLS:
        L = board.board_length_m(tank, fill)
        for a in ANGLES_DEG:
            res = p.process(r.render(SurfaceLine.level(tank, fill, math.radians(a)), rng), L)
            assert res.quality_ok, (fill, a, res.flags)
            errs.append(math.degrees(res.theta_rad) - a)
    return np.abs(np.array(errs))


def test_straight_surface_recovered_without_noise(tank, rng):
    errs = _errors_deg(tank, RenderConfig(noise_sigma=0.0), rng)
    assert errs.max() < 0.2


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_straight_surface_recovered_with_default_noise(tank, seed):
    errs = _errors_deg(tank, RenderConfig(), np.random.default_rng(seed))
    assert errs.max() < 0.5


def test_surface_height_at_rod(tank, rng):
    r = Renderer(tank)
    p = ImagePipeline(tank, r.geometry)
    s = SurfaceLine.level(tank, 0.6, math.radians(8.0))
    res = p.process(r.render(s, rng), BoardGeometry().board_length_m(tank, 0.6))
    z_rod = s.offset_m / math.cos(s.theta_rad)
    assert abs(res.z_rod_m - z_rod) < 0.5 / r.geometry.px_per_m  # half a pixel


def test_field_surface_recovered(tank, rng):
    """A CFD-like volume fraction field (5 mm cells) of a tilted surface."""
    theta, fill = math.radians(-12.0), 0.5
    s = SurfaceLine.level(tank, fill, theta)
    d = 0.005
    yc = -tank.a_m + (np.arange(int(2 * tank.a_m / d)) + 0.5) * d
    zc = -tank.b_m + (np.arange(int(2 * tank.b_m / d)) + 0.5) * d
    Y, Z = np.meshgrid(yc, zc)
    dist = (-math.sin(theta) * Y + math.cos(theta) * Z - s.offset_m) / d
    alpha = np.clip(0.5 - dist, 0.0, 1.0)
    f = SurfaceField(alpha, -tank.a_m, -tank.b_m, d, d)
    r = Renderer(tank)
    res = ImagePipeline(tank, r.geometry).process(r.render(f, rng), BoardGeometry().board_length_m(tank, fill))
    assert res.quality_ok
    assert abs(math.degrees(res.theta_rad - theta)) < 0.5
    assert abs(f.z_at(np.array([0.0]))[0] - s.offset_m / math.cos(theta)) < 0.2 * d


def test_broken_surface_is_flagged(tank, rng):
    y = np.linspace(-1.3, 1.3, 300)
    z = np.where(y < 0.2, 0.0, 0.12) + 0.05 * y  # a 12 cm step under the board
    r = Renderer(tank)
    res = ImagePipeline(tank, r.geometry).process(r.render(SurfacePolyline(y, z), rng),
                                                  BoardGeometry().board_length_m(tank, 0.5))
    assert not res.quality_ok
    assert "surface broken" in res.flags or "splash" in res.flags
    assert math.isnan(res.theta_rad)


@pytest.mark.parametrize("n_drops", [5, 10, 20])
def test_splashing_surface_is_flagged(tank, rng, n_drops):
    r = Renderer(tank)
    g = r.geometry
    L = BoardGeometry().board_length_m(tank, 0.5)
    img = r.render(SurfaceLine.level(tank, 0.5, 0.1), rng)
    drops = np.random.default_rng(n_drops)
    for _ in range(n_drops):
        yc = drops.uniform(-L / 2, L / 2)
        zc = math.tan(0.1) * yc + drops.uniform(0.05, 0.3)
        c, row = g.to_pixels(yc, zc)
        cv2.circle(img, (int(c), int(row)), int(drops.integers(1, 4)), int(LIQUID), -1)
    res = ImagePipeline(tank, g).process(img, L)
    assert not res.quality_ok
    assert "splash" in res.flags
    assert math.isnan(res.theta_rad)


def test_no_surface_is_flagged(tank, rng):
    """Tank full of air under the board: no free-surface edges at all."""
    r = Renderer(tank)
    img = r.render(SurfaceLine(0.0, -5.0), rng)  # the line far below the tank
    res = ImagePipeline(tank, r.geometry).process(img, 1.0)
    assert not res.quality_ok and "too few edge points" in res.flags


def test_smooth_curved_surface_is_accepted_and_averaged(tank, rng):
    """Higher sloshing modes curve the surface smoothly: not a broken surface; the pipeline
    reads what an ideal board would (the least-squares line under the board)."""
    y = np.linspace(-1.3, 1.3, 400)
    s = SurfacePolyline(y, 0.08 * y + 0.03 * np.sin(2 * np.pi * y / 0.6))
    L = BoardGeometry().board_length_m(tank, 0.5)
    r = Renderer(tank)
    res = ImagePipeline(tank, r.geometry).process(r.render(s, rng), L)
    assert res.quality_ok, res.flags
    th_ideal, _ = ideal_board_reading(s, tank, L)
    assert abs(math.degrees(res.theta_rad - th_ideal)) < 0.5


def _frames_for_comparison(tank, rng) -> list[tuple[np.ndarray, float]]:
    """Clean, curved, stepped, splashed and empty frames, each with its board length."""
    r = Renderer(tank)
    g, board = r.geometry, BoardGeometry()
    out = []
    for fill in FILLS:
        L = board.board_length_m(tank, fill)
        for a in (-24.0, -9.0, 0.0, 4.0, 17.0):
            out.append((r.render(SurfaceLine.level(tank, fill, math.radians(a)), rng), L))
    L = board.board_length_m(tank, 0.5)
    y = np.linspace(-1.3, 1.3, 300)
    out.append((r.render(SurfacePolyline(y, 0.05 * np.sin(6.0 * y) + 0.1 * y), rng), L))
    out.append((r.render(SurfacePolyline(y, np.where(y < 0.2, 0.0, 0.12) + 0.05 * y), rng), L))
    img = r.render(SurfaceLine.level(tank, 0.5, 0.1), rng)
    drops = np.random.default_rng(4)
    for _ in range(12):
        yc = drops.uniform(-L / 2, L / 2)
        c, row = g.to_pixels(yc, math.tan(0.1) * yc + drops.uniform(0.05, 0.3))
        cv2.circle(img, (int(c), int(row)), int(drops.integers(1, 4)), int(LIQUID), -1)
    out.append((img, L))
    out.append((r.render(SurfaceLine(0.0, -5.0), rng), 1.0))
    return out


def test_compiled_pipeline_equals_the_numpy_pipeline(tank, rng):
    """The compiled per-point steps (_pipeline.c) against the NumPy path, frame by frame:
    the same flags and counts, angles and heights to round-off."""
    r = Renderer(tank)
    fast, ref = ImagePipeline(tank, r.geometry), ImagePipeline(tank, r.geometry, native=False)
    if not fast.native:
        pytest.skip("no C compiler: the compiled pipeline is unavailable (NumPy path in use)")
    flagged = 0
    for img, L in _frames_for_comparison(tank, rng):
        a, b = fast.process(img, L), ref.process(img, L)
        assert (a.quality_ok, a.flags, a.n_points) == (b.quality_ok, b.flags, b.n_points)
        for f in ("theta_rad", "z_rod_m", "theta_fit_rad", "outlier_fraction", "coverage"):
            u, v = getattr(a, f), getattr(b, f)
            assert (math.isnan(u) and math.isnan(v)) or abs(u - v) <= 1e-12, (f, u, v)
        flagged += not a.quality_ok
    assert flagged >= 3  # the stepped, splashed and empty frames: both branches compared


def _random_frames(tank, rng, n: int) -> list[tuple[np.ndarray, float, tuple[float, float] | None]]:
    """Noisy frames of random straight and wavy surfaces at random fills, some splashed, with
    each frame's board length and surface band (None: the whole frame)."""
    from cosim.sensing.pipeline import surface_band_m

    r, board = Renderer(tank), BoardGeometry()
    g = r.geometry
    out = []
    for k in range(n):
        fill = float(rng.uniform(0.2, 0.9))
        L = board.board_length_m(tank, fill)
        th = float(rng.uniform(-0.5, 0.5))
        line = SurfaceLine.level(tank, fill, th)
        if k % 3 == 0:
            y = np.linspace(-1.3, 1.3, 200)
            surf = SurfacePolyline(y, line.z_at(y) + rng.uniform(0.0, 0.05) * np.sin(rng.uniform(2.0, 12.0) * y))
        else:
            surf = line
        img = r.render(surf, rng)
        if k % 5 == 0:
            for _ in range(int(rng.integers(1, 8))):
                c, row = g.to_pixels(rng.uniform(-L / 2, L / 2), rng.uniform(-0.4, 0.4))
                cv2.circle(img, (int(c), int(row)), int(rng.integers(1, 4)), int(LIQUID), -1)
        out.append((img, L, None if k % 2 else surface_band_m(tank, fill, L)))
    return out


def test_compiled_edges_equal_opencv_pixel_for_pixel(tank, rng):
    """The compiled path's own Gaussian blur and Canny give OpenCV's edge points exactly: the
    sub-pixel edge points under the board (blur -> Canny -> wall mask -> gradient parabola)
    of the compiled path equal the reference path's (cv2.GaussianBlur, cv2.Canny, cv2.Sobel)
    bit for bit, for every blur size, on noisy, curved and splashed frames."""
    from cosim.sensing.pipeline import BLUR_SIZES_PX, PipelineConfig

    r = Renderer(tank)
    frames = _random_frames(tank, rng, 60)
    compared = 0
    for k in BLUR_SIZES_PX:
        cfg = PipelineConfig(blur_px=k)
        fast, ref = ImagePipeline(tank, r.geometry, cfg), ImagePipeline(tank, r.geometry, cfg, native=False)
        if not fast.native:
            pytest.skip("no C compiler: the compiled pipeline is unavailable (reference path in use)")
        for img, L, band in frames:
            fast.process(img, L, band)
            reader = fast._readers[(fast.window(L, band), L)]
            n = int(reader.out[8])
            Y, Z, col = ref.board_points(img, L, band)
            assert n == Y.size
            assert np.array_equal(reader.arrays["Y"][:n], Y) and np.array_equal(reader.arrays["Z"][:n], Z)
            assert np.array_equal(reader.arrays["col"][:n], col)
            compared += n
    assert compared > 10000


def test_compiled_guide_line_equals_numpy(rng):
    """The Huber guide line, compiled and NumPy, on point sets with outliers (and too few)."""
    from cosim.sensing.compiled import clib
    from cosim.sensing.pipeline import guide_line

    if clib() is None:
        pytest.skip("no C compiler: the compiled guide is unavailable")
    for k in range(300):
        n = int(rng.integers(0, 150))
        Y = rng.uniform(-60.0, 60.0, n).astype(np.float32)
        Z = (rng.uniform(-0.6, 0.6) * Y + rng.normal(0.0, 0.7, n)).astype(np.float32)
        if n > 5 and k % 3 == 0:
            Z[: n // 5] += rng.uniform(-30.0, 30.0, n // 5).astype(np.float32)
        a, b = guide_line(Y, Z), guide_line(Y, Z, native=False)
        assert (a is None) == (b is None) == (n < 2)
        if a is not None and b is not None:
            assert abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-7, (a, b)


def test_guide_line_ignores_outliers(rng):
    """The guide is robust: a tenth of the points 25 px off the line at one end tilt it by
    under a degree, where an unweighted fit tilts by about 7."""
    from cosim.sensing.pipeline import guide_line

    Y = np.linspace(-50.0, 50.0, 101).astype(np.float32)
    Z = (0.2 * Y + 3.0 + rng.normal(0.0, 0.3, Y.size)).astype(np.float32)
    Z[80::2] += 25.0
    slope = np.polyfit(Y, Z, 1)[0]
    assert math.atan(slope) - math.atan(0.2) > math.radians(5.0)
    for native in (True, False):
        th, z0 = guide_line(Y, Z, native=native)
        assert abs(th - math.atan(0.2)) < math.radians(1.0) and abs(z0 - 3.0) < 0.5, (th, z0)


def test_compiled_board_fit_equals_numpy(rng):
    """floatboard.fit_board_line, compiled and NumPy, on noisy curved point sets (with
    non-finite points and too few points)."""
    from cosim.sensing import floatboard

    if floatboard.clib() is None:
        pytest.skip("no C compiler: the compiled board fit is unavailable")
    for k in range(300):
        n = int(rng.integers(0, 200))
        y = rng.uniform(-1.2, 1.2, n)
        z = 0.3 * y + 0.05 * np.sin(7.0 * y) + rng.normal(0.0, 0.01, n)
        if n > 3 and k % 4 == 0:
            z[2] = np.nan
        L = float(rng.uniform(0.1, 2.5))
        a, b = floatboard.fit_board_line(y, z, L), floatboard.fit_board_line(y, z, L, native=False)
        assert a[2] == b[2]
        assert (math.isnan(a[0]) and math.isnan(b[0])) or (abs(a[0] - b[0]) < 1e-12 and abs(a[1] - b[1]) < 1e-12)
