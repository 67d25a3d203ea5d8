"""DMTP pieces the DMTP-based observers share: the fused SP angle g2 (eq. 30) and its rate of
many states, the model's equivalent surface angle, and eq. (17)'s K (physical or calibrated)."""

from __future__ import annotations

import numpy as np

from cosim.common.errors import check_range
from cosim.contract import SensorContext
from cosim.pendulum import AngleFusion, PendulumModel
from cosim.physics.tank import EllipticalTank


def fuse_many(fusion: AngleFusion, th1: np.ndarray, th2: np.ndarray) -> np.ndarray:
    """g2 (eq. 30) of many DMTP angle pairs [rad] (vectorised for the convex methods)."""
    if fusion.method == "cg":
        return np.array([fusion.fuse(float(a), float(b)) for a, b in zip(th1, th2, strict=True)])
    k = fusion.k_conv
    return k * th1 + (1.0 - k) * th2  # eq. (20)


def fused_rates_many(fusion: AngleFusion, X: np.ndarray) -> np.ndarray:
    """:func:`fused_rate` of many DMTP states (n, 4) [rad/s]."""
    if fusion.method != "cg":
        return fusion.k_conv * X[:, 2] + (1.0 - fusion.k_conv) * X[:, 3]
    return np.array([fused_rate(fusion, x) for x in X])


def fused_rate(fusion: AngleFusion, x: np.ndarray, eps_s: float = 1e-6) -> float:
    """Time derivative [rad/s] of the fused angle along the DMTP state ``x`` (angles, rates)."""
    th1, th2, w1, w2 = x[:4].tolist() if isinstance(x, np.ndarray) else (float(v) for v in x[:4])
    if fusion.method != "cg":
        return fusion.k_conv * w1 + (1.0 - fusion.k_conv) * w2
    up = fusion.fuse(th1 + eps_s * w1, th2 + eps_s * w2)
    dn = fusion.fuse(th1 - eps_s * w1, th2 - eps_s * w2)
    return (up - dn) / (2.0 * eps_s)


def surface_angle_many(model: PendulumModel, X: np.ndarray) -> np.ndarray:
    """Equivalent free-surface angle [rad] of many DMTP states (n, 4): the same map as
    ``PendulumModel.surface_angle`` (mass-weighted track-normal / rod angles)."""
    m1, m2 = model.param("m1_kg"), model.param("m2_kg")
    ap, bp = model.param("ap_m"), model.param("bp_m")
    t1 = np.arctan2(bp * np.sin(X[:, 0]), ap * np.cos(X[:, 0]))
    return (m1 * t1 + m2 * (X[:, 0] + X[:, 1])) / (m1 + m2)


def calibrate_K(model: PendulumModel, fusion: AngleFusion, dt_s: float = 0.01, duration_s: float = 20.0,
                ay0_mps2: float = 1.0) -> float:
    """K of eq. (17), ``theta = K theta_surf``, by least squares over a free-sloshing run of
    the observer's own DMTP.

    The run: the DMTP starts at its equilibrium under a lateral acceleration ``ay0_mps2``
    (tilted surface, both modes displaced) and sloshes freely in a still tank for
    ``duration_s``. theta is the fused angle g2 (eq. 30), theta_surf the model's equivalent
    surface angle (what the float board sees of this liquid); the least-squares fit is
    :func:`cosim.sensing.calibration.least_squares_K`.
    """
    from cosim.sensing.calibration import least_squares_K

    n = round(duration_s / dt_s)
    u0 = np.zeros(5)
    st = model.stepper(model.static_state(np.array([ay0_mps2, 0.0, 0.0, 0.0, 0.0]))[None, :])
    X = np.empty((n + 1, model.state_size))
    X[0] = st.x[0]
    for k in range(n):
        st.step(u0, None, dt_s, with_loads=False)
        X[k + 1] = st.x[0]
    th = fuse_many(fusion, X[:, 0], X[:, 1])
    ths = surface_angle_many(model, X)
    return least_squares_K(th, ths)[0]


K_CHOICES = ("physical", "calibrated")
"""How an observer sets eq. (17)'s K when not given a number: ``physical`` = 1 / (first mode's
board-span slope) from linear theory (:func:`cosim.sensing.board_modes.physical_K`),
``calibrated`` = the seed's least squares on the observer's own DMTP (:func:`calibrate_K`)."""


def check_K(K: float | str) -> float | str:
    """A valid ``K`` option: a positive number or one of :data:`K_CHOICES`."""
    if isinstance(K, str):
        if K not in K_CHOICES:
            raise ValueError(f"K: got {K!r}; allowed: a number > 0 or one of {list(K_CHOICES)}")
        return K
    check_range("K", K, gt=0.0)
    return float(K)


def resolve_K(K: float | str, model: PendulumModel, fusion: AngleFusion, tank: EllipticalTank, fill: float,
              sensor: SensorContext) -> float:
    """The number for the ``K`` option (see :data:`K_CHOICES`)."""
    if K == "physical":
        from cosim.sensing.board_modes import physical_K

        return physical_K(tank, fill, sensor.board_length_m)
    if K == "calibrated":
        return calibrate_K(model, fusion)
    return float(K)
