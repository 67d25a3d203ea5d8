"""The run core: the coordinator that steps the vehicle, the fluid and the observation chain
in lockstep (:mod:`~cosim.run.coordinator`), the manoeuvre it hands the driver, the stages run
in their own processes, the recorder (:mod:`~cosim.run.record`) and checkpoints."""
