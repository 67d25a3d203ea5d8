"""Sloshing observers (seed section 5.2): estimate the controller's linearised-SP angle and
the liquid loads from the trailer IMU and the float-board sensor.

- :mod:`.base`: the :class:`Observer` protocol, :class:`ObserverInputs`, :class:`Estimate`,
  the registry (:func:`register`, :func:`create`, :func:`available`) and options.
- :mod:`.sp_loads`: the linearised SP's force formula (angle -> loads).
- :mod:`.dmtp_angles`: the fused SP angle of DMTP states, the surface angle, eq. (17)'s K.
- :mod:`.readings`: the step check and which float-board reading an observer takes.
- :mod:`.noise`: process noise of the filters.
- :mod:`.imu`: IMU signal conditioning (noisy a_y, roll rate -> model inputs u).
- :mod:`.openloop`: ``open-loop-sp``, ``open-loop-dmtp``.
- :mod:`.ukf_paper`: ``ukf-dmtp-paper`` (the seed's eqs. 17-51).
- :mod:`.ukf_full`: ``ukf-dmtp-full`` (UKF on the full DMTP state).
- :mod:`.modal_kf`: ``open-loop-modal``, ``modal-kf`` (the liquid's first lateral modes).
- :mod:`.ukf`: the small batched UKF the DMTP observers run on.
- :mod:`.metrics`: time-averaged errors (seed Fig. 16g).
- :mod:`.harness`: offline evaluation (truth model + synthetic measurements -> observers).
"""

from __future__ import annotations

from cosim.common.lazy import lazy_attributes

BUILTIN: dict[str, str] = {
    "open-loop-sp": "openloop", "open-loop-dmtp": "openloop", "ukf-dmtp-paper": "ukf_paper",
    "ukf-dmtp-full": "ukf_full", "open-loop-modal": "modal_kf", "modal-kf": "modal_kf",
}
"""Built-in observer names -> their module in this package (``@register`` checks the entry),
so that a scenario's observer names are validated without importing the filters."""

_PUBLIC = ("Estimate", "Observer", "ObserverInputs", "available", "create", "create_all", "register")
__all__ = ["BUILTIN", *_PUBLIC]

# the observer stack (filterpy, the pendulum kernels) loads on first use
__getattr__ = lazy_attributes(__name__, {name: "cosim.observers.base" for name in _PUBLIC})
