"""Error metrics of observer estimates against a truth (seed Fig. 16g).

The seed's time-averaged error: the value at each time is the mean of all previous
absolute errors, ``e_bar(t_k) = (1 / (k + 1)) sum_{j <= k} |est_j - truth_j|``; its final
value is the mean absolute error over the whole run. Ratios are taken between final values.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

LOAD_NAMES = ("Fy", "Fz", "Mx")
"""Load channels, in the order of ``Estimate.loads``: Fy [N], Fz [N], Mx [N m]."""


def running_mean_abs_error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Fig. 16g curve: mean of |estimate - truth| over all samples up to each one (n,)."""
    e = np.abs(np.asarray(estimate, float) - np.asarray(truth, float))
    return np.cumsum(e) / np.arange(1, e.size + 1)


def time_averaged_error(estimate: np.ndarray, truth: np.ndarray) -> float:
    """Final value of the Fig. 16g curve: the mean absolute error over the run."""
    return float(np.mean(np.abs(np.asarray(estimate, float) - np.asarray(truth, float))))


def load_errors(loads: np.ndarray, truth_loads: np.ndarray) -> dict[str, float]:
    """Time-averaged error of each load channel (loads (n, 3)), keys ``Fy_N``, ``Fz_N``, ``Mx_Nm``."""
    units = ("N", "N", "Nm")
    return {f"{n}_{u}": time_averaged_error(loads[:, i], truth_loads[:, i])
            for i, (n, u) in enumerate(zip(LOAD_NAMES, units, strict=True))}


def observer_metrics(theta: np.ndarray, loads: np.ndarray, truth_theta: np.ndarray,
                     truth_loads: np.ndarray) -> dict[str, float]:
    """Time-averaged errors of one observer: the loads and the SP angle [rad]."""
    out = load_errors(loads, truth_loads)
    out["theta_sp_rad"] = time_averaged_error(theta, truth_theta)
    return out


def with_ratios(per_observer: Mapping[str, dict[str, float]],
                baselines: tuple[str, ...] = ("open-loop-sp", "open-loop-dmtp"),
                key: str = "Mx_Nm") -> dict[str, dict[str, float]]:
    """Add ``<key>_ratio_to_<baseline>`` for each baseline present (final-value ratios)."""
    out = {name: dict(m) for name, m in per_observer.items()}
    for base in baselines:
        if base not in per_observer:
            continue
        ref = per_observer[base][key]
        for m in out.values():
            m[f"{key}_ratio_to_{base}"] = m[key] / ref if ref > 0 else float("nan")
    return out
