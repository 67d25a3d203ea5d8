"""Parameter sweeps: a base scenario plus axes, every case run with Dask (``slosh-cosim sweep``).

- :mod:`cosim.sweep.spec`: the sweep file, dotted-path overrides, case expansion, validation,
  content addresses.
- :mod:`cosim.sweep.runner`: runs the cases on a Dask LocalCluster or an existing scheduler,
  skipping finished ones; gathers one row per case.
- :mod:`cosim.sweep.report`: the summary table (CSV) and the plot of metrics over the axes.
"""

from __future__ import annotations

from cosim.common.lazy import lazy_attributes

_WHERE = {"SweepResult": "cosim.sweep.runner", "run_sweep": "cosim.sweep.runner", "Case": "cosim.sweep.spec",
          "SweepError": "cosim.sweep.spec", "SweepFile": "cosim.sweep.spec", "expand_sweep": "cosim.sweep.spec",
          "load_sweep": "cosim.sweep.spec"}
__all__ = sorted(_WHERE)

__getattr__ = lazy_attributes(__name__, _WHERE)  # loaded on first use: the CLI's parser imports none of it
