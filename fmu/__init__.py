"""The tractor-semitrailer vehicle FMU: C sources, variable table and build (see fmu/README.md).

Build with `python -m cosim.fmu.build` or `cosim.fmu.build.ensure_fmu()`.
"""
