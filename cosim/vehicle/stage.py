"""The vehicle component: one FMI 2.0 co-simulation FMU driven through fmpy.

The only module that knows value references and fmpy; everything else talks in variable
names, or in roles (:mod:`cosim.vehicle.variable_map`: the coordinator's names and SI units, bound to
any FMU's variables with their unit factors and signs). Call order (enforced):
``VehicleFMU(path, roles)`` -> ``setup(parameters, start_time)`` -> ``set_inputs`` / ``step`` /
``outputs`` * -> ``close()``; ``get_state`` / ``set_state`` for rollback at any time after setup.
"""

from __future__ import annotations

import ctypes
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.common.errors import SloshCosimError
from cosim.vehicle.variable_map import ROLE, Binding, RoleMap, output_roles, recorded_name

_FMI2_WARNING = 1
"""fmi2Warning: statuses above it (discard, error, fatal, pending) are failures."""


class VehicleError(SloshCosimError):
    """The FMU refused a call or reported an error; the message says which and when."""


@dataclass(frozen=True)
class FmuVariable:
    name: str
    vr: int
    type: str
    causality: str
    unit: str
    start: float | int | bool | None
    description: str


def builtin_fmu_path() -> Path:
    """The project's TractorSemitrailer.fmu, built on first use (and then cached)."""
    from cosim.fmu.build import ensure_fmu

    return ensure_fmu("TractorSemitrailer")


_CALLBACKS: dict[str, object] = {}


def _callbacks():
    """The FMI callbacks of every VehicleFMU of the process, alive as long as the process.

    fmpy's native logger proxy keeps one process-wide pointer to the Python logger of the last
    callback struct given to it; ``fmpy.simulate_fmu`` gives its own and frees it when it
    returns, so an FMU that later logged through fmpy's default struct called freed memory
    (a crash at the FMU's first error message, seen after the FMU tests in one process). So
    the proxy is pointed at this module's logger before each instantiation (the struct's
    logger field is reset first: the proxy replaces it by itself)."""
    import ctypes

    from fmpy import fmi2
    from fmpy.logging import addLoggerProxy

    if not _CALLBACKS:
        _CALLBACKS["logger"] = fmi2.fmi2CallbackLoggerTYPE(fmi2.printLogMessage)
        cb = fmi2.fmi2CallbackFunctions()
        cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        _CALLBACKS["struct"] = cb
    cb = _CALLBACKS["struct"]
    cb.logger = _CALLBACKS["logger"]
    addLoggerProxy(ctypes.byref(cb))
    return cb


class VehicleFMU:
    """A co-simulation FMU instance with name-based access.

    Args:
        path: the .fmu file.
        instance_name: FMI instance name (two instances must have different names in logs).
        roles: how the coordinator's roles are bound to this FMU's variables (None: no roles;
            every name is the FMU's own). May be set after construction, from
            ``model_description``, before :meth:`setup`.
    """

    def __init__(self, path: Path, instance_name: str = "vehicle", roles: RoleMap | None = None) -> None:
        self.roles = roles or RoleMap({})
        self.path = Path(path)
        if not self.path.is_file():
            raise VehicleError(f"vehicle.fmu: {self.path} does not exist")
        self.model_description = read_model_description(str(self.path))
        md = self.model_description
        if md.coSimulation is None:
            raise VehicleError(f"vehicle.fmu: {self.path} has no co-simulation interface")
        self.variables: dict[str, FmuVariable] = {}
        for v in md.modelVariables:
            self.variables[v.name] = FmuVariable(v.name, v.valueReference, v.type, v.causality,
                                                 v.unit or "", v.start, v.description or "")
        self._unzip = extract(str(self.path))
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzip,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self._phase = "created"
        self._get_slots: dict[str, tuple] = {}
        self._output_names: list[str] = []
        self._output_vrs: list[int] = []
        self._input_vrs: list[int] = []

    # --- helpers ---------------------------------------------------------------------------
    def _var(self, name: str, where: str) -> FmuVariable:
        try:
            return self.variables[name]
        except KeyError:
            raise VehicleError(f"{where}: the FMU has no variable {name!r} "
                               f"(see `slosh-cosim list` or fmu/README.md)") from None

    def _require(self, *phases: str) -> None:
        if self._phase not in phases:
            raise VehicleError(f"vehicle: call order violated (in phase {self._phase!r}, needs {phases})")

    def _call(self, what: str, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # fmpy raises plain Exception on fmi2Error/fmi2Fatal
            raise VehicleError(f"vehicle: {what} failed: {exc}") from exc

    # --- lifecycle -------------------------------------------------------------------------
    def setup(self, parameters: dict[str, float | int | bool], start_time_s: float = 0.0,
              role_parameters: dict[str, float] | None = None) -> None:
        """Instantiate, set parameters and initialise the FMU: ``role_parameters`` (roles, SI;
        the ones this FMU does not bind are skipped), then ``parameters`` (the FMU's names and
        units, so a user's override wins)."""
        self._require("created")
        self._call("instantiate", self._fmu.instantiate, False, _callbacks())
        self._phase = "instantiated"
        self._call("setupExperiment", self._fmu.setupExperiment, None, start_time_s)
        for role, value in (role_parameters or {}).items():
            b = self.roles.bound.get(role)
            if b is not None and b.fmu_name is not None:
                self._set(self._var(b.fmu_name, f"vehicle role {role}"), float(value) / b.factor,
                          f"{b.fmu_name} (role {role})")
        for name, value in parameters.items():
            v = self._var(name, f"vehicle.parameters.{name}")
            if v.causality not in ("parameter", "input"):
                raise VehicleError(f"vehicle.parameters.{name}: is a {v.causality}, not a parameter")
            self._set(v, value, f"vehicle.parameters.{name}")
        self._call("enterInitializationMode", self._fmu.enterInitializationMode)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)
        self._phase = "running"

    def _set(self, v: FmuVariable, value: float | int | bool, where: str) -> None:
        if v.type == "Real":
            self._call(f"setting {where}", self._fmu.setReal, [v.vr], [float(value)])
        elif v.type == "Integer":
            self._call(f"setting {where}", self._fmu.setInteger, [v.vr], [int(value)])
        elif v.type == "Boolean":
            self._call(f"setting {where}", self._fmu.setBoolean, [v.vr], [bool(value)])
        else:
            raise VehicleError(f"{where}: unsupported type {v.type}")

    def _binding(self, name: str) -> Binding:
        """The role ``name``'s binding, or the FMU's own variable ``name`` unconverted."""
        return self.roles.bound.get(name) or Binding(name, name)

    def recorded_outputs(self) -> list[tuple[str, str, str]]:
        """(recorded name, FMU name, unit) of every Real output: a role's name and SI unit when
        a role binds it, else the FMU's own (prefixed ``fmu_`` if that is some role's name)."""
        by_fmu = output_roles(self.roles)
        out = []
        for v in self.variables.values():
            if v.causality != "output" or v.type != "Real" or v.name.startswith("rk4_"):
                continue
            name = recorded_name(v.name, by_fmu)
            converted = v.name in by_fmu and self.roles.bound[by_fmu[v.name]].factor != 1.0
            out.append((name, v.name, ROLE[name].unit if converted else v.unit))
        return out

    def select(self, inputs: list[str], outputs: list[str]) -> None:
        """Fix the Real inputs written by :meth:`set_inputs` (roles or FMU names, in the
        coordinator's units) and outputs read by :meth:`outputs` (FMU names; the values of
        role-bound ones converted to SI)."""
        ins = [self._binding(n) for n in inputs]
        self._input_vrs = [self._var(b.fmu_name or b.role, "vehicle input").vr for b in ins]
        self._in_factor = np.array([b.factor for b in ins])
        for n in outputs:
            if self._var(n, "vehicle output").type != "Real":
                raise VehicleError(f"vehicle output {n!r}: only Real outputs are read per step")
        roles = output_roles(self.roles)
        self._out_factor = np.array([self.roles.bound[roles[n]].factor if n in roles else 1.0 for n in outputs])
        self._unit_factors = bool(np.any(self._in_factor != 1.0) or np.any(self._out_factor != 1.0))
        self._output_names = list(outputs)
        self._output_vrs = [self.variables[n].vr for n in outputs]
        # the per-step calls go straight to the FMU's C functions with buffers made here
        # (fmpy's wrappers build new ctypes arrays on every call: most of a step's cost)
        self._vr_in = (ctypes.c_uint * len(self._input_vrs))(*self._input_vrs)
        self._vr_out = (ctypes.c_uint * len(self._output_vrs))(*self._output_vrs)
        self._in = np.zeros(len(self._input_vrs))
        self._out = np.zeros(len(self._output_vrs))
        self._in_p = self._in.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._out_p = self._out.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._raw = {k: self._fmu._functions[k] for k in ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")}

    def _status(self, status: int, what: str) -> None:
        if status > _FMI2_WARNING:  # discard, error, fatal, pending: what fmpy raises for
            raise VehicleError(f"vehicle: {what} failed: FMI status {status}")

    def set_inputs(self, values: np.ndarray | list[float]) -> None:
        self._require("running")
        self._in[...] = values
        if self._unit_factors:
            self._in /= self._in_factor
        self._status(self._raw["fmi2SetReal"](self._fmu.component, self._vr_in, len(self._in), self._in_p),
                     "setReal(inputs)")

    def step(self, t_s: float, dt_s: float) -> None:
        self._require("running")
        status = self._raw["fmi2DoStep"](self._fmu.component, t_s, dt_s, 1)
        if status > _FMI2_WARNING:
            self._status(status, f"doStep at t={t_s:.6f} s")

    def outputs(self) -> np.ndarray:
        """The selected Real outputs, in :meth:`select` order."""
        self._status(self._raw["fmi2GetReal"](self._fmu.component, self._vr_out, len(self._out), self._out_p),
                     "getReal(outputs)")
        return self._out * self._out_factor if self._unit_factors else self._out.copy()

    def get(self, name: str) -> float | int | bool:
        """One role's value (SI; a constant when the map gives one) or, for a name no role
        has, the FMU variable's (read per step by the recorder: a buffer per name)."""
        b = self.roles.bound.get(name)
        if b is not None:
            if b.value is not None:
                return b.value
            raw = self._get_raw(b.fmu_name or name)
            return raw * b.factor if b.factor != 1.0 and not isinstance(raw, bool) else raw
        return self._get_raw(name)

    def _get_raw(self, name: str) -> float | int | bool:
        slot = self._get_slots.get(name)
        if slot is None:
            v = self._var(name, "vehicle.get")
            getters: dict[str, tuple[Any, str]] = {"Real": (ctypes.c_double, "fmi2GetReal"),
                                                   "Integer": (ctypes.c_int, "fmi2GetInteger")}
            ctype, fn = getters.get(v.type, (ctypes.c_int, "fmi2GetBoolean"))
            slot = ((ctypes.c_uint * 1)(v.vr), (ctype * 1)(), self._fmu._functions[fn], v.type)
            self._get_slots[name] = slot
        vr, buf, fn, kind = slot
        self._status(fn(self._fmu.component, vr, 1, buf), f"get({name})")
        return float(buf[0]) if kind == "Real" else int(buf[0]) if kind == "Integer" else bool(buf[0])

    def get_state(self) -> object:
        self._require("running")
        return self._call("getFMUstate", self._fmu.getFMUstate)

    def set_state(self, state: object) -> None:
        self._require("running")
        self._call("setFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state: object) -> None:
        self._call("freeFMUstate", self._fmu.freeFMUstate, state)

    def serialize_state(self) -> bytes:
        """The current FMU state as bytes (for checkpoints on disk)."""
        state = self.get_state()
        try:
            return self._call("serializeFMUstate", self._fmu.serializeFMUstate, state)
        finally:
            self.free_state(state)

    def restore_serialized(self, data: bytes) -> None:
        """Set the FMU to a state written by :meth:`serialize_state`."""
        self._require("running")
        state = self._call("deSerializeFMUstate", self._fmu.deSerializeFMUstate, data)
        try:
            self.set_state(state)
        finally:
            self.free_state(state)

    def close(self) -> None:
        """Terminate and free the instance; safe to call in any phase, more than once."""
        try:
            if self._phase == "running":
                self._fmu.terminate()
            if self._phase in ("running", "instantiated"):
                self._fmu.freeInstance()
        except Exception as exc:  # closing must not hide the original error of a failed run
            print(f"vehicle: closing the FMU failed: {exc}", file=sys.stderr)
        finally:
            self._phase = "closed"
            shutil.rmtree(self._unzip, ignore_errors=True)
