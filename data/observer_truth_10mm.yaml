# Mesh check of the observers' headline truth (issue: observers against CFD): the one-way CDLC of
# observer_truth.yaml on 10 mm cells (4x the cells of the shipped 20 mm truth, ~8x the cost:
# about 90 min on one core). Scored like the 20 mm one; the README compares the two. Make it, then
# export it:
#   slosh-cosim dataset generate data/observer_truth_10mm.yaml --out data/observer_truth_10mm.h5
#   slosh-cosim dataset export data/observer_truth_10mm.h5 --out data/truth/10mm
# (the shipped data/truth/10mm/f50_cdlc.h5 was made from this spec under the dataset name
# cdlc_10mm: same case key a6c6b61798bce68e, 5319 s of interFoam on one core)
name: observer_truth_10mm
description: one-way OpenFOAM 10 mm truth run of the CDLC, default tank 50 % water (mesh check)
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.5]
rate_Hz: 100
surface_rate_Hz: 50
excitation:
  - {type: scenario, scenario: ../scenarios/cdlc_70kmh.yaml, name: cdlc}
fluid:
  backend: openfoam
  cell_size_m: 0.01
  n_procs: 1
  surface_every: 2
  timeout_s: 3600
  write_interval_s: 30.0
  max_time_s: 30
  keep_case: false
