"""Dynamics against closed-form references: linear steady turn, low-speed off-tracking,
static rollover threshold, RK4 convergence order."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import reference_vehicle as ref
from fmu_harness import Truck, lane_change, start_values

G = 9.81
PAYLOAD = dict(payload_mass_kg=19000.0, payload_cg_z_rel_tank_m=-0.382, payload_roll_inertia_kgm2=8000.0,
               payload_yaw_inertia_kgm2=2.0e5)
# axle groups collapsed to (almost) single axles, so no tyre scrub inside a group
SINGLE_AXLE_GROUPS = dict(axle2_x_m=3.865, axle3_x_m=3.885, axle4_x_m=7.49, axle5_x_m=7.50, axle6_x_m=7.51)


@pytest.mark.parametrize("payload", [{}, PAYLOAD], ids=["empty", "rigid-19t"])
def test_steady_turn_matches_linear_single_track(truck_fmu: Path, payload: dict[str, float]) -> None:
    """Road-wheel angle 5 mrad at 20 m/s (a_y ~ 0.45 m/s^2, tyres linear to ~0.1 %)."""
    sw = 0.1
    with Truck(truck_fmu, payload) as t:
        res = t.run(40.0, 0.05, ["tractor_yaw_rate_radps", "trailer_yaw_rate_radps", "articulation_rad",
                                  "tractor_speed_mps"], lambda s: {"steering_wheel_angle_rad": sw})
    r, r2 = res["tractor_yaw_rate_radps"][-1], res["trailer_yaw_rate_radps"][-1]
    assert abs(res["tractor_yaw_rate_radps"][-1] - res["tractor_yaw_rate_radps"][-40]) < 1e-6 * abs(r)  # steady
    assert r2 == pytest.approx(r, rel=1e-6)
    cf = ref.steady_turn_linear({**start_values(truck_fmu), **payload}, res["tractor_speed_mps"][-1], sw / 20)
    assert r == pytest.approx(cf["r"], rel=0.02)
    assert res["articulation_rad"][-1] == pytest.approx(cf["articulation"], rel=0.02)
    # the model actually sits much closer than the 2 % the issue asks for
    assert r == pytest.approx(cf["r"], rel=2e-3)
    assert res["articulation_rad"][-1] == pytest.approx(cf["articulation"], rel=2e-3)


def test_low_speed_offtracking_matches_kinematic_formula(truck_fmu: Path) -> None:
    """0.6 m/s on a ~20 m radius: the speed-dependent (tyre slip) part scales with u^2 and is
    ~0.2 % here (0.46 % measured at 1 m/s), so the kinematic formula must hold to 0.5 %."""
    u = 0.6
    over = dict(SINGLE_AXLE_GROUPS, initial_speed_mps=u)
    with Truck(truck_fmu, over) as t:
        res = t.run(150.0, 0.1, ["tractor_speed_mps", "tractor_lateral_velocity_mps", "tractor_yaw_rate_radps",
                                  "trailer_speed_mps", "trailer_lateral_velocity_mps", "trailer_yaw_rate_radps"],
                    lambda s: {"steering_wheel_angle_rad": 3.9, "target_speed_mps": u})
    r1, r2 = res["tractor_yaw_rate_radps"][-1], res["trailer_yaw_rate_radps"][-1]
    front_radius = np.hypot(res["tractor_speed_mps"][-1], res["tractor_lateral_velocity_mps"][-1]) / r1
    x_group = 7.50
    trailer_radius = np.hypot(res["trailer_speed_mps"][-1],
                              res["trailer_lateral_velocity_mps"][-1] - x_group * r2) / r2
    offtracking = front_radius - trailer_radius
    expected = ref.low_speed_offtracking({**start_values(truck_fmu), **over}, front_radius)
    assert 15.0 < front_radius < 25.0
    assert offtracking == pytest.approx(expected, rel=5e-3)


def uniform_rollover_vehicle(truck_fmu: Path) -> dict[str, float]:
    """Combination satisfying the assumptions of the standard formula: one track width, roll
    stiffness (suspension and tyres) in proportion to static axle load, unsprung mass lumped into
    the sprung masses, both roll axes at one height, a (nearly) rigid fifth wheel, axle groups as
    single axles. Then all wheels lift together and the formula is exact for the model."""
    base = start_values(truck_fmu)
    over: dict[str, float] = dict(SINGLE_AXLE_GROUPS, **PAYLOAD, tractor_sprung_mass_kg=8500.0,
                                  trailer_sprung_mass_kg=7500.0, tractor_roll_centre_height_m=0.8,
                                  trailer_roll_centre_height_m=0.8, hitch_roll_stiffness_Nmprad=1e9,
                                  hitch_roll_damping_Nmsprad=2e5)
    for k in range(1, 7):
        over[f"axle{k}_unsprung_mass_kg"] = 0.0
        over[f"axle{k}_track_m"] = 2.0
    loads, _ = ref.static_loads({**base, **over})
    k_total = sum(base[f"axle{k}_roll_stiffness_Nmprad"] for k in range(1, 7))
    kt_total = sum(base[f"axle{k}_tyre_vertical_stiffness_Npm"] for k in range(1, 7))
    for k in range(1, 7):
        over[f"axle{k}_roll_stiffness_Nmprad"] = k_total * loads[k - 1] / loads.sum()
        over[f"axle{k}_tyre_vertical_stiffness_Npm"] = kt_total * loads[k - 1] / loads.sum()
    return over


def test_ramp_steer_lifts_wheels_at_the_static_rollover_threshold(truck_fmu: Path) -> None:
    """Slow ramp steer at 20 m/s with the liquid as rigid payload; first wheel lift vs
    a_y/g = (T/2) / (h + (sum m_s h'/m) * phi_per_g). The remaining differences are the ramp's
    dynamic lag (~0.1 %) and sin(phi) vs phi (<0.1 %), so 2 % is a safe physics bound."""
    over = uniform_rollover_vehicle(truck_fmu)
    p = {**start_values(truck_fmu), **over}
    mm = ref.masses(p)
    rate = 0.02  # steering-wheel rad/s: lateral acceleration rises by ~0.05 m/s^2 per second
    with Truck(truck_fmu, over) as t:
        res = t.run(2.6 / rate, 0.01, ["tractor_ay_mps2", "trailer_ay_mps2", "wheel_lift_count", "LTR_trailer",
                                        "trailer_roll_rad"], lambda s: {"steering_wheel_angle_rad": rate * s})
    lifted = np.nonzero(res["wheel_lift_count"] > 0)[0]
    assert lifted.size, "no wheel lift within the ramp"
    i = lifted[0]
    ay = (mm.m1 * res["tractor_ay_mps2"][i] + mm.m2 * res["trailer_ay_mps2"][i]) / (mm.m1 + mm.m2)
    srt = ref.static_rollover_threshold(p)
    assert 0.4 < srt < 0.8
    assert ay / G == pytest.approx(srt, rel=0.02)
    assert abs(res["LTR_trailer"][i]) > 0.98  # all trailer wheels lift at (almost) the same time


def test_rk4_step_halving_shows_fourth_order(truck_fmu: Path) -> None:
    """Lane change with internal steps 8, 4, 2, 1 ms: successive differences shrink by 2^4.
    The ratio of the two finest pairs must be 16 within 10 % (next-order term ~ h/2)."""
    outs = ["front_axle_y_m", "trailer_roll_rad", "tank_ay_mps2", "trailer_roll_acc_radps2"]
    runs = {}
    for h in (8e-3, 4e-3, 2e-3, 1e-3):
        with Truck(truck_fmu, dict(PAYLOAD, internal_step_s=h)) as t:
            runs[h] = t.run(8.0, 8e-3, outs, lambda s: {"steering_wheel_angle_rad": lane_change(s, 1.0)})
    for name in outs:
        e = [np.max(np.abs(runs[h][name] - runs[h / 2][name])) for h in (8e-3, 4e-3, 2e-3)]
        assert e[2] > 0.0, name
        assert e[1] / e[2] == pytest.approx(16.0, rel=0.10), name
        assert e[0] / e[1] == pytest.approx(16.0, rel=0.15), name
