"""Image sensor pipeline (seed section 6.2): image -> (theta_surf, quality).

Steps, on a frame drawn in the convention of :mod:`cosim.sensing.render`:

1. grayscale (a BGR frame is converted; a gray frame is used as is);
2. edge extraction: Gaussian blur then ``cv2.Canny``; each edge pixel is refined to
   sub-pixel height by a parabola through the vertical gradient magnitude at the rows
   above, at and below it (integer Canny rows alone leave a staircase that biases
   near-level fits by up to 1 deg at 160 px; vertical refinement suffices because the
   surface is within ~30 deg of level);
3. mask everything but the free surface: only edges inside the tank shrunk by
   ``wall_margin_px`` survive (removes the wall outline), and only those of the board's
   columns ``|y| <= L/2`` around the rod (y = 0), with L the board length the pulley sets at
   this fill;
4. a guide line robust to splash (:func:`guide_line`: a Huber line by iteratively reweighted
   orthogonal least squares, in pixel units so the norm's constant is 1.345 px) picks the
   surface in each column: the edge point nearest it and the column's other edge points
   within ``inlier_px`` of that one; their mean height is the column's surface height;
5. theta_surf and the height at the rod are the board fit of those column heights
   (:func:`cosim.sensing.floatboard.fit_board_line`: orthogonal least squares over
   ``|y| <= L/2``, then over the points within L/2 of the rod point along that line), the very
   fit :func:`cosim.sensing.floatboard.ideal_board_reading` applies to the true surface, so
   on a curved surface (higher modes, wall run-up) the pipeline reads the same average as a
   perfect board. (Taking the Huber line itself as the reading down-weights the parts of a
   curved surface farther than ~1 px from the line and read CFD surfaces 0.5 deg RMS off the
   ideal board; counting every edge pixel instead of one height per column over-weights the
   steep parts.)

Two implementations of one algorithm: the reference (OpenCV's ``GaussianBlur`` and ``Canny``,
NumPy for the rest) and the compiled path (``_pipeline.c``: the whole frame in one call, with
its own blur and Canny, equal to OpenCV's pixel for pixel; tested), used when it builds.

Quality (a bad frame gives NaN and flags, never a wrong number). In each image column under
the board the edge points of step 4 are the surface points; other edge points in that column
are extra edges. A smoothly curved surface (higher sloshing modes) therefore passes, while
these fail:
- ``too few edge points``: fewer points than ``min_point_fraction`` x the board's pixel span;
- ``splash``: more than ``max_outlier_fraction`` of the points are extra edges farther than
  ``inlier_px`` from their column's surface point (droplets, foam);
- ``surface broken``: surface points in less than ``min_coverage`` of the board's columns, a
  gap longer than ``max_gap_fraction`` of them, or a jump of more than ``max_jump_px``
  between neighbouring columns.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from cosim.common.errors import check_range
from cosim.physics.tank import EllipticalTank
from cosim.sensing.compiled import WindowReader, clib, f32p, f64p
from cosim.sensing.floatboard import fit_board_line
from cosim.sensing.render import ImageGeometry

BLUR_SIZES_PX = (1, 3, 5, 7)
"""Gaussian kernel sizes of the pipeline: those whose OpenCV kernels are exact binary
fractions, which the compiled path reproduces bit for bit."""
HUBER_PX = 1.345
"""Huber constant of the guide line [px] (95 % efficiency for unit-variance noise)."""
GUIDE_REPS_PX, GUIDE_AEPS_RAD = 0.2, 0.01
"""The guide's convergence: centroid step [px] and angle step [rad] (it only selects points)."""


@dataclass(frozen=True)
class PipelineConfig:
    """Thresholds of the image pipeline (pixel units unless said).

    Attributes:
        blur_px: Gaussian blur kernel size [px] (odd).
        canny_low, canny_high: Canny hysteresis thresholds [gradient units].
        wall_margin_px: edges closer than this to the tank wall are masked [px].
        inlier_px: distance from its column's surface point within which an extra edge
            point still counts as surface [px].
        min_point_fraction, max_outlier_fraction, min_coverage, max_gap_fraction: quality
            thresholds (module docstring) [-].
        max_jump_px: largest surface step between neighbouring columns [px].
    """

    blur_px: int = 3  # 1, 3, 5 or 7: OpenCV's exact (dyadic) Gaussian kernels
    canny_low: float = 40.0
    canny_high: float = 100.0
    wall_margin_px: float = 3.0
    inlier_px: float = 1.5
    min_point_fraction: float = 0.5
    max_outlier_fraction: float = 0.15
    min_coverage: float = 0.8
    max_gap_fraction: float = 0.12
    max_jump_px: float = 3.0

    def __post_init__(self) -> None:
        if self.blur_px not in BLUR_SIZES_PX:
            check_range("pipeline.blur_px", math.nan, why=f"one of {BLUR_SIZES_PX} px")
        check_range("pipeline.canny_low", self.canny_low, gt=0.0, le=self.canny_high)
        check_range("pipeline.canny_high", self.canny_high, gt=0.0, le=2000.0)
        check_range("pipeline.wall_margin_px", self.wall_margin_px, ge=0.0, le=20.0, unit="px")
        check_range("pipeline.inlier_px", self.inlier_px, gt=0.0, le=10.0, unit="px")
        check_range("pipeline.max_jump_px", self.max_jump_px, gt=0.0, le=50.0, unit="px")
        for name in ("min_point_fraction", "max_outlier_fraction", "min_coverage", "max_gap_fraction"):
            check_range(f"pipeline.{name}", getattr(self, name), gt=0.0, le=1.0)


@dataclass(frozen=True)
class PipelineResult:
    """Output of one frame.

    Attributes:
        theta_rad: theta_surf [rad] (tank axes), NaN unless quality_ok.
        z_rod_m: fitted surface height at the rod (y = 0) [m], NaN unless quality_ok.
        theta_fit_rad: the fitted angle whatever the quality (diagnostics only) [rad].
        n_points: edge points under the board; outlier_fraction (extra edges / points) and
            coverage (board columns with a surface point): quality measures [-].
        quality_ok: the frame passed every check; flags: comma-separated failed checks.
    """

    theta_rad: float
    z_rod_m: float
    theta_fit_rad: float
    n_points: int
    outlier_fraction: float
    coverage: float
    quality_ok: bool
    flags: str


class ImagePipeline:
    """The steps of seed section 6.2 (module docstring) for one tank and image geometry."""

    def __init__(self, tank: EllipticalTank, geometry: ImageGeometry, config: PipelineConfig | None = None,
                 native: bool = True) -> None:
        self.tank = tank
        self.geometry = g = geometry
        self.config = cfg = config or PipelineConfig()
        cols = np.arange(g.width_px, dtype=float)
        rows = np.arange(g.height_px, dtype=float)
        y, z = g.to_tank(cols[None, :], rows[:, None])
        m = cfg.wall_margin_px / g.px_per_m
        inside = (y / (tank.a_m - m)) ** 2 + (z / (tank.b_m - m)) ** 2 < 1.0
        self.mask = np.where(inside, 255, 0).astype(np.uint8)
        self._windows: dict = {}
        self._lib = clib() if native else None
        self.native = self._lib is not None
        """Frames are read by the compiled path (``_pipeline.c``); False: the reference path."""
        if self._lib is None:
            import cv2  # the reference path only: the compiled path runs without OpenCV

            # one OpenCV thread: on frames of ~100 x 60 px the thread hand-off costs more than
            # the split saves (a frame took 25 % longer with OpenCV's default pool on 2 cores)
            cv2.setNumThreads(1)
        self._readers: dict[tuple, _CompiledReader] = {}

    def window(self, board_length_m: float, z_band_m: tuple[float, float] | None) -> tuple[int, int, int, int]:
        """Pixel window (row0, row1, col0, col1) that can hold the surface under the board:
        columns of ``|y| <= L/2``, rows of ``z`` in ``z_band_m`` (whole height if None), plus
        a margin for the blur and the gradient stencil."""
        key = (board_length_m, z_band_m)
        if key not in self._windows:
            g, pad = self.geometry, int(self.config.blur_px) + 2
            c_lo, c_hi = g.to_pixels(np.array([0.5, -0.5]) * board_length_m, np.zeros(2))[0]
            c0, c1 = max(math.floor(c_lo) - pad, 0), min(math.ceil(c_hi) + pad + 1, g.width_px)
            r0, r1 = 0, g.height_px
            if z_band_m is not None:
                r_top, r_bot = g.to_pixels(np.zeros(2), np.array([z_band_m[1], z_band_m[0]]))[1]
                r0, r1 = max(math.floor(r_top) - pad, 0), min(math.ceil(r_bot) + pad + 1, g.height_px)
            self._windows[key] = (r0, r1, c0, c1)
        return self._windows[key]

    def edges(self, image: np.ndarray, win: tuple[int, int, int, int] | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """Steps 1-3 (wall mask) inside ``win``: (masked Canny edge map uint8, blurred gray).
        ``image``: the whole frame, or only its ``win`` part (:meth:`Renderer.render`'s
        ``window``)."""
        import cv2

        r0, r1, c0, c1 = win or (0, image.shape[0], 0, image.shape[1])
        gray = _gray(image)
        g = self.geometry
        if gray.shape == (g.height_px, g.width_px):
            gray = gray[r0:r1, c0:c1]
        elif gray.shape != (r1 - r0, c1 - c0):
            raise ValueError(f"image pipeline: a {gray.shape[0]} x {gray.shape[1]} px image is neither the "
                             f"{g.height_px} x {g.width_px} px frame nor its {r1 - r0} x {c1 - c0} px window")
        k = int(self.config.blur_px)
        if k > 1:
            gray = cv2.GaussianBlur(gray, (k, k), 0)
        e = cv2.Canny(gray, self.config.canny_low, self.config.canny_high)
        return cv2.bitwise_and(e, self.mask[r0:r1, c0:c1]), gray

    def edge_points(self, image: np.ndarray, win: tuple[int, int, int, int] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Sub-pixel edge points (col, row) [px, full-image coordinates] inside ``win``."""
        import cv2

        e, gray = self.edges(image, win)
        r0, _, c0, _ = win or (0, 0, 0, 0)
        nz = cv2.findNonZero(e)  # much cheaper than np.nonzero on small images
        if nz is None:
            return np.zeros(0, np.float32), np.zeros(0, np.float32)
        nz = nz.reshape(-1, 2)  # (N, 1, 2) in OpenCV 4, (N, 2) in 5
        cols, rows = nz[:, 0], nz[:, 1]
        inner = (rows > 0) & (rows < e.shape[0] - 1)  # the stencil needs a row above and below
        cols, rows = cols[inner], rows[inner]
        gy = cv2.Sobel(gray, cv2.CV_16S, 0, 1, ksize=3)
        g0, g1, g2 = (np.abs(gy[rows + d, cols].astype(np.float32)) for d in (-1, 0, 1))
        den = g0 - 2.0 * g1 + g2
        peak = den < -1e-6
        off = np.zeros_like(den)
        off[peak] = np.clip(0.5 * (g0[peak] - g2[peak]) / den[peak], -0.5, 0.5)
        return (cols + c0).astype(np.float32), rows + r0 + off

    def board_points(self, image: np.ndarray, board_length_m: float, z_band_m: tuple[float, float] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Steps 1-3 (reference path): the sub-pixel edge points under the board's columns, as
        (Y, Z) float32 pixel units in tank orientation (``Y = y px_per_m``, ``Z = z px_per_m``)
        and their image column (int32), in the row-major order of the edge map."""
        g = self.geometry
        win = self.window(board_length_m, z_band_m)
        half = 0.5 * board_length_m * g.px_per_m
        cols, rows = self.edge_points(image, win)
        Y = (g.cx - cols).astype(np.float32)
        Z = (g.cy - rows).astype(np.float32)
        sel = np.abs(Y) <= half
        return Y[sel], Z[sel], cols[sel].astype(np.int32)

    def process(self, image: np.ndarray, board_length_m: float,
                z_band_m: tuple[float, float] | None = None) -> PipelineResult:
        """theta_surf and quality of one frame, the board being ``board_length_m`` long.

        ``z_band_m``: (lowest, highest) surface height [m] possible under the board (tank
        axes); edges are only extracted there (a cost saving, see :func:`surface_band_m`).
        ``image``: the whole frame or only its :meth:`window` (the same reading).
        """
        cfg, g = self.config, self.geometry
        read = self._read_reference if self._lib is None else self._read_compiled
        status, (theta, z0, n_fit, n, outlier_fraction, coverage, max_jump, max_gap, n_points) = read(
            image, board_length_m, z_band_m)
        if status == 3:  # no guide line
            return PipelineResult(math.nan, math.nan, math.nan, int(n_points), math.nan, 0.0, False,
                                  "too few edge points")
        if status == 1:  # fewer than two columns under the board
            return PipelineResult(math.nan, math.nan, math.nan, int(n_fit), math.nan, 0.0, False,
                                  "too few edge points")
        flags = []
        if n < cfg.min_point_fraction * board_length_m * g.px_per_m:
            flags.append("too few edge points")
        if outlier_fraction > cfg.max_outlier_fraction:
            flags.append("splash")
        if coverage < cfg.min_coverage or max_gap > cfg.max_gap_fraction or max_jump > cfg.max_jump_px:
            flags.append("surface broken")
        ok = not flags
        return PipelineResult(theta if ok else math.nan, float(z0) if ok else math.nan, theta, int(n),
                              outlier_fraction, coverage, ok, ",".join(flags))

    def _read_reference(self, image: np.ndarray, board_length_m: float, z_band_m: tuple[float, float] | None
                        ) -> tuple[int, tuple[float, ...]]:
        """Steps 1-5 on the reference path: (status, (theta, z0 [m], points in the fit, points
        under the fitted board, outlier fraction, coverage, largest jump [px], largest gap
        fraction, edge points under the board's columns)); status 0 read, 1 fewer than two
        columns, 3 no guide line (the compiled path's codes)."""
        Y, Z, col = self.board_points(image, board_length_m, z_band_m)
        guide = guide_line(Y, Z, native=False)
        if guide is None:
            return 3, (math.nan, math.nan, 0, 0, math.nan, 0.0, 0.0, 0.0, Y.size)
        out = self._read_numpy(Y, Z, col, guide, board_length_m)
        return (0 if math.isfinite(out[0]) else 1), (*out, Y.size)

    def _read_numpy(self, Y: np.ndarray, Z: np.ndarray, col: np.ndarray, guide: tuple[float, float],
                    board_length_m: float) -> tuple[float, float, int, int, float, float, float, float]:
        """Steps 4-5 and the quality measures: (theta, z0 [m], points in the fit, points under
        the fitted board, outlier fraction, coverage, largest jump [px], largest gap fraction)."""
        cfg, g = self.config, self.geometry
        half = 0.5 * board_length_m * g.px_per_m
        tg, zg = guide
        c, sn = math.cos(tg), math.sin(tg)
        r = c * (Z - zg) - sn * Y  # px off the guide line
        # per column, the surface is the edge point nearest the guide line and those within
        # inlier_px of it; the column's other edge points are extra edges
        order = np.lexsort((np.abs(r), col))
        col, r, Y, Z = col[order], r[order], Y[order], Z[order]
        first = np.empty(col.size, bool)
        first[0], first[1:] = True, col[1:] != col[:-1]
        idx = np.cumsum(first) - 1
        surf_col, surf_r = col[first], r[first]
        extra = np.abs(r - surf_r[idx]) > cfg.inlier_px
        # the column's surface height: mean of its surface points (a surface steeper than
        # 45 deg locally leaves several edge pixels in a column, around the true height)
        w = (~extra).astype(np.float64)
        ys, zs = Y[first], np.bincount(idx, w * Z) / np.bincount(idx, w)
        theta, z0, n_fit = fit_board_line(ys / g.px_per_m, zs / g.px_per_m, board_length_m, native=False)
        if not math.isfinite(theta):
            return math.nan, math.nan, n_fit, 0, math.nan, 0.0, 0.0, 0.0
        c, sn = math.cos(theta), math.sin(theta)
        # quality over the edge points under the board (along the fitted line)
        board = np.abs(Y * c + (Z - z0 * g.px_per_m) * sn) <= half
        n = int(board.sum())
        outlier_fraction = np.count_nonzero(extra & board) / max(n, 1)
        reach = half * c
        c_lo, c_hi = math.ceil(g.cx - reach), math.floor(g.cx + reach)
        n_cols = max(c_hi - c_lo + 1, 1)
        inside = (surf_col >= c_lo) & (surf_col <= c_hi)
        coverage = np.count_nonzero(inside) / n_cols
        steps = np.diff(surf_col)
        jump = np.abs(np.diff(surf_r))[steps == 1]
        max_jump = float(jump.max()) if jump.size else 0.0
        gaps = np.diff(np.concatenate(([c_lo - 1], surf_col[inside], [c_hi + 1]))) - 1
        max_gap = float(gaps.max()) / n_cols
        return theta, z0, n_fit, n, outlier_fraction, coverage, max_jump, max_gap

    def _read_compiled(self, image: np.ndarray, board_length_m: float, z_band_m: tuple[float, float] | None
                       ) -> tuple[int, tuple[float, ...]]:
        """:meth:`_read_reference` in one C call (``_pipeline.c``, ``read_window``)."""
        win = self.window(board_length_m, z_band_m)
        reader = self._readers.get((win, board_length_m))
        if reader is None:
            reader = self._readers[(win, board_length_m)] = _CompiledReader(self, win, board_length_m)
        gray = _gray(image)
        if gray.dtype != np.uint8 or gray.strides[1] != 1:
            gray = np.ascontiguousarray(gray, dtype=np.uint8)
        g = self.geometry
        r0, r1, c0, c1 = win
        if gray.shape == (g.height_px, g.width_px):
            addr = gray.ctypes.data + r0 * gray.strides[0] + c0
        elif gray.shape == (r1 - r0, c1 - c0):
            addr = gray.ctypes.data
        else:
            raise ValueError(f"image pipeline: a {gray.shape[0]} x {gray.shape[1]} px image is neither the "
                             f"{g.height_px} x {g.width_px} px frame nor its {r1 - r0} x {c1 - c0} px window")
        assert self._lib is not None
        status = self._lib.read_window(reader.addr, addr, gray.strides[0], reader.out_addr)
        if status == 2:
            raise MemoryError("image pipeline: out of memory in read_window")
        o = reader.out
        return status, (float(o[0]), float(o[1]), int(o[2]), int(o[3]), float(o[4]), float(o[5]), float(o[6]),
                        float(o[7]), int(o[8]))


class _CompiledReader:
    """The compiled path's settings and scratch for one window and board length (made once)."""

    def __init__(self, pipeline: ImagePipeline, win: tuple[int, int, int, int], board_length_m: float) -> None:
        cfg, g = pipeline.config, pipeline.geometry
        r0, r1, c0, c1 = win
        h, w = r1 - r0, c1 - c0
        n, border = h * w, (h + 2) * (w + 2)
        long_t = np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}")
        self.arrays = {name: np.zeros(size, dtype) for name, (size, dtype) in {
            "gray": (n, np.uint8), "edges": (n, np.uint8), "map": (border, np.uint8), "extra": (n, np.uint8),
            "work": (n, np.uint8), "tmp": (n, np.int32), "mag": (border, np.int32), "col": (n, np.int32),
            "surf_col": (n, np.int32), "dx": (n, np.int16), "dy": (n, np.int16), "stack": (n, long_t),
            "order": (n, long_t), "Y": (n, np.float32), "Z": (n, np.float32), "r": (n, np.float32),
            "surf_r": (n, np.float32), "wts": (n, np.float64), "ys": (n, np.float64), "zs": (n, np.float64),
        }.items()}
        self.mask = pipeline.mask  # kept alive: the struct points into it
        self.struct = WindowReader(
            h=h, w=w, r0=r0, c0=c0, mask=self.mask.ctypes.data + r0 * self.mask.strides[0] + c0,
            mask_stride=self.mask.strides[0], blur_k=int(cfg.blur_px), canny_low=cfg.canny_low,
            canny_high=cfg.canny_high, cx=g.cx, cy=g.cy, px_per_m=g.px_per_m, board_length_m=board_length_m,
            inlier_px=cfg.inlier_px, huber_px=HUBER_PX, reps=GUIDE_REPS_PX, aeps=GUIDE_AEPS_RAD, cap=n,
            **{name: a.ctypes.data for name, a in self.arrays.items()})
        self.addr = ctypes.addressof(self.struct)
        self.out = np.zeros(9)
        self.out_addr = self.out.ctypes.data


def _gray(image: np.ndarray) -> np.ndarray:
    """A gray frame as is; a BGR frame converted (OpenCV's weights)."""
    if image.ndim == 2:
        return image
    import cv2

    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def surface_band_m(tank: EllipticalTank, fill: float, board_length_m: float,
                   max_angle_rad: float = math.radians(35.0)) -> tuple[float, float]:
    """(lowest, highest) height [m] a straight surface holding ``fill`` can reach under a
    board of ``board_length_m`` for angles up to +-``max_angle_rad`` (wider than the board's
    range, so over-range slopes are still seen and reported as saturated)."""
    z = [tank.surface_offset_m(fill, float(t)) / math.cos(t) for t in np.linspace(-max_angle_rad, max_angle_rad, 29)]
    reach = 0.5 * board_length_m * math.sin(max_angle_rad)
    return min(z) - reach, max(z) + reach


def guide_line(Y: np.ndarray, Z: np.ndarray, native: bool = True) -> tuple[float, float] | None:
    """Huber line through points [px]: (angle [rad] in (-pi/2, pi/2), Z at Y = 0 [px]), or None
    for fewer than two points or a near-vertical line.

    Iteratively reweighted orthogonal least squares from the unweighted fit: weight 1 within
    :data:`HUBER_PX` of the line, ``HUBER_PX / distance`` beyond; it stops when the angle moves
    less than :data:`GUIDE_AEPS_RAD` and the weighted centroid less than :data:`GUIDE_REPS_PX`
    (at most 30 fits). Only a guide: it selects points, the reading is a least-squares fit.
    ``native``: the compiled twin (``_pipeline.c``), when it builds."""
    lib = clib() if native else None
    if lib is not None:
        y32, z32 = (np.ascontiguousarray(a, dtype=np.float32) for a in (Y, Z))
        work, out = np.empty(max(y32.size, 1)), np.empty(2)
        ok = lib.guide_line(y32.size, y32.ctypes.data_as(f32p), z32.ctypes.data_as(f32p), HUBER_PX, GUIDE_REPS_PX,
                            GUIDE_AEPS_RAD, work.ctypes.data_as(f64p), out.ctypes.data_as(f64p))
        return (float(out[0]), float(out[1])) if ok else None
    if Y.size < 2:
        return None
    y, z = np.asarray(Y, np.float64), np.asarray(Z, np.float64)
    w = np.ones_like(y)
    phi = my = mz = 0.0
    for it in range(30):
        sw = w.sum()
        ny, nz = (w * y).sum() / sw, (w * z).sum() / sw
        dy, dz = y - ny, z - nz
        nphi = 0.5 * math.atan2(2.0 * (w * dy * dz).sum(), (w * dy * dy).sum() - (w * dz * dz).sum())
        done = it > 0 and abs(nphi - phi) < GUIDE_AEPS_RAD and math.hypot(ny - my, nz - mz) < GUIDE_REPS_PX
        phi, my, mz = nphi, ny, nz
        if done:
            break
        d = np.abs(math.cos(phi) * (z - mz) - math.sin(phi) * (y - my))
        w = HUBER_PX / np.maximum(d, HUBER_PX)
    if math.cos(phi) < 1e-6:
        return None
    return phi, mz - math.tan(phi) * my
