"""Independent closed-form references for the vehicle-FMU tests (statics, linear steady turn,
off-tracking, rollover threshold, roll under a liquid moment).

Everything is computed from the parameter dictionary (FMU start values + overrides), written
from the textbook relations, not from the C code. Units SI, ISO 8855 signs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_AXLES = 6
TRACTOR = (0, 1, 2)
TRAILER = (3, 4, 5)


def axle(p: dict[str, float], i: int, name: str) -> float:
    """Parameter `name` of axle index i (0-based)."""
    return float(p[f"axle{i + 1}_{name}"])


@dataclass(frozen=True)
class Masses:
    m1: float        # tractor total mass [kg]
    x1: float        # tractor c.g. behind front axle [m]
    ms1: float       # tractor sprung mass
    h1p: float       # tractor sprung c.g. above its roll axis [m]
    m2: float        # trailer total mass incl. payload [kg]
    x2: float        # trailer c.g. behind kingpin [m]
    ms2: float       # trailer sprung mass incl. payload
    xs2: float       # trailer sprung c.g. behind kingpin
    hs2: float       # trailer sprung c.g. height above ground [m]
    h2p: float       # trailer sprung c.g. above its roll axis [m]


def masses(p: dict[str, float]) -> Masses:
    mu = [axle(p, i, "unsprung_mass_kg") for i in range(N_AXLES)]
    ax = [axle(p, i, "x_m") for i in range(N_AXLES)]
    ms1 = p["tractor_sprung_mass_kg"]
    m1 = ms1 + sum(mu[i] for i in TRACTOR)
    x1 = (ms1 * p["tractor_sprung_cg_x_m"] + sum(mu[i] * ax[i] for i in TRACTOR)) / m1
    mt, mp = p["trailer_sprung_mass_kg"], p["payload_mass_kg"]
    ms2 = mt + mp
    xs2 = (mt * p["trailer_sprung_cg_x_m"] + mp * p["tank_x_behind_kingpin_m"]) / ms2
    hs2 = (mt * p["trailer_sprung_cg_height_m"] + mp * (p["tank_centre_height_m"] + p["payload_cg_z_rel_tank_m"])) / ms2
    m2 = ms2 + sum(mu[i] for i in TRAILER)
    x2 = (ms2 * xs2 + sum(mu[i] * ax[i] for i in TRAILER)) / m2
    return Masses(m1, x1, ms1, p["tractor_sprung_cg_height_m"] - p["tractor_roll_centre_height_m"],
                  m2, x2, ms2, xs2, hs2, hs2 - p["trailer_roll_centre_height_m"])


def static_loads(p: dict[str, float], liquid_load_N: float = 0.0) -> tuple[np.ndarray, float]:
    """Axle loads [N] (6,) and kingpin load [N] by the lever rule.

    Axle groups (drive tandem, trailer tridem) share their load equally (load-equalizing
    suspensions); `liquid_load_N` is a downward force at the tank centre.
    """
    g = p["gravity_mps2"]
    mm = masses(p)
    ax = [axle(p, i, "x_m") for i in range(N_AXLES)]
    mu = [axle(p, i, "unsprung_mass_kg") for i in range(N_AXLES)]
    x_tridem = np.mean([ax[i] for i in TRAILER])
    x_tandem = 0.5 * (ax[1] + ax[2])
    xh = p["fifth_wheel_x_m"]
    w2 = mm.ms2 * g
    # trailer: moments about the kingpin
    r_tridem = (w2 * mm.xs2 + liquid_load_N * p["tank_x_behind_kingpin_m"]) / x_tridem
    kingpin = w2 + liquid_load_N - r_tridem
    # tractor: moments about the tandem centre
    w1 = mm.ms1 * g
    r_front = (w1 * (x_tandem - p["tractor_sprung_cg_x_m"]) + kingpin * (x_tandem - xh)) / x_tandem
    r_tandem = w1 + kingpin - r_front
    loads = np.array([r_front, r_tandem / 2, r_tandem / 2, r_tridem / 3, r_tridem / 3, r_tridem / 3])
    return loads + g * np.array(mu), kingpin


def cornering_stiffness(p: dict[str, float], i: int, fz_axle: float) -> float:
    """Axle cornering stiffness [N/rad] = 2 * initial slope of the side force at fz_axle/2 per side."""
    fz = fz_axle / 2
    eps, fref = p["tyre_load_sensitivity"], axle(p, i, "tyre_reference_load_N")
    return 2 * axle(p, i, "cornering_coeff_prad") * fz * (1 - eps * (fz / fref - 1))


def steady_turn_linear(p: dict[str, float], speed: float, delta: float) -> dict[str, float]:
    """Linear single-track tractor-semitrailer in a steady turn (small angles).

    Unknowns v (lateral velocity at the front axle), r (yaw rate, both units), articulation G
    and hitch lateral force Fh (on the tractor): tractor and trailer lateral force and yaw
    moment balances with every axle's force C_i alpha_i and all lateral accelerations u r.
    """
    mm = masses(p)
    fz, _ = static_loads(p)
    c = [cornering_stiffness(p, i, fz[i]) for i in range(N_AXLES)]
    a = [axle(p, i, "x_m") for i in range(N_AXLES)]
    u, xh = speed, p["fifth_wheel_x_m"]
    A = np.zeros((4, 4))
    b = np.zeros(4)
    # alpha_i = d_i + gv_i v + gr_i r + gG_i G  (tractor: -(v - a r)/u ; trailer: -(v - xh r + u G - xi r)/u)
    for i in range(N_AXLES):
        if i in TRACTOR:
            gv, gr, gG, d = -1 / u, a[i] / u, 0.0, (delta if i == 0 else 0.0)
            rows, lever = (0, 1), a[i]
        else:
            gv, gr, gG, d = -1 / u, (xh + a[i]) / u, -1.0, 0.0
            rows, lever = (2, 3), a[i]
        for row, weight in ((rows[0], 1.0), (rows[1], -lever)):
            A[row, 0] += weight * c[i] * gv
            A[row, 1] += weight * c[i] * gr
            A[row, 2] += weight * c[i] * gG
            b[row] -= weight * c[i] * d
    A[0, 3] += 1.0           # + Fh on the tractor
    A[1, 3] += -xh           # its yaw moment about the front axle
    A[2, 3] += -1.0          # - Fh on the trailer
    A[0, 1] -= mm.m1 * u     # = m1 u r
    A[1, 1] -= -mm.x1 * mm.m1 * u
    A[2, 1] -= mm.m2 * u
    A[3, 1] -= -mm.x2 * mm.m2 * u
    v, r, G, fh = np.linalg.solve(A, b)
    return {"v": v, "r": r, "articulation": G, "hitch_force": fh}


def low_speed_offtracking(p: dict[str, float], front_radius: float) -> float:
    """Kinematic (no-slip) off-tracking of the trailer axle-group centre [m].

    Valid when each axle group acts as one axle (negligible spread): R_t^2 = R_f^2 - L1^2 +
    (L1 - xh)^2 - L2^2 with L1 the tractor wheelbase, xh the fifth-wheel position and L2 the
    kingpin-to-trailer-axle distance.
    """
    l1 = 0.5 * (axle(p, 1, "x_m") + axle(p, 2, "x_m"))
    l2 = float(np.mean([axle(p, i, "x_m") for i in TRAILER]))
    xh = p["fifth_wheel_x_m"]
    rt = np.sqrt(front_radius**2 - l1**2 + (l1 - xh) ** 2 - l2**2)
    return front_radius - rt


def effective_roll_stiffness(p: dict[str, float], i: int) -> float:
    """Suspension roll stiffness in series with the tyres' roll stiffness k_t T^2 / 2 [N m/rad]."""
    ks = axle(p, i, "roll_stiffness_Nmprad")
    track = axle(p, i, "track_m")
    kt = axle(p, i, "tyre_vertical_stiffness_Npm") * track**2 / 2
    return ks * kt / (ks + kt)


def static_rollover_threshold(p: dict[str, float]) -> float:
    """Standard compliant-suspension static rollover threshold a_y/g of the whole combination.

    Moment balance about the outer wheel line at lift-off of all inner wheels:
        m a_y h + sum(m_s h') g phi = m g T/2,  phi = sum(m_s h') a_y / (K - sum(m_s h') g),
    with K the total (series) roll stiffness and both sprung masses rolling together. Exact for a
    vehicle whose axles all lift together (roll stiffness and loads in proportion, one track
    width, same roll-axis height for both units, rigid fifth wheel); optimistic otherwise.
    """
    g = p["gravity_mps2"]
    mm = masses(p)
    mu = [axle(p, i, "unsprung_mass_kg") for i in range(N_AXLES)]
    m = mm.m1 + mm.m2
    h = (mm.ms1 * p["tractor_sprung_cg_height_m"] + mm.ms2 * mm.hs2 + sum(mu) * p["unsprung_cg_height_m"]) / m
    msh = mm.ms1 * mm.h1p + mm.ms2 * mm.h2p
    k = sum(effective_roll_stiffness(p, i) for i in range(N_AXLES))
    fz, _ = static_loads(p)
    track = float(np.sum(fz * np.array([axle(p, i, "track_m") for i in range(N_AXLES)])) / np.sum(fz))
    roll_per_g = msh * g / (k - msh * g)
    return (track / 2) / (h + msh / m * roll_per_g)


def roll_under_moment(p: dict[str, float], mx: float) -> tuple[float, float]:
    """Static roll angles (tractor, trailer) [rad] at rest under a roll moment mx [N m] on the tank.

    Linear roll balance of the two sprung masses: series roll stiffness per unit, the fifth-wheel
    roll spring, the destabilising weight of each sprung mass about its roll axis, and the
    kingpin load acting at the fifth-wheel height above each roll axis.
    """
    g = p["gravity_mps2"]
    mm = masses(p)
    _, kingpin = static_loads(p)
    k1 = sum(effective_roll_stiffness(p, i) for i in TRACTOR)
    k2 = sum(effective_roll_stiffness(p, i) for i in TRAILER)
    kh = p["hitch_roll_stiffness_Nmprad"]
    d1 = p["fifth_wheel_height_m"] - p["tractor_roll_centre_height_m"]
    d2 = p["fifth_wheel_height_m"] - p["trailer_roll_centre_height_m"]
    a = np.array([
        [k1 + kh - mm.ms1 * g * mm.h1p - kingpin * d1, -kh],
        [-kh, k2 + kh - mm.ms2 * g * mm.h2p + kingpin * d2],
    ])
    phi = np.linalg.solve(a, np.array([0.0, mx]))
    return float(phi[0]), float(phi[1])
