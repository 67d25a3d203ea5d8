"""The image pipeline's compiled path (``_pipeline.c``), loaded through ctypes.

Built on first use like the pendulum kernels (:func:`cosim.pendulum.native.compiled`); None
when no C compiler works or ``SLOSH_COSIM_KERNELS=numpy``: the callers then run their NumPy
twins (:mod:`cosim.sensing.pipeline`, :func:`cosim.sensing.floatboard.fit_board_line`).
"""

from __future__ import annotations

import ctypes
from functools import lru_cache
from pathlib import Path

import numpy as np

_C_SOURCE = Path(__file__).resolve().with_name("_pipeline.c")
u8p, i16p = ctypes.POINTER(ctypes.c_uint8), ctypes.POINTER(ctypes.c_int16)
i32p, i64p = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_int64)
f32p, f64p = ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_double)
PTR = {np.dtype(t).str: p for t, p in ((np.uint8, u8p), (np.int16, i16p), (np.int32, i32p), (np.int64, i64p),
                                         (np.float32, f32p), (np.float64, f64p))}


@lru_cache(maxsize=1)
def clib() -> ctypes.CDLL | None:
    """The compiled library, or None (NumPy path)."""
    from cosim.pendulum.native import compiled

    lib = compiled(_C_SOURCE, "pipeline", "image pipeline", "-O3")
    if lib is None:
        return None
    L, D, P = ctypes.c_long, ctypes.c_double, ctypes.c_void_p
    lib.board_fit.argtypes = [L, P, P, D, P, P]  # addresses as plain integers
    lib.board_fit.restype = None
    lib.ideal_polyline.argtypes = [L, P, P, L, P, D, P, P, P]
    lib.ideal_polyline.restype = None
    lib.guide_line.argtypes = [L, f32p, f32p, D, D, D, f64p, f64p]
    lib.guide_line.restype = ctypes.c_int
    # addresses as plain integers: a frame's call converts four arguments, not twenty
    lib.read_window.argtypes = [P, P, L, P]
    lib.read_window.restype = ctypes.c_int
    return lib


class WindowReader(ctypes.Structure):
    """``window_reader`` of ``_pipeline.c``: one frame window's settings and scratch."""

    _fields_ = [(n, ctypes.c_long) for n in ("h", "w", "r0", "c0")] + [  # type: ignore[assignment]
        ("mask", ctypes.c_void_p), ("mask_stride", ctypes.c_long), ("blur_k", ctypes.c_long)] + [
        (n, ctypes.c_double) for n in ("canny_low", "canny_high", "cx", "cy", "px_per_m", "board_length_m",
                                       "inlier_px", "huber_px", "reps", "aeps")] + [
        ("cap", ctypes.c_long)] + [(n, ctypes.c_void_p) for n in (
            "gray", "edges", "map", "extra", "work", "tmp", "mag", "col", "surf_col", "dx", "dy", "stack", "order",
            "Y", "Z", "r", "surf_r", "wts", "ys", "zs")]


