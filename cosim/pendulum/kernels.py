"""One interface over the C and NumPy implementations of a model's generated kernels.

Array layout (C order, float64): parameters ``p`` (n, P) or (P,) shared; states ``x`` (n, 2k);
inputs ``u`` (n, 5) or (5,) shared; loads (n, 3). See :mod:`cosim.pendulum.codegen`.
"""

from __future__ import annotations

import ctypes

import numpy as np

from cosim.common.state import State, Stateful
from cosim.pendulum import _kernels_py as py
from cosim.pendulum.native import library

_dp = ctypes.POINTER(ctypes.c_double)

N_DOF: dict[str, int] = {"sp": 1, "tp": 1, "dmtp": 2, "tpsp": 2, "lsp": 1}
"""Swing angles of each generated kernel (the run path must not import sympy to learn it;
tested equal to :func:`cosim.pendulum.derive.model_specs`)."""


def kernel_params(name: str) -> tuple[str, ...]:
    """Parameter names of kernel ``name`` in kernel order, as generated (``g_mps2`` last)."""
    return tuple(getattr(py, f"{name.upper()}_PARAMS"))


def _ptr(a: np.ndarray) -> ctypes._Pointer:
    return a.ctypes.data_as(_dp)


def _f64(a: object) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


class Kernels:
    """The kernels of one generated model (``sp``, ``tp``, ``dmtp``, ``tpsp``, ``lsp``).

    Attributes:
        name: kernel name.
        n_params: length of the parameter vector.
        state_size: 2 x number of swing angles.
        native: True when the compiled C library is used.
    """

    def __init__(self, name: str, n_params: int, n_dof: int, prefer_native: bool = True) -> None:
        self.name = name
        self.n_params = n_params
        self.n_dof = n_dof
        self.state_size = 2 * n_dof
        lib = library() if prefer_native else None
        self.native = lib is not None
        self._lib = lib
        if lib is not None:
            self._c_step = getattr(lib, f"{name}_step")
            self._c_eval = getattr(lib, f"{name}_eval")
            self._c_energy = getattr(lib, f"{name}_energy_n")
        self._py_accel = getattr(py, f"{name}_accel")
        self._py_loads = getattr(py, f"{name}_loads")
        self._py_energy = getattr(py, f"{name}_energy")

    # --- NumPy reference -----------------------------------------------------------------
    def _deriv_py(self, p: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        k = self.n_dof
        return np.concatenate([x[..., k:], self._py_accel(p, x, u)], axis=-1)

    def _step_py(self, p: np.ndarray, x: np.ndarray, u0: np.ndarray, u1: np.ndarray,
                 dt: float, nsub: int) -> np.ndarray:
        h = dt / nsub
        for s in range(nsub):
            ua = u0 + (s / nsub) * (u1 - u0)
            um = u0 + ((s + 0.5) / nsub) * (u1 - u0)
            ub = u1 if s + 1 == nsub else u0 + ((s + 1) / nsub) * (u1 - u0)
            k1 = self._deriv_py(p, x, ua)
            k2 = self._deriv_py(p, x + 0.5 * h * k1, um)
            k3 = self._deriv_py(p, x + 0.5 * h * k2, um)
            k4 = self._deriv_py(p, x + h * k3, ub)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    # --- public, batched -----------------------------------------------------------------
    def step(self, p: np.ndarray, x: np.ndarray, u0: np.ndarray, u1: np.ndarray, dt: float,
             nsub: int = 1, want_loads: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Advance states ``x`` (n, S) or (S,) by ``dt`` [s] with ``nsub`` RK4 sub-steps.

        Inputs go linearly from ``u0`` to ``u1`` over the step. Returns the new states and,
        if ``want_loads``, the loads (Fy, Fz, Mx) at the end of the step (evaluated with u1).
        """
        if nsub < 1:
            raise ValueError(f"nsub: got {nsub}; allowed: an integer >= 1")
        single = np.ndim(x) == 1
        X = _f64(np.atleast_2d(x)).copy()
        n = X.shape[0]
        P = _f64(p)
        U0 = _f64(u0)
        U1 = _f64(u1)
        if self.native:
            loads = np.empty((n, 3)) if want_loads else None
            self._c_step(n, _ptr(P), 0 if P.ndim == 1 else self.n_params, _ptr(X), _ptr(U0), _ptr(U1),
                         0 if U0.ndim == 1 else 5, float(dt), int(nsub),
                         _ptr(loads) if loads is not None else None, 3)
        else:
            X = self._step_py(P, X, U0, U1, dt, nsub)
            loads = self.loads(P, X, U1) if want_loads else None
        if single:
            return X[0], (loads[0] if loads is not None else None)
        return X, loads

    def accel_loads(self, p: np.ndarray, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Swing accelerations (n, k) and loads (n, 3) at states ``x`` with inputs ``u``."""
        single = np.ndim(x) == 1
        X = _f64(np.atleast_2d(x))
        P, U = _f64(p), _f64(u)
        n = X.shape[0]
        if self.native:
            qdd = np.empty((n, self.n_dof))
            loads = np.empty((n, 3))
            self._c_eval(n, _ptr(P), 0 if P.ndim == 1 else self.n_params, _ptr(X), _ptr(U),
                         0 if U.ndim == 1 else 5, _ptr(qdd), _ptr(loads))
        else:
            qdd = self._py_accel(P, X, U)
            loads = self._py_loads(P, X, qdd, U)
        return (qdd[0], loads[0]) if single else (qdd, loads)

    def loads(self, p: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Loads (Fy, Fz, Mx) of the liquid on the tank at states ``x``."""
        return self.accel_loads(p, x, u)[1]

    def energy(self, p: np.ndarray, x: np.ndarray, phi: float = 0.0) -> np.ndarray:
        """Energy [J] of the swinging masses with the tank held still at roll ``phi``."""
        single = np.ndim(x) == 1
        X = _f64(np.atleast_2d(x))
        P = _f64(p)
        if self.native:
            out = np.empty(X.shape[0])
            self._c_energy(X.shape[0], _ptr(P), 0 if P.ndim == 1 else self.n_params, _ptr(X),
                           float(phi), _ptr(out))
        else:
            out = np.broadcast_to(self._py_energy(P, X, phi), (X.shape[0],)).copy()
        return out[0] if single else out


class _Memory:
    """The memory damping of the instances whose gains are on (:mod:`cosim.pendulum.params`):
    the indices of the linear dampings in the parameter vector, their values without memory,
    and the gains, onsets and time constants."""

    def __init__(self, kernels: Kernels, p: np.ndarray) -> None:
        names = kernel_params(kernels.name)
        n = kernels.n_dof
        ix = {name: i for i, name in enumerate(names)}
        self.damping_index = [ix[f"c{i}_1ps"] for i in range(1, n + 1)]
        self.base = p[:, self.damping_index].copy()
        self.gain = p[:, [ix[f"km{i}_s"] for i in range(1, n + 1)]].copy()
        self.onset = p[:, [ix["wm_radps"]]].copy()
        self.time = p[:, [ix["tm_s"]]].copy()

    @staticmethod
    def gains_on(kernels: Kernels, p: np.ndarray) -> bool:
        names = kernel_params(kernels.name)
        return bool(np.any(p[..., [names.index(f"km{i}_s") for i in range(1, kernels.n_dof + 1)]] != 0.0))


class Stepper(Stateful):
    """Fast repeated stepping of n instances with buffers owned by the stepper.

    The hot path for the co-simulation, the UKF sigma points and the genetic algorithm:
    pointers are prepared once, each :meth:`step` copies the inputs and makes one C call.

    A model with memory damping (any gain ``km<i>_s`` on) keeps each instance's breaking
    intensities ``e`` here: after each step, ``e += (max(0, |q'| - wm)^2 - e) (1 - exp(-dt / tm))``
    (exact for the end-of-step rates held over the step) and each linear damping becomes
    ``c + km e`` for the next step. Without memory the stepping is what it was.

    Attributes:
        x: states (n, S), updated in place.
        loads: loads (n, 3) at the end of the last step.
        intensity: breaking intensities (n, n_dof) [rad^2/s^2] of the memory damping (zeros
            without it).
    """

    STATE = ("x", "intensity")
    BUFFERS = ("x", "intensity")

    def __init__(self, kernels: Kernels, p: np.ndarray, x0: np.ndarray, shared_inputs: bool = True) -> None:
        self.kernels = kernels
        self.p = _f64(p).copy()
        x0 = _f64(np.atleast_2d(x0))
        self.n = x0.shape[0]
        self.x = x0.copy()
        self.intensity = np.zeros((self.n, kernels.n_dof))
        self._memory: _Memory | None = None
        if _Memory.gains_on(kernels, self.p):
            if self.p.ndim == 1:  # each instance's dampings follow its own swing
                self.p = np.repeat(self.p[None, :], self.n, axis=0)
            self._memory = _Memory(kernels, self.p)
        self.loads = np.zeros((self.n, 3))
        shape = (5,) if shared_inputs else (self.n, 5)
        self._u0 = np.zeros(shape)
        self._u1 = np.zeros(shape)
        self._ps = 0 if self.p.ndim == 1 else kernels.n_params
        self._us = 0 if shared_inputs else 5
        if kernels.native:
            self._args = (self.n, _ptr(self.p), self._ps, _ptr(self.x), _ptr(self._u0), _ptr(self._u1),
                          self._us)
            self._lp = _ptr(self.loads)

    def step(self, u0: np.ndarray, u1: np.ndarray | None, dt: float, nsub: int = 1,
             with_loads: bool = True) -> np.ndarray:
        """Advance all instances by ``dt`` [s]; returns the end-of-step loads (n, 3).

        With ``with_loads=False`` only the states advance (about 30 % cheaper for the DMTP)
        and :attr:`loads` keeps its previous values.
        """
        self._u0[...] = u0
        self._u1[...] = u0 if u1 is None else u1
        k = self.kernels
        if k.native:
            k._c_step(*self._args, dt, nsub, self._lp if with_loads else None, 3)
        else:
            self.x[...] = k._step_py(self.p, self.x, self._u0, self._u1, dt, nsub)
            if with_loads:
                self.loads[...] = k.loads(self.p, self.x, self._u1)
        if self._memory is not None:
            m = self._memory
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged instance's loss says so
                drive = np.maximum(np.abs(self.x[:, k.n_dof:]) - m.onset, 0.0) ** 2
                self.intensity += (drive - self.intensity) * -np.expm1(-dt / m.time)
            self._apply_memory()
        return self.loads

    @property
    def has_memory(self) -> bool:
        """Whether the instances' dampings follow their breaking intensities (memory damping on):
        then only :meth:`step` steps them right (a compiled caller of the kernel would skip the
        intensities' update)."""
        return self._memory is not None

    def reset(self, x0: np.ndarray) -> None:
        """States to ``x0`` ((S,) for every instance, or (n, S)), breaking intensities to zero."""
        self.set_state({"x": np.broadcast_to(x0, self.x.shape)})

    def _apply_memory(self) -> None:
        m = self._memory
        if m is not None:
            self.p[:, m.damping_index] = m.base + m.gain * self.intensity

    def set_state(self, s: State) -> None:
        if "intensity" not in s:  # saved before memory damping existed: its intensities were zero
            s = {**s, "intensity": np.zeros_like(self.intensity)}
        super().set_state(s)
        self._apply_memory()
