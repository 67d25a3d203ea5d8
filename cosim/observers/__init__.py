"""Sloshing observers (seed section 5.2): estimate the controller's linearised-SP angle and
the liquid loads from the trailer IMU and the float-board sensor.

- :mod:`.base`: the :class:`Observer` protocol, :class:`ObserverInputs`, :class:`Estimate`,
  the registry (:func:`register`, :func:`create`, :func:`available`), shared pieces.
- :mod:`.imu`: IMU signal conditioning (noisy a_y, roll rate -> model inputs u).
- :mod:`.openloop`: ``open-loop-sp``, ``open-loop-dmtp``.
- :mod:`.ukf_paper`: ``ukf-dmtp-paper`` (the seed's eqs. 17-51).
- :mod:`.ukf_full`: ``ukf-dmtp-full`` (UKF on the full DMTP state).
- :mod:`.metrics`: time-averaged errors (seed Fig. 16g).
- :mod:`.harness`: offline evaluation (truth model + synthetic measurements -> observers).
"""

from cosim.observers.base import (
    Estimate,
    Observer,
    ObserverInputs,
    available,
    create,
    create_all,
    register,
)

__all__ = ["Estimate", "Observer", "ObserverInputs", "available", "create", "create_all", "register"]
