"""The tractor-semitrailer vehicle FMU: C sources, variable table and build (see fmu/README.md).

Build with `python -m fmu.build` or `fmu.build.ensure_fmu()`.
"""
