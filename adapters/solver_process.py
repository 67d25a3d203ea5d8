"""Solver processes that the adapters start never outlive the run that started them.

A run killed with SIGKILL runs no clean-up code, so its solver (interFoam, a served
backend, a user's command) would go on running, and holding the case, forever. Linux's
parent-death signal ends it: the kernel sends the child SIGKILL when the thread that started
it ends. Elsewhere :func:`die_with_parent` does nothing (the adapters still stop their solver
on every ordinary exit).
"""

from __future__ import annotations

import ctypes
import signal
import sys

_PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith("linux") else None  # loaded before any fork


def die_with_parent() -> None:
    """``preexec_fn`` for ``subprocess.Popen``: the child gets SIGKILL when its parent dies.

    Popen calls it after switching to ``user=`` / ``group=`` (a change of user afterwards
    would clear the setting), just before the exec.
    """
    if _libc is not None:
        _libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
