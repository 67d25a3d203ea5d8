"""The sensing chain's compiled per-point steps (``_pipeline.c``), loaded through ctypes.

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
    L, D = ctypes.c_long, ctypes.c_double
    lib.edge_points.argtypes = [L, L, u8p, i16p, L, L, D, D, D, L, f32p, f32p, i32p]
    lib.edge_points.restype = L
    lib.board_fit.argtypes = [L, f64p, f64p, D, u8p, f64p]
    lib.board_fit.restype = None
    lib.board_read.argtypes = [L, f32p, f32p, i32p, D, D, D, D, D, D, f32p, i64p, f64p, f64p, i32p, f32p,
                               u8p, u8p, f64p]
    lib.board_read.restype = ctypes.c_int
    return lib


