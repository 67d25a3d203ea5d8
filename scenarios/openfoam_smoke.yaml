# About one second of the single lane change with the real CFD (OpenFOAM interFoam) as the
# liquid: coarse 40 mm staircase mesh of the default tank (~2.2k cells, the same cells per
# axis as 20 mm on the small section: ~2-3 wall s per simulated s on one core). Checks the
# whole chain end to end (case generation, lockstep stepping, loads into the FMU, the CFD
# free surface rendered for the float-board sensor). Needs OpenFOAM (Debian: apt-get install
# openfoam) and, when run as root, an unprivileged user for the solver (`slosh`, or
# $SLOSH_OPENFOAM_USER / fluid.run_as_user): OpenFOAM's systemCall refuses root.
name: openfoam_smoke
description: Smoke test - 1 s lane-change start, OpenFOAM interFoam liquid (40 mm cells), image sensing
stop_time_s: 1.0
seed: 1
tank: {fill: 0.5}
fluid:
  backend: openfoam
  cell_size_m: 0.04
  n_procs: 1
  timeout_s: 60
  write_interval_s: 0.5
  max_time_s: 2.0
  keep_case: false
manoeuvre:
  type: slc
  shape: cosine   # the path the shipped CFD truths and figures were made on (default: quintic)
  speed_kmh: 70
  offset_m: 3.5
  change_length_m: 45
  lead_in_m: 5
coupling:
  macro_step_s: 0.01
  mode: added-mass
sensing:
  rate_Hz: 50
  use_images: true
outputs:
  rate_Hz: 100
expect:
  max_path_error_m: {max: 0.5}
