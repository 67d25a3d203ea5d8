"""Parameter sweeps: a base scenario plus axes, every case run with Dask (``slosh-cosim sweep``).

- :mod:`cosim.sweep.spec`: the sweep file, dotted-path overrides, case expansion, validation,
  content addresses.
- :mod:`cosim.sweep.runner`: runs the cases on a Dask LocalCluster or an existing scheduler,
  skipping finished ones; gathers one row per case.
- :mod:`cosim.sweep.report`: the summary table (CSV) and the plot of metrics over the axes.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {"SweepResult": "cosim.sweep.runner", "run_sweep": "cosim.sweep.runner", "Case": "cosim.sweep.spec",
          "SweepError": "cosim.sweep.spec", "SweepFile": "cosim.sweep.spec", "expand_sweep": "cosim.sweep.spec",
          "load_sweep": "cosim.sweep.spec"}
__all__ = sorted(_WHERE)

def __getattr__(name: str) -> Any:
    # loaded on first use, so that building the CLI's parser imports none of it
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value

