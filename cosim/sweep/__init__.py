"""Parameter sweeps: a base scenario plus axes, every case run with Dask (``slosh-cosim sweep``).

- :mod:`cosim.sweep.spec`: the sweep file, dotted-path overrides, case expansion, validation,
  content addresses.
- :mod:`cosim.sweep.runner`: runs the cases on a Dask LocalCluster or an existing scheduler,
  skipping finished ones; gathers one row per case.
- :mod:`cosim.sweep.report`: the summary table (CSV) and the plot of metrics over the axes.
"""

from cosim.sweep.runner import SweepResult, run_sweep
from cosim.sweep.spec import Case, SweepError, SweepFile, expand_sweep, load_sweep

__all__ = ["Case", "SweepError", "SweepFile", "SweepResult", "expand_sweep", "load_sweep", "run_sweep"]
