# One-way CFD truth for the observers (issue: observers against CFD): the tank kinematics of
# five vehicle runs (the vehicle carries the embedded DMTP liquid) imposed on OpenFOAM
# interFoam, 20 mm cells, default tank at 50 %; loads at 100 Hz and the free-surface polyline
# (alpha = 0.5 iso-line) at 50 Hz. SLC, DLC, left cornering and the step steer are the tuning
# cases; the CDLC is the headline and is never tuned on. Make it, then export one truth file
# per case (the layout of cosim/observe/truth.py, scored by slosh-cosim observe):
#   slosh-cosim dataset generate data/observer_truth.yaml --out data/observer_truth.h5
#   slosh-cosim dataset export data/observer_truth.h5 --out data/truth
name: observer_truth
description: one-way OpenFOAM 20 mm truth runs of vehicle manoeuvres, default tank 50 % water
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.5]
rate_Hz: 100
surface_rate_Hz: 50
excitation:
  - {type: scenario, scenario: ../scenarios/slc.yaml}
  - {type: scenario, scenario: ../scenarios/dlc.yaml}
  - {type: scenario, scenario: ../scenarios/left_corner.yaml}
  - {type: scenario, scenario: ../scenarios/step_steer.yaml}
  - {type: scenario, scenario: ../scenarios/cdlc_70kmh.yaml, name: cdlc}
fluid:
  backend: openfoam
  cell_size_m: 0.02
  n_procs: 1
  surface_every: 2
  timeout_s: 600
  write_interval_s: 30.0
  max_time_s: 30
  keep_case: false
