"""Coordinator cost, side by side in one run (not a test).

    python benchmarks/bench_coordinator.py

CDLC 25 s (10 ms macro step) with: the DMTP backend; the same loop with the fluid stepped as a
no-op (the coordinator floor); and a bare fmpy loop over the FMU (set 6 inputs, doStep, get
all Real outputs). Prints real-time factors (simulated / wall time of the stepping loop,
setup excluded) and ratios. Targets: DMTP >= 25x real time; floor within 2x of bare fmpy;
the 100 Hz sensing chain adds < 50 % to the DMTP loop. Also: the four observers of the
shipped scenario at 100 Hz.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from cosim import adapters
from cosim.adapters.registry import register
from cosim.adapters.surrogate import SurrogateOptions
from cosim.config.scenario import load_scenario
from cosim.contract import FluidInit, FluidReply
from cosim.run.coordinator import Coordinator
from cosim.sensing.config import SensingConfig
from cosim.vehicle.stage import builtin_fmu_path

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "cdlc_70kmh.yaml"


class NoopFluid:
    """Constant loads at rest: what the coordinator costs without any fluid work."""

    name = "noop"
    capabilities = frozenset({"checkpoint"})
    state_names: tuple[str, ...] = ()

    def __init__(self, options=None, base_dir=None) -> None:  # type: ignore[no-untyped-def]
        self.reply: FluidReply | None = None

    def start(self, init: FluidInit) -> FluidReply:
        m = init.tank.liquid_mass_kg(init.fill)
        loads = np.array([0.0, -m * init.tank.g_mps2, 0.0])
        self.reply = FluidReply(loads, loads, 0.0, np.zeros(0))
        return self.reply

    def step(self, k, t_s, dt_s, u0, u1) -> FluidReply:  # type: ignore[no-untyped-def]
        assert self.reply is not None
        return self.reply

    def checkpoint(self) -> dict[str, np.ndarray]:
        return {}

    def restore(self, token: dict[str, np.ndarray]) -> None:
        pass

    def close(self) -> None:
        pass


def loop_time(backend: str, repeats: int = 3, sensing: SensingConfig | None = None, observers: bool = False) -> float:
    base = load_scenario(SCENARIO)
    sc = base.model_copy(update={"fluid": base.fluid.model_construct(backend=backend), "sensing": sensing,
                                 "observer": base.observer if observers else None})
    best = float("inf")
    for _ in range(repeats):
        c = Coordinator(sc, SCENARIO.parent)
        c.setup()
        t0 = time.perf_counter()
        c.run()
        best = min(best, time.perf_counter() - t0)
        c.close()
    return best


def bare_fmpy(n_steps: int, h: float, repeats: int = 3) -> float:
    """The same FMU over ``n_steps`` through fmpy's own API (set 6 inputs, doStep, get all
    Real outputs): what a plain fmpy script costs (best of ``repeats``) [s]."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = builtin_fmu_path()
    md = read_model_description(str(path))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vrs[n] for n in ("steering_wheel_angle_rad", "target_speed_mps", "liquid_Fx_N", "liquid_Fy_N",
                            "liquid_Fz_N", "liquid_Mx_Nm")]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    best = float("inf")
    for _ in range(repeats):
        unzip = extract(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="bare")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vrs["initial_speed_mps"]], [70 / 3.6])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t0 = time.perf_counter()
        for k in range(n_steps):
            fmu.setReal(ins, [0.0, 70 / 3.6, 0.0, 0.0, 0.0, 0.0])
            fmu.doStep(k * h, h)
            fmu.getReal(outs)
        best = min(best, time.perf_counter() - t0)
        fmu.terminate()
        fmu.freeInstance()
    return best


def main() -> None:
    if "bench-noop" not in adapters.available():
        register("bench-noop", "no-op fluid (benchmark)", SurrogateOptions)(NoopFluid)
    sc = load_scenario(SCENARIO)
    sim = sc.stop_time_s
    t_dmtp = loop_time("dmtp")
    t_floor = loop_time("bench-noop")
    t_bare = bare_fmpy(sc.n_steps, sc.coupling.macro_step_s)
    t_geo = loop_time("dmtp", sensing=SensingConfig(rate_Hz=100.0, use_images=False))
    t_img = loop_time("dmtp", repeats=1, sensing=SensingConfig(rate_Hz=100.0, use_images=True))
    t_obs = loop_time("dmtp", repeats=1, sensing=SensingConfig(rate_Hz=100.0, use_images=False), observers=True)
    print(f"CDLC {sim:.0f} s simulated, macro step {sc.coupling.macro_step_s * 1e3:.0f} ms ({sc.n_steps} steps)")
    print(f"{'loop':52s} {'wall [s]':>9s} {'real-time factor':>17s}")
    for name, t in (("coordinator + DMTP", t_dmtp), ("coordinator + no-op fluid (floor)", t_floor),
                    ("bare fmpy loop over the FMU", t_bare),
                    ("DMTP + sensing 100 Hz, geometric board", t_geo),
                    ("DMTP + sensing 100 Hz, rendered images", t_img),
                    ("DMTP + sensing + 4 observers at 100 Hz", t_obs)):
        print(f"{name:52s} {t:9.3f} {sim / t:16.1f}x")
    print(f"\nDMTP / floor: {t_dmtp / t_floor:.2f}   floor / bare fmpy: {t_floor / t_bare:.2f}")
    print(f"sensing adds (geometric): {100 * (t_geo / t_dmtp - 1):.0f} %   "
          f"(images): {100 * (t_img / t_dmtp - 1):.0f} %")


if __name__ == "__main__":
    main()
