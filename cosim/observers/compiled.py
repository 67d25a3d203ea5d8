"""The observers' compiled filter arithmetic (``_filters.c``), loaded through ctypes.

Built on first use like the pendulum kernels (:func:`cosim.pendulum.native.compiled`); None
when no C compiler works or ``SLOSH_COSIM_KERNELS=numpy``: the filters then run their NumPy
twins (:mod:`cosim.observers.ukf`, :mod:`cosim.observers.modal_kf`).
"""

from __future__ import annotations

import ctypes
from functools import lru_cache
from pathlib import Path

_C_SOURCE = Path(__file__).resolve().with_name("_filters.c")
dp = ctypes.POINTER(ctypes.c_double)

MAX_STATE, MAX_MEASUREMENT = 16, 8
"""Sizes the compiled path handles (``UKF_MAX_N``, ``UKF_MAX_M`` in ``_filters.c``)."""


@lru_cache(maxsize=1)
def clib() -> ctypes.CDLL | None:
    """The compiled library, or None (NumPy path)."""
    from cosim.pendulum.native import compiled

    lib = compiled(_C_SOURCE, "filters", "observer filters")
    if lib is None:
        return None
    L, D = ctypes.c_long, ctypes.c_double
    lib.ukf_sigma.argtypes = [L, D, dp, dp, dp]
    lib.ukf_predict_finish.argtypes = [L, D, dp, dp, dp, dp, dp, dp]
    lib.ukf_update.argtypes = [L, L, dp, dp, dp, dp, dp, dp, dp, dp, dp, dp]
    for f in (lib.ukf_sigma, lib.ukf_predict_finish, lib.ukf_update):
        f.restype = ctypes.c_int
    lib.modal_kf_packed.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.modal_kf_packed.restype = ctypes.c_int
    P = ctypes.c_void_p  # the kernels' functions by address
    lib.paper_ukf_step.argtypes = [dp, dp, P, dp, P, dp, dp, dp, ctypes.c_int, D, *([dp] * 13)]
    lib.paper_ukf_step.restype = ctypes.c_int
    lib.full_ukf_step.argtypes = [dp, dp, P, dp, P, dp, dp, dp, ctypes.c_int, D, *([dp] * 11)]
    lib.full_ukf_step.restype = ctypes.c_int
    return lib
