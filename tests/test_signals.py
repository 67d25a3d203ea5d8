"""Stages name the values they record; the signal tables fix the column order."""

from __future__ import annotations

import pytest

from cosim.config.signals import COORDINATOR_SIGNALS, OBSERVER_SIGNALS, in_table_order


def test_values_come_out_in_the_table_order_whatever_order_they_are_given_in() -> None:
    values = {"Mx_Nm": 4.0, "theta_sp_rad": 1.0, "Fz_N": 3.0, "Fy_N": 2.0}
    assert in_table_order(OBSERVER_SIGNALS, values, "observer x") == [1.0, 2.0, 3.0, 4.0]


def test_a_missing_or_an_unknown_value_is_refused_with_the_stage_named() -> None:
    with pytest.raises(ValueError, match="observer x: no value for signal 'Fz_N'"):
        in_table_order(OBSERVER_SIGNALS, {"Mx_Nm": 4.0, "theta_sp_rad": 1.0, "Fy_N": 2.0}, "observer x")
    values = {n: 0.0 for n, _, _ in COORDINATOR_SIGNALS} | {"liquid_Mz_Nm": 1.0}
    with pytest.raises(ValueError, match=r"coordinator: values for signals not in its table: \['liquid_Mz_Nm'\]"):
        in_table_order(COORDINATOR_SIGNALS, values, "coordinator")
