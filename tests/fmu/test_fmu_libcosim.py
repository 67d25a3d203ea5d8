"""Cross-check: the same trajectories from fmpy and from OSP libcosim (PyPI libcosimpy)."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pytest
from fmu_harness import Truck, lane_change

libcosim = pytest.importorskip("libcosimpy.CosimExecution")
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

STEP_S = 0.01
STEP_NS = 10_000_000
OUTS = ["front_axle_x_m", "front_axle_y_m", "trailer_x_m", "trailer_y_m", "tractor_yaw_rad", "trailer_yaw_rad",
        "articulation_rad", "tractor_roll_rad", "trailer_roll_rad", "trailer_roll_acc_radps2", "tank_ay_mps2",
        "tank_specific_force_z_mps2", "Fz_axle6_right_N", "LTR_trailer"]
PARAMS = dict(payload_mass_kg=19000.0, payload_cg_z_rel_tank_m=-0.38, payload_roll_inertia_kgm2=8000.0)


def run_libcosim(path: Path, t_end: float, steer: Callable[[float], float]) -> dict[str, np.ndarray]:
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=STEP_NS)
    index = ex.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name="truck"))
    refs = {}
    for v in ex.slave_variables(index):
        name = v.name.decode() if isinstance(v.name, bytes) else v.name
        refs[name] = v.reference
    for name, value in PARAMS.items():
        assert ex.real_initial_value(index, refs[name], value)
    observer = CosimObserver.create_last_value()
    manipulator = CosimManipulator.create_override()
    assert ex.add_observer(observer)
    assert ex.add_manipulator(manipulator)
    n = int(round(t_end / STEP_S))
    rows = np.empty((n, len(OUTS)))
    out_refs = [refs[o] for o in OUTS]
    for k in range(n):
        assert manipulator.slave_real_values(index, [refs["steering_wheel_angle_rad"]], [steer(k * STEP_S)])
        assert ex.step()
        rows[k] = observer.last_real_values(index, out_refs)
    return {name: rows[:, j] for j, name in enumerate(OUTS)}


@pytest.mark.parametrize("manoeuvre", ["steady_turn", "lane_change"])
def test_libcosim_reproduces_fmpy_trajectory(truck_fmu: Path, manoeuvre: str) -> None:
    steer = (lambda t: 0.8 if t >= 0.5 else 0.0) if manoeuvre == "steady_turn" else (lambda t: lane_change(t, 1.5))
    with Truck(truck_fmu, PARAMS) as t:
        ref = t.run(8.0, STEP_S, OUTS, lambda s: {"steering_wheel_angle_rad": steer(s)})
    got = run_libcosim(truck_fmu, 8.0, steer)
    assert np.max(np.abs(ref["trailer_roll_rad"])) > 0.005
    for name in OUTS:
        scale = 1.0 + np.max(np.abs(ref[name]))
        np.testing.assert_allclose(got[name], ref[name], rtol=0, atol=1e-9 * scale, err_msg=name)
