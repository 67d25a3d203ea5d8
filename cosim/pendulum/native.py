"""Compile the project's C sources on first use and call them through ctypes.

Each shared library is cached per content hash of its source under
``$SLOSH_COSIM_CACHE/kernels`` (default ``~/.cache/slosh-cosim/kernels``), so it is built once
per machine and rebuilt only when the code changes. Sources: the generated pendulum kernels
(``_kernels.c``, :func:`library`) and the observers' UKF (``cosim/observers/_ukf.c``). Set
``SLOSH_COSIM_KERNELS=numpy`` to force the NumPy paths (no compiler needed); if no C compiler
works, the NumPy paths are used and a warning says so.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

from cosim.common.cache import cache_root

C_SOURCE = Path(__file__).resolve().parent / "_kernels.c"
MODELS = ("sp", "tp", "dmtp", "tpsp", "lsp")

_dp = ctypes.POINTER(ctypes.c_double)
_long = ctypes.c_long


def _compiler() -> str | None:
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cc and shutil.which(cc):
            return cc
    return None


def _build(source: Path, target: Path, what: str, opt: str) -> None:
    cc = _compiler()
    if cc is None:
        raise OSError("no C compiler found (tried $CC, cc, gcc, clang)")
    target.parent.mkdir(parents=True, exist_ok=True)
    print(f"compiling {what} (first use) -> {target}", file=sys.stderr)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, opt, "-fPIC", "-shared", "-o", str(out), str(source), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise OSError(f"compiling {source} failed ({' '.join(cmd)}):\n{proc.stderr}")
        os.replace(out, target)  # atomic: a concurrent process never loads half a library


def compiled(source: Path, name: str, what: str, opt: str = "-O2") -> ctypes.CDLL | None:
    """The shared library ``lib<name>.so`` built from ``source`` with optimisation ``opt``
    (cached by content hash and flags), or None when the NumPy path must be used
    (``SLOSH_COSIM_KERNELS=numpy``, or no working compiler: then a warning naming ``what`` says
    so)."""
    if os.environ.get("SLOSH_COSIM_KERNELS", "").lower() == "numpy":
        return None
    digest = hashlib.sha256(source.read_bytes() + (b"" if opt == "-O2" else opt.encode())).hexdigest()[:16]
    target = cache_root() / "kernels" / digest / f"lib{name}.so"
    try:
        if not target.exists():
            _build(source, target, what, opt)
        return ctypes.CDLL(str(target))
    except OSError as exc:
        warnings.warn(f"{what}: C code unavailable, using NumPy (slower): {exc}", stacklevel=3)
        return None


@lru_cache(maxsize=1)
def library() -> ctypes.CDLL | None:
    """The loaded kernel library, or None when the NumPy kernels must be used."""
    lib = compiled(C_SOURCE, "pendulum", "pendulum kernels")
    if lib is None:
        return None
    for m in MODELS:
        step = getattr(lib, f"{m}_step")
        step.argtypes = [_long, _dp, _long, _dp, _dp, _dp, _long, ctypes.c_double, _long, _dp, _long]
        step.restype = None
        ev = getattr(lib, f"{m}_eval")
        ev.argtypes = [_long, _dp, _long, _dp, _dp, _long, _dp, _dp]
        ev.restype = None
        en = getattr(lib, f"{m}_energy_n")
        en.argtypes = [_long, _dp, _long, _dp, ctypes.c_double, _dp]
        en.restype = None
    return lib
