"""What reads a run's recorded results: metrics, the report and its plots, the HTML report,
JUnit output and spectra. Nothing here steps a simulation."""
