"""The controller's linearised-SP force formula (the seed's "force calculating equations for
SP", Fig. 16f): the loads at an estimated SP angle, for every SP-angle observer and the runs'
SP-formula floor."""

from __future__ import annotations

import numpy as np

from cosim.pendulum import PendulumModel, SPParams, make_model
from cosim.pendulum.params import PendulumParams
from cosim.physics.tank import EllipticalTank


class SPLoads:
    """Loads of the controller's linearised SP at an estimated angle (the seed's "force
    calculating equations for SP", Fig. 16f).

    ``loads(theta, theta_rate, u)`` evaluates the generated linear-SP load kernel (which
    takes the bob acceleration from the SP's own equation of motion) at state
    ``[theta, theta_rate]`` with the conditioned inputs ``u``; the fixed mass is included,
    so at rest ``Fz = -m g``. (Evaluated as a zero-length step of a one-instance Stepper:
    the same kernel as ``PendulumModel.loads`` without its per-call array set-up.)
    """

    def __init__(self, tank: EllipticalTank, fill: float, params: PendulumParams | None = None) -> None:
        if params is not None and not isinstance(params, SPParams):
            raise TypeError(f"the SP force formula needs SP parameters, got {type(params).__name__}")
        model = make_model("linear-sp", tank, fill, params)
        assert isinstance(model, PendulumModel)
        self.model = model
        self.stepper = model.stepper()
        """The one-instance stepper the loads are evaluated with (its kernel and parameters)."""

    def loads(self, theta_rad: float, theta_rate_radps: float, u: np.ndarray) -> tuple[float, float, float]:
        self.stepper.x[0, 0], self.stepper.x[0, 1] = theta_rad, theta_rate_radps
        fy, fz, mx = self.stepper.step(u, u, 0.0, 1, with_loads=True)[0]
        return float(fy), float(fz), float(mx)

    def loads_many(self, theta_rad: np.ndarray, theta_rate_radps: np.ndarray, U: np.ndarray) -> np.ndarray:
        """:meth:`loads` of many samples at once: angles and rates (n,), inputs (n, 5) -> (n, 3)."""
        X = np.column_stack([theta_rad, theta_rate_radps])
        return self.model.kernels.accel_loads(self.model.p, X, np.asarray(U, float))[1]
