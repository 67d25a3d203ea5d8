"""The UKF observers' one-call compiled updates (paper_ukf_step, full_ukf_step in _filters.c)
against their Python updates, the reference (which run the UKF steps of cosim.observers.ukf,
themselves tested against filterpy)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.observers import create
from cosim.observers.ukf import CholeskyError
from tests.observers.test_modal_kf import FILL, SENSOR, TANK, _inputs

CASES = [("ukf-dmtp-paper", {}), ("ukf-dmtp-paper", {"reading": "smoothed", "holdoff_s": 0.3}),
         ("ukf-dmtp-paper", {"K": "calibrated", "nsub": 2, "kappa": 0.5}), ("ukf-dmtp-full", {}),
         ("ukf-dmtp-full", {"holdoff_s": 0.3, "K": "calibrated", "fusion": "conv21"}),
         ("ukf-dmtp-full", {"nsub": 3, "kappa": 0.5, "q": [0.05, 0.2]})]
IDS = ["paper", "paper-smoothed-holdoff", "paper-calibrated-nsub2-kappa", "full", "full-holdoff-calibrated-conv21",
       "full-nsub3-kappa-q"]


def _pair(name: str, options: dict):  # type: ignore[no-untyped-def]
    fast, ref = (create(name, tank=TANK, fill=FILL, sensor=SENSOR, options=options) for _ in range(2))
    if fast._compiled is None:
        pytest.skip("no C compiler: the compiled update is unavailable")
    ref._compiled = None
    return fast, ref


@pytest.mark.parametrize("name,options", CASES, ids=IDS)
def test_the_one_call_compiled_update_equals_the_python_update(name: str, options: dict) -> None:
    """A stream with clean, rejected and missing samples and roll: SP angle, loads, the
    nominal DMTP state and every extra to 1e-9 (relative; the two sum the sigma states' mean in
    a different order, last-bit differences that 900 recursive updates carry on); the saved
    states agree."""
    fast, ref = _pair(name, options)
    for k, inp in enumerate(_inputs(900)):
        if k % 53 == 7:  # rejected by the image pipeline
            inp = dataclasses.replace(inp, sensor_ok=False)
        elif k % 41 == 3:  # no sample this update
            inp = dataclasses.replace(inp, theta_surf_rad=None, theta_surf_raw_rad=None)
        inp = dataclasses.replace(inp, imu_roll_rate_radps=inp.imu_roll_rate_radps + 0.05 * math.sin(0.02 * k))
        a, b = fast.update(inp), ref.update(inp)
        got, want = np.array([a.theta_sp_rad, *a.loads]), np.array([b.theta_sp_rad, *b.loads])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max(), err_msg=f"update {k}")
        assert a.extra.keys() == b.extra.keys()
        for key in a.extra:
            assert a.extra[key] == pytest.approx(b.extra[key], rel=1e-9, abs=1e-12), (k, key)
    sa, sb = fast.state(), ref.state()
    np.testing.assert_allclose(sa["ukf"]["_P"], sb["ukf"]["_P"], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(sa["ukf"]["_x"], sb["ukf"]["_x"], rtol=1e-9, atol=1e-12)
    if name == "ukf-dmtp-paper":  # its nominal DMTP state
        np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-12)
        assert sa["theta"] == pytest.approx(sb["theta"], rel=1e-9)


@pytest.mark.parametrize("name", ["ukf-dmtp-paper", "ukf-dmtp-full"])
def test_a_diverging_compiled_update_raises_what_the_python_one_raises(name: str) -> None:
    fast, ref = _pair(name, {})
    good = _inputs(3)
    bad = dataclasses.replace(good[2], imu_ay_mps2=math.nan)
    for ob in (fast, ref):
        ob.update(good[0])
        ob.update(good[1])
    with pytest.raises(CholeskyError) as fe:
        fast.update(bad)
    with pytest.raises(CholeskyError) as re_:
        ref.update(bad)
    assert str(fe.value).split(":")[0] == str(re_.value).split(":")[0]
