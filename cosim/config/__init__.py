"""Configuration: the YAML scenario as typed, checked data (:mod:`~cosim.config.scenario`)
and the names of every signal and metric a run can produce (:mod:`~cosim.config.signals`),
known before t = 0."""
