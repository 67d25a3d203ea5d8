"""CFD (or any backend's) excitation datasets: spec files, generation, the HDF5 store."""
