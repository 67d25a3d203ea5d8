"""Small fmpy-based harness for the vehicle-FMU tests: one instance, named variables, runs.

Call order: `Truck(path, params)` (instantiate, set parameters, initialise) -> `set(...)` /
`step(h)` / `get(...)` -> `close()`. Inputs are held constant over each doStep.
"""
from __future__ import annotations

import ctypes
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy


@lru_cache(maxsize=None)
def _unpacked(path: str) -> tuple[str, object]:
    return extract(path), read_model_description(path)


def model_info(path: Path) -> object:
    """fmpy ModelDescription of the FMU at `path` (cached)."""
    return _unpacked(str(path))[1]


def start_values(path: Path) -> dict[str, float]:
    """name -> start value of every parameter and input."""
    md = model_info(path)
    out: dict[str, float] = {}
    for v in md.modelVariables:  # type: ignore[attr-defined]
        if v.start is not None:
            out[v.name] = float(v.start) if v.type == "Real" else v.start
    return out


class Truck:
    """One FMU instance driven through fmpy's low-level API."""

    def __init__(self, path: Path, params: dict[str, float | bool] | None = None, name: str = "truck",
                 messages: list[str] | None = None, initialize: bool = True) -> None:
        unzipdir, md = _unpacked(str(path))
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}  # type: ignore[attr-defined]
        self.messages = messages if messages is not None else []
        self._callbacks = self._make_callbacks()
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,  # type: ignore[attr-defined]
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)  # type: ignore[attr-defined]
        self.fmu.instantiate(callbacks=self._callbacks)
        self.time = 0.0
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if params:
            self.set(**params)
        if initialize:
            self.fmu.exitInitializationMode()

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        messages = self.messages

        def log(env, instance, status, category, message, *args):  # noqa: ANN001
            messages.append(message.decode(errors="replace") if message else "")

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))  # formats the variadic C message before it reaches Python
        return cb

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def set(self, **values: float | bool | int) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, *names: str) -> list[float]:
        out: list[float] = []
        for name in names:
            v = self.vars[name]
            if v.type == "Real":
                out += self.fmu.getReal([v.valueReference])
            elif v.type == "Integer":
                out += self.fmu.getInteger([v.valueReference])
            else:
                out += [float(x) for x in self.fmu.getBoolean([v.valueReference])]
        return out

    def step(self, h: float, k: int) -> None:
        """doStep from t_k = k*h (time kept as an integer step count, never accumulated)."""
        self.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        self.time = (k + 1) * h

    def run(self, t_end: float, h: float, outputs: Iterable[str],
            inputs: Callable[[float], dict[str, float]] | None = None, k0: int = 0) -> dict[str, np.ndarray]:
        """Step to t_end with communication step h, inputs(t) applied before each step from t.

        Returns arrays of the outputs after each step, plus "time".
        """
        names = list(outputs)
        reals = [n for n in names if self.vars[n].type == "Real"]
        others = [n for n in names if self.vars[n].type != "Real"]
        refs = [self.vr(n) for n in reals]
        n = int(round(t_end / h))
        rows = np.empty((n, len(names)))
        for i in range(n):
            k = k0 + i
            if inputs is not None:
                self.set(**inputs(k * h))
            self.step(h, k)
            rows[i, : len(reals)] = self.fmu.getReal(refs)
            if others:
                rows[i, len(reals):] = self.get(*others)
        names = reals + others
        res = {name: rows[:, j] for j, name in enumerate(names)}
        res["time"] = (np.arange(n) + k0 + 1) * h
        return res

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:  # an instance in the error state may refuse terminate; freeing is what matters
            pass
        self.fmu.freeInstance()

    def __enter__(self) -> "Truck":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def lane_change(t: float, amplitude_rad: float = 0.6, t0: float = 1.0, period: float = 3.0) -> float:
    """Steering-wheel angle [rad] of a smooth one-period sine lane change starting at t0."""
    if t < t0 or t > t0 + period:
        return 0.0
    return amplitude_rad * float(np.sin(2.0 * np.pi * (t - t0) / period))
