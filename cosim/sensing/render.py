"""Renderer: a free-surface description -> a grayscale image of the tank cross-section.

Image convention (every sensing module uses it): the section is seen from BEHIND the vehicle,
looking forward (+x into the image). The vehicle's left (+y) is on the image LEFT, up (+z) is
the image top, so

    col = cx - y * px_per_m,    row = cy - z * px_per_m,

with ``(cx, cy) = ((W - 1) / 2, (H - 1) / 2)`` the tank centre and pixel (row, col) centred at
integer coordinates (OpenCV). A positive surface angle (rising towards +y) rises to the image
left. The tank fills the image up to ``margin_px`` on the tighter side; pixels are square.

Intensities (uint8): background outside the tank ``BG``, air ``AIR``, liquid ``LIQUID``, with
anti-aliased (area-coverage) edges, then a lighting model (per-frame gain, offset and a linear
gradient in a random direction) and Gaussian camera noise. Noise is drawn from a small bank of
frames generated once from the caller's rng and cropped at a random offset per frame: the
same statistics at a fraction of the cost of fresh normal deviates.

Also here: storing frames in the run's HDF5 file and writing an animation of a run.
"""

from __future__ import annotations

# OpenCV is imported inside the functions that draw: reading a scenario must not load it.
import ctypes
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from cosim.common.errors import check_range
from cosim.common.state import State, Stateful, generator_from_state
from cosim.physics.tank import EllipticalTank
from cosim.sensing.surface import SurfaceDescription, SurfaceField, SurfaceLine, SurfacePolyline

BG, AIR, LIQUID = 90.0, 210.0, 50.0
"""Gray levels of the background, the air and the liquid before lighting and noise."""

_NOISE_BANK = 8
_NOISE_PAD = 16

_C_SOURCE = Path(__file__).resolve().with_name("_render.c")


@lru_cache(maxsize=1)
def _clib() -> ctypes.CDLL | None:
    """The compiled per-pixel arithmetic (``_render.c``), or None (NumPy path)."""
    from cosim.pendulum.native import compiled

    lib = compiled(_C_SOURCE, "render", "image renderer", "-O3")  # -O3: the per-pixel loops vectorise
    if lib is None:
        return None
    L, D, P = ctypes.c_long, ctypes.c_double, ctypes.c_void_p  # addresses as plain integers: cheap calls
    lib.paint_line.argtypes = [P, D, D, D]
    lib.paint_columns.argtypes = [P]
    lib.paint_polyline.argtypes = [P, L, P, P]
    lib.paint_frame.argtypes = [P, P, P, P, L]
    for f in (lib.paint_line, lib.paint_columns, lib.paint_polyline, lib.paint_frame):
        f.restype = None
    return lib


class _Painter(ctypes.Structure):
    """``painter`` of ``_render.c``: one window of the frame and the renderer's tables."""

    _fields_ = [(n, ctypes.c_long) for n in ("w", "r0", "r1", "c0", "c1")] + [
        (n, ctypes.c_void_p) for n in ("y_px", "row_z_px", "base", "liq_gain", "ramp_c", "ramp_r", "col_y_m")] + [
        ("px_per_m", ctypes.c_double)] + [(n, ctypes.c_void_p) for n in ("cov", "zs_px", "out")]


@dataclass(frozen=True)
class RenderConfig:
    """Resolution and noise of the virtual camera.

    Attributes:
        width_px, height_px: image size [px].
        margin_px: free border around the tank [px].
        noise_sigma: camera noise standard deviation [gray levels]; 0 disables all noise.
        gain_sigma: per-frame lighting gain standard deviation [-].
        offset_sigma: per-frame lighting offset standard deviation [gray levels].
        gradient: amplitude of a per-frame linear lighting ramp (uniform in +-gradient at the
            image border) [gray levels].
    """

    width_px: int = 160
    height_px: int = 120
    margin_px: int = 4
    noise_sigma: float = 4.0
    gain_sigma: float = 0.05
    offset_sigma: float = 5.0
    gradient: float = 10.0

    def __post_init__(self) -> None:
        check_range("render.width_px", self.width_px, ge=32, le=4096, unit="px")
        check_range("render.height_px", self.height_px, ge=24, le=4096, unit="px")
        check_range("render.margin_px", self.margin_px, ge=2, le=min(self.width_px, self.height_px) / 4, unit="px")
        check_range("render.noise_sigma", self.noise_sigma, ge=0.0, le=50.0, unit="gray levels")
        check_range("render.gain_sigma", self.gain_sigma, ge=0.0, le=0.5)
        check_range("render.offset_sigma", self.offset_sigma, ge=0.0, le=50.0, unit="gray levels")
        check_range("render.gradient", self.gradient, ge=0.0, le=60.0, unit="gray levels")

    @property
    def noisy(self) -> bool:
        return self.noise_sigma > 0.0


@dataclass(frozen=True)
class ImageGeometry:
    """Mapping between tank axes [m] and pixel coordinates (see module docstring)."""

    width_px: int
    height_px: int
    px_per_m: float
    cx: float
    cy: float

    @classmethod
    def for_tank(cls, tank: EllipticalTank, cfg: RenderConfig) -> ImageGeometry:
        s = min((cfg.width_px - 1 - 2 * cfg.margin_px) / (2 * tank.a_m),
                (cfg.height_px - 1 - 2 * cfg.margin_px) / (2 * tank.b_m))
        return cls(cfg.width_px, cfg.height_px, s, (cfg.width_px - 1) / 2.0, (cfg.height_px - 1) / 2.0)

    def to_pixels(self, y_m: np.ndarray, z_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(col, row) [px] of tank-axes points."""
        return self.cx - np.asarray(y_m) * self.px_per_m, self.cy - np.asarray(z_m) * self.px_per_m

    def to_tank(self, col: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(y, z) [m] of pixel coordinates."""
        return (self.cx - np.asarray(col, float)) / self.px_per_m, (self.cy - np.asarray(row, float)) / self.px_per_m


class Renderer(Stateful):
    """Draws surface descriptions of one tank at one resolution.

    Call order: construct -> ``render`` per frame (any number, any surface kind).
    ``native``: the per-pixel arithmetic in C (``_render.c``) when available, else NumPy (the
    two paths are tested to draw the same frames, to one gray level on rounding ties).
    """

    def __init__(self, tank: EllipticalTank, config: RenderConfig | None = None, native: bool = True) -> None:
        self._lib = _clib() if native else None
        self.native = self._lib is not None
        self.tank = tank
        self.config = config or RenderConfig()
        self.geometry = g = ImageGeometry.for_tank(tank, self.config)
        cols = np.arange(g.width_px, dtype=np.float64)
        rows = np.arange(g.height_px, dtype=np.float64)
        self.col_y_m, _ = g.to_tank(cols, np.zeros_like(cols))
        _, self.row_z_m = g.to_tank(np.zeros_like(rows), rows)
        yy, zz = np.meshgrid(self.col_y_m, self.row_z_m)
        # anti-aliased tank: coverage from the first-order pixel distance to the ellipse
        a, b = tank.a_m, tank.b_m
        f = np.sqrt((yy / a) ** 2 + (zz / b) ** 2)
        grad = np.hypot(yy / (a * a), zz / (b * b)) / np.maximum(f, 1e-12)
        dist_px = (f - 1.0) / np.maximum(grad, 1e-12) * g.px_per_m
        self.tank_cover = np.clip(0.5 - dist_px, 0.0, 1.0).astype(np.float32)
        self._row_z_px = (g.cy - rows).astype(np.float32)[:, None]  # z * px_per_m of each row
        self._y_px = np.ascontiguousarray(np.broadcast_to((g.cx - cols).astype(np.float32)[None, :], yy.shape))
        self._z_px = np.ascontiguousarray(np.broadcast_to(self._row_z_px, yy.shape))
        self._base = (BG + (AIR - BG) * self.tank_cover).astype(np.float32)
        self._liq_gain = ((LIQUID - AIR) * self.tank_cover).astype(np.float32)
        self._ramp_c = np.ascontiguousarray(self._y_px / -max(g.cx, 1.0))  # -1 (left) .. 1 (right)
        self._ramp_r = np.ascontiguousarray(self._z_px / -max(g.cy, 1.0))  # -1 (top) .. 1 (bottom)
        self._noise: np.ndarray | None = None
        self._noise_drawn_from: Mapping[str, Any] | None = None  # the generator's state when the bank was drawn
        if self._lib is not None:
            h, w = g.height_px, g.width_px
            self._cov = np.zeros((h, w), np.float32)
            self._row_z = np.ascontiguousarray(self._row_z_px[:, 0])
            self._zs_px = np.zeros(w, np.float32)
            self._out = np.zeros((h, w), np.uint8)
            self._cov_addr = self._cov.ctypes.data
            self._light = np.zeros(5)  # noisy, gain, ramp across, ramp down, offset (paint_frame)
            self._light_addr = self._light.ctypes.data
            self._painters: dict[tuple[int, int, int, int], tuple[_Painter, int]] = {}

    def liquid_cover(self, surface: SurfaceDescription) -> np.ndarray:
        """Liquid area coverage (0..1, float32) of each pixel, before clipping to the tank."""
        import cv2

        if isinstance(surface, SurfaceField):
            return self._field_cover(surface)
        if isinstance(surface, SurfaceLine):
            # 0.5 - signed pixel distance above the line, in one C call
            th, s = surface.theta_rad, self.geometry.px_per_m
            cov = cv2.addWeighted(self._y_px, math.sin(th), self._z_px, -math.cos(th), 0.5 + surface.offset_m * s)
        else:
            zs_px = (np.asarray(surface.z_at(self.col_y_m)) * self.geometry.px_per_m).astype(np.float32)
            slope = np.empty_like(zs_px)
            slope[1:-1] = 0.5 * (zs_px[2:] - zs_px[:-2])
            slope[0], slope[-1] = zs_px[1] - zs_px[0], zs_px[-1] - zs_px[-2]
            cos_t = 1.0 / np.sqrt(1.0 + slope * slope)  # turns vertical into normal distance
            cov = (zs_px * cos_t + np.float32(0.5))[None, :] - self._row_z_px * cos_t[None, :]
        return np.clip(cov, 0.0, 1.0, out=cov)

    def _field_cover(self, f: SurfaceField) -> np.ndarray:
        import cv2

        y, z = np.meshgrid(self.col_y_m, self.row_z_m)
        map_x = ((y - f.y0_m) / f.dy_m - 0.5).astype(np.float32)
        map_y = ((z - f.z0_m) / f.dz_m - 0.5).astype(np.float32)
        return cv2.remap(f.alpha, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)

    def render(self, surface: SurfaceDescription, rng: np.random.Generator | None = None,
               window: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """One frame (height_px, width_px) uint8, or only its ``window`` (row0, row1, col0,
        col1) as a (row1 - row0, col1 - col0) array: the same pixels as the whole frame's
        there and the same random draws (what the image pipeline reads, drawn at a fraction
        of the cost). ``rng`` is required when noise is enabled."""
        if self.config.noisy and rng is None:
            raise ValueError("render: rng required when noise_sigma > 0")
        g = self.geometry
        r0, r1, c0, c1 = window or (0, g.height_px, 0, g.width_px)
        if not (0 <= r0 < r1 <= g.height_px and 0 <= c0 < c1 <= g.width_px):
            raise ValueError(f"render: window {window} outside the {g.height_px} x {g.width_px} px frame")
        if self._lib is not None:
            return self._render_c(surface, rng, (r0, r1, c0, c1))
        return self._render_numpy(surface, rng)[r0:r1, c0:c1].copy()

    def _render_numpy(self, surface: SurfaceDescription, rng: np.random.Generator | None) -> np.ndarray:
        import cv2

        img = self.liquid_cover(surface)
        img *= self._liq_gain
        img += self._base
        cfg = self.config
        if cfg.noisy:
            assert rng is not None
            n = rng.standard_normal(2)
            gc, gr = cfg.gradient * rng.uniform(-1.0, 1.0, 2)
            light = cv2.addWeighted(self._ramp_c, gc, self._ramp_r, gr, cfg.offset_sigma * n[1])
            img = cv2.scaleAdd(img, 1.0 + cfg.gain_sigma * n[0], light)
            img += self._noise_frame(rng)
        np.clip(img, 0.0, 255.0, out=img)
        return img.astype(np.uint8)

    def _painter(self, window: tuple[int, int, int, int]) -> int:
        """Address of the C painter of ``window`` (made once per window)."""
        made = self._painters.get(window)
        if made is None:
            g = self.geometry
            q = _Painter(g.width_px, *window, *(getattr(self, k).ctypes.data for k in (
                "_y_px", "_row_z", "_base", "_liq_gain", "_ramp_c", "_ramp_r", "col_y_m")), g.px_per_m,
                self._cov.ctypes.data, self._zs_px.ctypes.data, self._out.ctypes.data)
            made = self._painters[window] = (q, ctypes.addressof(q))
        return made[1]

    def _render_c(self, surface: SurfaceDescription, rng: np.random.Generator | None,
                  window: tuple[int, int, int, int]) -> np.ndarray:
        """:meth:`render` with the per-pixel work in C (same random draws, same order), on
        ``window`` (row0, row1, col0, col1) of the frame."""
        lib, g, cfg = self._lib, self.geometry, self.config
        assert lib is not None
        q = self._painter(window)
        cov = self._cov_addr
        if isinstance(surface, SurfaceLine):
            th = surface.theta_rad
            lib.paint_line(q, math.sin(th), math.cos(th), 0.5 + surface.offset_m * g.px_per_m)
        elif isinstance(surface, SurfacePolyline):
            y, z = (np.ascontiguousarray(a, dtype=np.float64) for a in (surface.y_m, surface.z_m))
            lib.paint_polyline(q, y.size, y.ctypes.data, z.ctypes.data)
        elif isinstance(surface, SurfaceField):
            cov_a = np.ascontiguousarray(np.clip(self._field_cover(surface), 0.0, 1.0), dtype=np.float32)
            cov = cov_a.ctypes.data
        else:
            self._zs_px[:] = np.asarray(surface.z_at(self.col_y_m)) * g.px_per_m
            lib.paint_columns(q)
        light = self._light
        if cfg.noisy:
            assert rng is not None
            n = rng.standard_normal(2)
            gc, gr = cfg.gradient * rng.uniform(-1.0, 1.0, 2)
            addr, stride = self._noise_window(rng)
            light[:] = (1.0, 1.0 + cfg.gain_sigma * float(n[0]), gc, gr, cfg.offset_sigma * float(n[1]))
            lib.paint_frame(q, cov, self._light_addr, addr, stride)
        else:
            light[:] = (0.0, 1.0, 0.0, 0.0, 0.0)
            lib.paint_frame(q, cov, self._light_addr, None, 0)
        r0, r1, c0, c1 = window
        return self._out[r0:r1, c0:c1].copy()

    def _noise_window(self, rng: np.random.Generator) -> tuple[int, int]:
        """:meth:`_noise_frame` as (address of its first element, row stride in elements)."""
        bank, base = self._noise_bank(rng)
        k, i, j = self._noise_offsets(rng)
        _, rows, cols = bank.shape
        return base + bank.itemsize * ((k * rows + i) * cols + j), cols

    def _noise_frame(self, rng: np.random.Generator) -> np.ndarray:
        h, w = self.geometry.height_px, self.geometry.width_px
        bank, _ = self._noise_bank(rng)
        k, i, j = self._noise_offsets(rng)
        return bank[k, i:i + h, j:j + w]

    @staticmethod
    def _noise_offsets(rng: np.random.Generator) -> tuple[int, int, int]:
        """(bank image, row, column) of a frame's noise window. Three scalar draws: the same
        numbers and generator state as ``rng.integers(0, (8, 17, 17))``, at half its cost."""
        return (int(rng.integers(0, _NOISE_BANK)), int(rng.integers(0, _NOISE_PAD + 1)),
                int(rng.integers(0, _NOISE_PAD + 1)))

    def _noise_bank(self, rng: np.random.Generator) -> tuple[np.ndarray, int]:
        """The camera-noise bank (drawn from ``rng`` on first use) and its address: each frame
        takes a random window of one of its images (cheap, and still reproducible)."""
        if self._noise is None:
            h, w = self.geometry.height_px, self.geometry.width_px
            self._noise_drawn_from = rng.bit_generator.state
            self._noise = np.ascontiguousarray((self.config.noise_sigma * rng.standard_normal(
                (_NOISE_BANK, h + _NOISE_PAD, w + _NOISE_PAD))).astype(np.float32))
            self._noise_addr = self._noise.ctypes.data
        return self._noise, self._noise_addr

    # the bank is megabytes of noise: a checkpoint keeps the generator state it came from
    def state(self) -> State:
        return {"noise_drawn_from": self._noise_drawn_from}

    def set_state(self, s: State) -> None:
        drawn_from = s["noise_drawn_from"]
        self._noise, self._noise_drawn_from = None, None
        if drawn_from is not None:
            self._noise_bank(generator_from_state(drawn_from))


# --- frames in HDF5 and as an animation -----------------------------------------------------
def frames_to_hdf5(h5group, frames: np.ndarray, times: np.ndarray, *, geometry: ImageGeometry | None = None) -> None:
    """Store frames (n, h, w) uint8 and their times (n,) [s] in an open h5py group.

    Datasets ``frames`` (gzip, one chunk per frame) and ``frames_time_s``; the image
    convention and, if given, the pixel geometry are attributes of ``frames``.
    """
    frames = np.asarray(frames)
    times = np.asarray(times, dtype=float)
    if frames.ndim != 3 or frames.dtype != np.uint8 or times.shape != (frames.shape[0],):
        raise ValueError(f"frames_to_hdf5: frames must be (n, h, w) uint8 with times (n,); "
                         f"got {frames.shape} {frames.dtype} and {times.shape}")
    n, h, w = frames.shape
    ds = h5group.create_dataset("frames", data=frames, chunks=(1, h, w) if n else None,
                                compression="gzip", compression_opts=4)
    ds.attrs["convention"] = ("gray uint8 (n, row, col); seen from behind the vehicle: "
                              "col = cx - y px_per_m, row = cy - z px_per_m (tank axes)")
    if geometry is not None:
        for k in ("px_per_m", "cx", "cy"):
            ds.attrs[k] = getattr(geometry, k)
    ts = h5group.create_dataset("frames_time_s", data=times)
    ts.attrs["unit"] = "s"


def frames_from_hdf5(h5group) -> tuple[np.ndarray, np.ndarray]:
    """(frames (n, h, w) uint8, times (n,) [s]) as written by :func:`frames_to_hdf5`."""
    return np.asarray(h5group["frames"][...]), np.asarray(h5group["frames_time_s"][...])


def animate(frames: np.ndarray, fps: float, out_path: str | Path) -> Path:
    """Write frames (n, h, w) uint8 as an MP4 (cv2.VideoWriter, 'mp4v'); if that codec is not
    available, write a GIF (Pillow) next to it instead. Returns the path actually written."""
    import cv2

    frames = np.asarray(frames)
    if frames.ndim != 3 or frames.dtype != np.uint8 or frames.shape[0] == 0:
        raise ValueError(f"animate: frames must be (n>0, h, w) uint8; got {frames.shape} {frames.dtype}")
    check_range("animate.fps", fps, gt=0.0, le=1000.0, unit="1/s")
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    _, h, w = frames.shape
    if out.suffix.lower() != ".gif":
        writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), (w, h), True)  # type: ignore[attr-defined]  # cv2 stubs lack it
        try:
            ok = writer.isOpened()
            if ok:
                for f in frames:
                    writer.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
        finally:
            writer.release()
        if ok and out.exists() and out.stat().st_size > 0:
            return out
        out = out.with_suffix(".gif")
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    images[0].save(out, save_all=True, append_images=images[1:], duration=max(1, round(1000.0 / fps)), loop=0)
    return out
