"""Sloshing models of the liquid in an elliptical tank (seed section 3).

Pendulums (SP, linearised SP, TP, DMTP, TPSP) derived by Lagrange in :mod:`.derive`, turned
into C/NumPy kernels by :mod:`.codegen`, stepped by fixed-step RK4 (:mod:`.kernels`); the
quasi-static and rigid liquids in :mod:`.models`; parameter sets in :mod:`.params`; defaults
from linear sloshing theory in :mod:`.defaults`; DMTP <-> SP angle conversions in :mod:`.fusion`.
"""

from cosim.pendulum.fusion import FUSION_METHODS, AngleFusion
from cosim.pendulum.models import (
    KINDS,
    PendulumModel,
    QuasiStaticModel,
    RigidLiquidModel,
    SloshModel,
    make_model,
    surface_angle_of_inputs,
)
from cosim.pendulum.params import DMTPParams, SPParams, TPParams, TPSPParams, params_from_dict

__all__ = [
    "FUSION_METHODS",
    "KINDS",
    "AngleFusion",
    "DMTPParams",
    "PendulumModel",
    "QuasiStaticModel",
    "RigidLiquidModel",
    "SPParams",
    "SloshModel",
    "TPParams",
    "TPSPParams",
    "make_model",
    "params_from_dict",
    "surface_angle_of_inputs",
]
