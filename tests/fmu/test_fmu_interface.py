"""FMI behaviour: call order, errors and log messages, FMU state, instance isolation, steps."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_harness import Truck, lane_change

OUTS = ["front_axle_x_m", "front_axle_y_m", "tractor_yaw_rad", "trailer_yaw_rad", "articulation_rad",
        "trailer_roll_rad", "trailer_roll_acc_radps2", "tank_ay_mps2", "tank_specific_force_z_mps2",
        "Fz_axle4_left_N", "LTR_trailer", "Fy_axle1_N"]
PAYLOAD = dict(payload_mass_kg=19000.0, payload_cg_z_rel_tank_m=-0.38, payload_roll_inertia_kgm2=8000.0)


def steer(t: float) -> dict[str, float]:
    return {"steering_wheel_angle_rad": lane_change(t, 1.0)}


def test_negative_mass_is_an_error_with_a_message(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs, initialize=False) as t:
        with pytest.raises(FMICallException) as exc:
            t.set(tractor_sprung_mass_kg=-100.0)
        assert exc.value.status == 3
        assert any("tractor_sprung_mass_kg" in m and "rejected" in m for m in msgs)
        assert t.get("tractor_sprung_mass_kg") == [5600.0]  # a rejected call changes nothing


def test_nan_input_is_an_error_with_a_message(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs) as t:
        with pytest.raises(FMICallException):
            t.set(liquid_Mx_Nm=float("nan"))
        assert any("liquid_Mx_Nm" in m and "not finite" in m for m in msgs)
        t.step(0.01, 0)  # the instance stays usable: the bad value never got in
        assert np.isfinite(t.get("trailer_roll_rad")[0])


def test_inconsistent_parameters_fail_at_exit_initialization(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, dict(tractor_yaw_inertia_kgm2=1000.0), messages=msgs, initialize=False) as t:
        with pytest.raises(FMICallException):
            t.fmu.exitInitializationMode()
        assert any("tractor_yaw_inertia_kgm2" in m for m in msgs)


def test_parameters_are_fixed_after_initialization_and_outputs_read_only(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs) as t:
        with pytest.raises(FMICallException):
            t.set(payload_mass_kg=1000.0)
        with pytest.raises(FMICallException):
            t.set(trailer_roll_rad=0.1)
        assert any("fixed after initialization" in m for m in msgs)
        assert any("is an output" in m for m in msgs)


def test_do_step_before_initialization_is_refused(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs, initialize=False) as t:
        with pytest.raises(FMICallException):
            t.step(0.01, 0)
        assert any("fmi2DoStep" in m and "not allowed" in m for m in msgs)


def test_divergent_state_is_an_error(truck_fmu: Path) -> None:
    """A step far too large for RK4 (hitch roll mode ~50 rad/s) must end in fmi2Error, not NaN outputs."""
    msgs: list[str] = []
    with Truck(truck_fmu, dict(internal_step_s=0.5), messages=msgs) as t:
        with pytest.raises(FMICallException):
            for k in range(200):
                t.set(**steer(k * 0.5 + 1.5))
                t.step(0.5, k)
        assert any("non-finite" in m for m in msgs)


def test_fmu_state_restore_reproduces_trajectory_bit_for_bit(truck_fmu: Path) -> None:
    with Truck(truck_fmu, PAYLOAD) as t:
        t.run(1.5, 0.01, OUTS, steer)
        state = t.fmu.getFMUstate()
        first = t.run(3.0, 0.01, OUTS, steer, k0=150)
        t.fmu.setFMUstate(state)
        second = t.run(3.0, 0.01, OUTS, steer, k0=150)
        # a serialized copy restores the same state too
        blob = t.fmu.serializeFMUstate(state)
        t.fmu.freeFMUstate(state)
        t.fmu.setFMUstate(t.fmu.deSerializeFMUstate(blob))
        third = t.run(3.0, 0.01, OUTS, steer, k0=150)
    for name in OUTS:
        assert np.array_equal(first[name], second[name]), name
        assert np.array_equal(first[name], third[name]), name


def test_two_instances_do_not_interfere(truck_fmu: Path) -> None:
    """Interleaved stepping of two instances (one library) equals running each alone."""
    def alone(params: dict[str, float], sign: float) -> np.ndarray:
        with Truck(truck_fmu, params) as t:
            return t.run(4.0, 0.01, ["trailer_roll_rad", "front_axle_y_m"],
                         lambda s: {"steering_wheel_angle_rad": sign * lane_change(s, 1.0)})["trailer_roll_rad"]

    ref_a, ref_b = alone(PAYLOAD, 1.0), alone({}, -0.5)
    a, b = Truck(truck_fmu, PAYLOAD, name="a"), Truck(truck_fmu, {}, name="b")
    try:
        ra, rb = [], []
        for k in range(400):
            a.set(steering_wheel_angle_rad=lane_change(k * 0.01, 1.0))
            b.set(steering_wheel_angle_rad=-0.5 * lane_change(k * 0.01, 1.0))
            a.step(0.01, k)
            b.step(0.01, k)
            ra += a.get("trailer_roll_rad")
            rb += b.get("trailer_roll_rad")
    finally:
        a.close()
        b.close()
    assert np.array_equal(np.array(ra), ref_a)
    assert np.array_equal(np.array(rb), ref_b)


def test_reset_returns_to_start_values(truck_fmu: Path) -> None:
    with Truck(truck_fmu, PAYLOAD) as t:
        first = t.run(2.0, 0.01, OUTS, steer)
        t.fmu.reset()
        assert t.get("payload_mass_kg") == [0.0]
        t.fmu.setupExperiment(startTime=0.0)
        t.fmu.enterInitializationMode()
        t.set(**PAYLOAD)
        t.fmu.exitInitializationMode()
        again = t.run(2.0, 0.01, OUTS, steer)
    for name in OUTS:
        assert np.array_equal(first[name], again[name]), name


def test_step_not_a_multiple_of_internal_step(truck_fmu: Path) -> None:
    """2.5 ms macro steps over a 1 ms RK4 step: sub-steps 1, 1, 0.5 ms; result agrees with a
    0.5 ms RK4 run to the RK4 truncation level (~h^4), and the step count says 3 per doStep."""
    runs = {}
    for h_int in (1e-3, 0.5e-3):
        with Truck(truck_fmu, dict(PAYLOAD, internal_step_s=h_int)) as t:
            runs[h_int] = t.run(4.0, 2.5e-3, ["front_axle_y_m", "trailer_roll_rad", "rk4_steps"], steer)
    assert runs[1e-3]["rk4_steps"][-1] == 3 * 1600
    assert runs[0.5e-3]["rk4_steps"][-1] == 5 * 1600
    assert np.max(np.abs(runs[1e-3]["front_axle_y_m"] - runs[0.5e-3]["front_axle_y_m"])) < 1e-8
    assert np.max(np.abs(runs[1e-3]["trailer_roll_rad"] - runs[0.5e-3]["trailer_roll_rad"])) < 1e-10


def test_noop_copies_its_input(noop_fmu: Path) -> None:
    with Truck(noop_fmu, {}) as t:
        t.set(u=3.25)
        t.step(0.001, 0)
        assert t.get("y") == [3.25]


def test_logger_receives_formatted_text(truck_fmu: Path) -> None:
    """Messages go out as ("%s", text): a '%' in a variable value cannot break formatting."""
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs, initialize=False) as t:
        with pytest.raises(FMICallException):
            t.set(tyre_mu=-1.0)
    assert msgs and all("%" not in m for m in msgs)


def test_boolean_parameter_and_outputs_of_every_type(truck_fmu: Path) -> None:
    """setBoolean: with the speed controller off, cornering drag (steer-axle force x sin(delta))
    slows the vehicle; with it on, the speed is held. getBoolean/getInteger report no lift."""
    turn = {"steering_wheel_angle_rad": 1.0}
    with Truck(truck_fmu, {"speed_control_enabled": False}) as t:
        off = t.run(10.0, 0.01, ["tractor_speed_mps", "drive_force_N", "wheel_lift_count", "wheel_lift"],
                    lambda s: turn)
        assert t.get("speed_control_enabled") == [0.0]
    with Truck(truck_fmu, {}) as t:
        on = t.run(20.0, 0.01, ["tractor_speed_mps", "rk4_steps"], lambda s: turn)
    assert np.all(off["drive_force_N"] == 0.0)
    assert off["tractor_speed_mps"][-1] < 20.0 - 0.05
    assert on["tractor_speed_mps"][-1] == pytest.approx(20.0, abs=0.02)
    assert np.all(off["wheel_lift_count"] == 0) and np.all(off["wheel_lift"] == 0)
    assert on["rk4_steps"][-1] == 20000


def test_integer_outputs_are_read_only(truck_fmu: Path) -> None:
    msgs: list[str] = []
    with Truck(truck_fmu, messages=msgs) as t:
        with pytest.raises(FMICallException):
            t.set(wheel_lift_count=3)
        with pytest.raises(FMICallException):
            t.set(wheel_lift=True)
    assert sum("is an output" in m for m in msgs) == 2
