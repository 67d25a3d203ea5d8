"""Statics, rest, symmetry and the liquid-load interface."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import reference_vehicle as ref
from fmu_harness import Truck, lane_change, start_values

AXLE_LOADS = [f"Fz_axle{k}_N" for k in range(1, 7)]
G = 9.81
LIQUID_50 = 19000.0  # kg, default tank at 50 % (DESIGN section 3)


def params_of(truck_fmu: Path, **overrides: float) -> dict[str, float]:
    return {**start_values(truck_fmu), **overrides}


@pytest.mark.parametrize("payload", [0.0, LIQUID_50, 2 * LIQUID_50])
def test_axle_loads_sum_to_weight_and_follow_the_lever_rule(truck_fmu: Path, payload: float) -> None:
    p = params_of(truck_fmu, payload_mass_kg=payload, initial_speed_mps=0.0)
    with Truck(truck_fmu, dict(payload_mass_kg=payload, initial_speed_mps=0.0)) as t:
        t.set(target_speed_mps=0.0)
        loads = np.array(t.get(*AXLE_LOADS))
        kingpin = t.get("kingpin_load_N")[0]
    mm = ref.masses(p)
    assert loads.sum() == pytest.approx((mm.m1 + mm.m2) * G, rel=1e-12)
    expected, expected_kingpin = ref.static_loads(p)
    np.testing.assert_allclose(loads, expected, rtol=1e-12)
    assert kingpin == pytest.approx(expected_kingpin, rel=1e-12)
    assert np.all(loads > 0)


def test_zero_inputs_at_rest_nothing_moves(truck_fmu: Path) -> None:
    names = ["front_axle_x_m", "front_axle_y_m", "tractor_yaw_rad", "articulation_rad", "tractor_roll_rad",
             "trailer_roll_rad", "trailer_roll_acc_radps2", "tractor_speed_mps", "tank_ay_mps2", "tank_az_mps2",
             "LTR_trailer", "Fy_axle4_N"]
    with Truck(truck_fmu, dict(initial_speed_mps=0.0, payload_mass_kg=LIQUID_50)) as t:
        t.set(target_speed_mps=0.0)
        res = t.run(5.0, 0.01, names + ["tank_specific_force_z_mps2"])
    for name in names:
        assert np.all(res[name] == 0.0), name
    assert np.all(res["tank_specific_force_z_mps2"] == G)


def test_zero_steering_at_speed_keeps_a_straight_line(truck_fmu: Path) -> None:
    lateral = ["front_axle_y_m", "tractor_yaw_rad", "trailer_yaw_rad", "tractor_roll_rad", "trailer_roll_rad",
               "tank_ay_mps2", "LTR_axle1", "LTR_trailer", "tractor_lateral_velocity_mps"]
    with Truck(truck_fmu, dict(payload_mass_kg=LIQUID_50)) as t:
        res = t.run(5.0, 0.01, lateral + ["tractor_speed_mps", "front_axle_x_m", "trailer_speed_mps"])
    for name in lateral:
        assert np.all(res[name] == 0.0), name
    np.testing.assert_allclose(res["tractor_speed_mps"], 20.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["trailer_speed_mps"], 20.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["front_axle_x_m"], 20.0 * res["time"], rtol=1e-12)


def test_mirrored_steering_gives_mirrored_outputs(truck_fmu: Path) -> None:
    odd = ["front_axle_y_m", "tractor_y_m", "trailer_y_m", "tractor_yaw_rad", "trailer_yaw_rad", "articulation_rad",
           "tractor_roll_rad", "trailer_roll_rad", "trailer_roll_acc_radps2", "tank_ay_mps2",
           "tank_specific_force_y_mps2", "LTR_axle1", "LTR_axle5", "LTR_trailer", "Fy_axle1_N"]
    even = ["front_axle_x_m", "tractor_speed_mps", "tank_az_mps2", "tank_specific_force_z_mps2", "Fz_axle4_N"]
    runs = []
    for sign in (1.0, -1.0):
        with Truck(truck_fmu, dict(payload_mass_kg=LIQUID_50, payload_cg_z_rel_tank_m=-0.38)) as t:
            runs.append(t.run(8.0, 0.01, odd + even,
                              lambda s, sign=sign: {"steering_wheel_angle_rad": sign * lane_change(s, 1.5)}))
    assert np.max(np.abs(runs[0]["trailer_roll_rad"])) > 0.005  # the manoeuvre does something
    for name in odd:
        np.testing.assert_allclose(runs[0][name], -runs[1][name], rtol=0,
                                   atol=1e-12 * (1 + np.max(np.abs(runs[0][name]))))
    for name in even:
        np.testing.assert_allclose(runs[0][name], runs[1][name], rtol=0,
                                   atol=1e-12 * (1 + np.max(np.abs(runs[0][name]))))


def test_liquid_weight_input_acts_like_the_rigid_payload(truck_fmu: Path) -> None:
    """Fz = -m g at the tank centre: axle loads by the lever rule, identical to the same mass as a
    payload parameter, and no load transfer left/right."""
    m = LIQUID_50
    with Truck(truck_fmu, dict(initial_speed_mps=0.0)) as t:
        t.set(target_speed_mps=0.0, liquid_Fz_N=-m * G)
        res = t.run(3.0, 0.01, AXLE_LOADS + ["LTR_trailer", "LTR_tractor", "trailer_roll_rad", "kingpin_load_N"]
                    + [f"LTR_axle{k}" for k in range(1, 7)])
    p = params_of(truck_fmu)
    expected, kingpin = ref.static_loads(p, liquid_load_N=m * G)
    np.testing.assert_allclose([res[n][-1] for n in AXLE_LOADS], expected, rtol=1e-12)
    assert res["kingpin_load_N"][-1] == pytest.approx(kingpin, rel=1e-12)
    for k in range(1, 7):
        assert np.all(res[f"LTR_axle{k}"] == 0.0)
    assert np.all(res["trailer_roll_rad"] == 0.0)
    # the same mass as rigid payload at the tank centre gives the same loads
    with Truck(truck_fmu, dict(initial_speed_mps=0.0, payload_mass_kg=m)) as t:
        t.set(target_speed_mps=0.0)
        payload_loads = t.get(*AXLE_LOADS)
    np.testing.assert_allclose(payload_loads, expected, rtol=1e-12)


@pytest.mark.parametrize("mx", [20e3, -20e3])
def test_liquid_roll_moment_gives_the_static_roll_angle(truck_fmu: Path, mx: float) -> None:
    """Constant Mx at rest: roll angles from the linear roll balance (series roll stiffness,
    fifth-wheel coupling, weight of the sprung masses). Linearisation error is phi^2/6 ~ 1e-5."""
    over = dict(initial_speed_mps=0.0, payload_mass_kg=LIQUID_50, payload_cg_z_rel_tank_m=-0.38,
                payload_roll_inertia_kgm2=8000.0)
    with Truck(truck_fmu, over) as t:
        t.set(target_speed_mps=0.0, liquid_Mx_Nm=mx)
        res = t.run(30.0, 0.05, ["tractor_roll_rad", "trailer_roll_rad", "trailer_roll_rate_radps", "LTR_trailer"])
    phi1, phi2 = ref.roll_under_moment(params_of(truck_fmu, **over), mx)
    assert np.sign(phi2) == np.sign(mx)  # positive Mx rolls the right side down (ISO 8855)
    assert res["trailer_roll_rad"][-1] == pytest.approx(phi2, rel=2e-4)
    assert res["tractor_roll_rad"][-1] == pytest.approx(phi1, rel=2e-4)
    # settled: what is left of the motion cannot move phi by 1e-4 of itself within another 10 s
    assert abs(res["trailer_roll_rate_radps"][-1]) * 10.0 < 1e-4 * abs(phi2)
    assert np.sign(res["LTR_trailer"][-1]) == np.sign(mx)  # right wheels loaded for positive roll


def test_specific_force_at_rest_and_roll(truck_fmu: Path) -> None:
    """At rest under a roll moment the IMU sees gravity tilted into body y: f_y = g sin(phi)."""
    with Truck(truck_fmu, dict(initial_speed_mps=0.0, payload_mass_kg=LIQUID_50)) as t:
        t.set(target_speed_mps=0.0, liquid_Mx_Nm=50e3)
        res = t.run(30.0, 0.05, ["trailer_roll_rad", "tank_specific_force_y_mps2", "tank_specific_force_z_mps2"])
    phi = res["trailer_roll_rad"][-1]
    assert res["tank_specific_force_y_mps2"][-1] == pytest.approx(G * np.sin(phi), rel=1e-6)
    assert res["tank_specific_force_z_mps2"][-1] == pytest.approx(G * np.cos(phi), rel=1e-6)


def test_payload_loads_fed_back_as_liquid_loads_give_the_same_steady_turn(truck_fmu: Path) -> None:
    """Added-mass split, steady state: the payload's loads on the tank (outputs) fed as constant
    liquid inputs to a vehicle without payload reproduce the payload vehicle's steady turn.
    Only the payload's own yaw/roll inertia differs, which does not act in a steady state. The
    payload c.g. sits at the tank centre here: with an offset z, the moment z * Fx * sin(phi) about
    the yaw axis (~40 N m here) has no input channel (liquid pitch/yaw moments are not inputs).
    What remains is the rigid body's dropped gyroscopic roll term: the lumped sprung body omits
    sum(m dz^2) r^2 sin(phi) (~0.5 N m here, 1e-5 of the roll moment), which the payload's
    point-mass loads do carry; hence 1e-4."""
    payload = dict(payload_mass_kg=LIQUID_50, payload_cg_z_rel_tank_m=0.0, payload_roll_inertia_kgm2=8000.0)
    names = ["tractor_yaw_rate_radps", "articulation_rad", "trailer_roll_rad", "tractor_roll_rad", "LTR_trailer",
             "Fz_axle5_right_N", "tank_ay_mps2"]
    steer = {"steering_wheel_angle_rad": 0.6}
    with Truck(truck_fmu, payload) as t:
        a = t.run(40.0, 0.05, names + ["payload_Fx_N", "payload_Fy_N", "payload_Fz_N", "payload_Mx_Nm"],
                  lambda s: steer)
    loads = {"liquid_Fx_N": a["payload_Fx_N"][-1], "liquid_Fy_N": a["payload_Fy_N"][-1],
             "liquid_Fz_N": a["payload_Fz_N"][-1], "liquid_Mx_Nm": a["payload_Mx_Nm"][-1]}
    assert loads["liquid_Fz_N"] == pytest.approx(-LIQUID_50 * G, rel=0.01)
    assert loads["liquid_Fy_N"] < 0  # left turn: the payload pushes the tank outward (to the right)
    with Truck(truck_fmu, {}) as t:
        b = t.run(40.0, 0.05, names, lambda s: {**steer, **loads})
    for name in names:
        assert b[name][-1] == pytest.approx(a[name][-1], rel=1e-4), name


def test_roll_acceleration_is_the_derivative_of_roll_rate(truck_fmu: Path) -> None:
    """Central differences of the roll-rate output over 1 ms steps match the roll-acceleration
    output to O(h^2) (a few 1e-4 of its range for a 3 s lane change)."""
    with Truck(truck_fmu, dict(payload_mass_kg=LIQUID_50, payload_cg_z_rel_tank_m=-0.38,
                               payload_roll_inertia_kgm2=8000.0)) as t:
        res = t.run(6.0, 1e-3, ["trailer_roll_rate_radps", "trailer_roll_acc_radps2", "tractor_roll_rate_radps",
                                "tractor_roll_acc_radps2"],
                    lambda s: {"steering_wheel_angle_rad": lane_change(s, 1.5)})
    for unit in ("trailer", "tractor"):
        rate, acc = res[f"{unit}_roll_rate_radps"], res[f"{unit}_roll_acc_radps2"]
        fd = (rate[2:] - rate[:-2]) / 2e-3
        assert np.max(np.abs(fd - acc[1:-1])) < 1e-3 * np.max(np.abs(acc)), unit


def test_tank_acceleration_in_a_steady_turn(truck_fmu: Path) -> None:
    """Steady turn: the tank's lateral acceleration is the centripetal u2 r2 (roll terms vanish
    with p = 0 up to r^2 h sin(phi) ~ 1e-4 of it), its vertical acceleration is zero, and the IMU
    sees f_y = a_y cos(phi) + g sin(phi)."""
    with Truck(truck_fmu, dict(payload_mass_kg=LIQUID_50)) as t:
        res = t.run(40.0, 0.05, ["tank_ay_mps2", "tank_az_mps2", "trailer_speed_mps", "trailer_yaw_rate_radps",
                                  "trailer_roll_rad", "tank_specific_force_y_mps2", "tank_specific_force_z_mps2"],
                    lambda s: {"steering_wheel_angle_rad": 0.6})
    ay, phi = res["tank_ay_mps2"][-1], res["trailer_roll_rad"][-1]
    assert ay > 1.0 and phi > 0.005  # left turn: centripetal to the left, body rolls right side down
    assert ay == pytest.approx(res["trailer_speed_mps"][-1] * res["trailer_yaw_rate_radps"][-1], rel=1e-3)
    assert abs(res["tank_az_mps2"][-1]) < 1e-6
    assert res["tank_specific_force_y_mps2"][-1] == pytest.approx(ay * np.cos(phi) + G * np.sin(phi), rel=1e-9)
    assert res["tank_specific_force_z_mps2"][-1] == pytest.approx(-ay * np.sin(phi) + G * np.cos(phi), rel=1e-9)
