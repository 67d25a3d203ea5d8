"""Benchmark of the vehicle FMU against the FMI-call floor (not a test).

    python benchmarks/bench_fmu.py [--sim-time 20]

Prints, side by side: wall time per simulated second when fmpy steps TractorSemitrailer.fmu
and Noop.fmu (same glue, no physics) at a 1 ms and a 10 ms communication step, each step doing
what the coordinator does (setReal of 5 inputs, doStep, getReal of 10 outputs); and the RK4
cost per internal step measured inside C (thread CPU time accumulated in `rk4_cpu_time_s`).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

try:
    from cosim.fmu.build import ensure_fmu
except ModuleNotFoundError:  # run from a checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from cosim.fmu.build import ensure_fmu

INPUTS = {
    "TractorSemitrailer": ["steering_wheel_angle_rad", "target_speed_mps", "liquid_Fy_N", "liquid_Fz_N",
                           "liquid_Mx_Nm"],
    "Noop": ["u"] * 5,
}
OUTPUTS = {
    "TractorSemitrailer": ["tank_ay_mps2", "tank_az_mps2", "tank_specific_force_y_mps2", "tank_specific_force_z_mps2",
                           "trailer_roll_rad", "trailer_roll_rate_radps", "trailer_roll_acc_radps2",
                           "front_axle_x_m", "front_axle_y_m", "tractor_yaw_rad"],
    "Noop": ["y"] * 10,
}


def run(path: Path, model: str, sim_time: float, h: float) -> dict[str, float]:
    """Step `model` for sim_time seconds at communication step h; returns timing figures."""
    md = read_model_description(str(path))
    unzipdir = extract(str(path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=model, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    in_refs = [refs[n] for n in INPUTS[model]]
    out_refs = [refs[n] for n in OUTPUTS[model]]
    n = int(round(sim_time / h))
    values = [0.0, 20.0, 0.0, 0.0, 0.0] if model == "TractorSemitrailer" else [0.0] * 5
    t0 = time.perf_counter()
    for k in range(n):
        if model == "TractorSemitrailer":
            values[0] = 0.5 if (k * h) % 8.0 < 4.0 else -0.5
        fmu.setReal(in_refs, values)
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        fmu.getReal(out_refs)
    wall = time.perf_counter() - t0
    cpu = fmu.getReal([refs["rk4_cpu_time_s"]])[0]
    steps = fmu.getInteger([refs["rk4_steps"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    return {"wall_per_sim_s": wall / sim_time, "us_per_call": 1e6 * wall / n,
            "rk4_us": 1e6 * cpu / steps if steps else 0.0, "rk4_steps": steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=20.0, help="simulated seconds per run")
    args = parser.parse_args()
    paths = {m: ensure_fmu(m) for m in ("TractorSemitrailer", "Noop")}
    print(f"simulated time per run: {args.sim_time:g} s; per step: setReal(5) + doStep + getReal(10)")
    print(f"{'communication step':>20} | {'TractorSemitrailer':>26} | {'Noop (FMI-call floor)':>26} | "
          f"{'RK4 inside C':>14}")
    print(f"{'':>20} | {'wall s/sim s  (us/step)':>26} | {'wall s/sim s  (us/step)':>26} | {'us/RK4 step':>14}")
    for h in (1e-3, 1e-2):
        truck = run(paths["TractorSemitrailer"], "TractorSemitrailer", args.sim_time, h)
        noop = run(paths["Noop"], "Noop", args.sim_time, h)
        print(f"{h * 1e3:>17g} ms | {truck['wall_per_sim_s']:>12.4f}  ({truck['us_per_call']:>8.2f}) |"
              f" {noop['wall_per_sim_s']:>12.4f}  ({noop['us_per_call']:>8.2f}) | {truck['rk4_us']:>14.3f}")
    print(f"RK4 sub-steps per simulated second at internal_step_s = 1 ms: {truck['rk4_steps'] / args.sim_time:.0f}")


if __name__ == "__main__":
    main()
