"""The vehicle stage: the tractor-semitrailer FMU as the coordinator steps it
(:mod:`~cosim.vehicle.stage`), the map from the coordinator's roles to an FMU's variables
(:mod:`~cosim.vehicle.variable_map`), and the driver that follows a reference path
(:mod:`~cosim.vehicle.driver`). The FMU itself is :mod:`cosim.fmu`."""
