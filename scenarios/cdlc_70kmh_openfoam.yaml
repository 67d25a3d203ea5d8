# The seed's consecutive double lane change (Fig. 16a) at 70 km/h, default tank at 50 %, with
# the real CFD as the liquid: OpenFOAM interFoam on a 20 mm staircase section of the default
# tank (~8.8k cells). The float-board sensor sees rendered images of the CFD free surface
# (alpha = 0.5 iso-line); the observers run on it as in cdlc_70kmh.yaml. Cost measured on
# this 2-core machine: 256 s wall for the 25 s (one rank, six observers and image sensing on);
# n_procs: 2 is ~1.6x faster for the solver at this mesh (benchmarks/bench_openfoam.py).
# Restart data every second in the case folder (a kept temp dir slosh-openfoam-*; set
# fluid.case_dir to place it). Needs OpenFOAM (see scenarios/openfoam_smoke.yaml).
name: cdlc_70kmh_openfoam
description: Consecutive double lane change at 70 km/h, default tank 50 % water, OpenFOAM interFoam liquid, observers
stop_time_s: 25.0
seed: 1
tank:
  a_m: 1.24
  b_m: 0.90
  length_m: 11.0
  fill: 0.5
fluid:
  backend: openfoam
  cell_size_m: 0.02
  n_procs: 1
  timeout_s: 300
  write_interval_s: 1.0
  max_time_s: 26.0
  keep_case: true
manoeuvre:
  type: cdlc
  speed_kmh: 70
  offset_m: 3.5
  change_length_m: 45
  hold_length_m: 45
  return_length_m: 45
  gap_m: 100
  lead_in_m: 30
  shape: cosine   # the path the shipped CFD truths and figures were made on (default: quintic)
coupling:
  macro_step_s: 0.01
  mode: added-mass
sensing:
  rate_Hz: 100
  use_images: true
observer:
  rate_Hz: 100
  imu_noise_variance: 0.001
  run:
    - name: open-loop-sp
    - name: open-loop-dmtp
    - name: ukf-dmtp-paper
    - name: ukf-dmtp-full
    - name: open-loop-modal
    - name: modal-kf
outputs:
  checkpoint_every_s: 1.0
  surface_rate_Hz: 50   # the CFD free surface into timeseries.h5: the run is a truth file (data/truth/cdlc_70kmh_openfoam.h5)
expect:
  max_path_error_m: {max: 0.5}
  peak_LTR_trailer: {max: 0.9}
  # against this CFD (measured: 0.27, 0.32, 0.75, 0.81); the seed reports 0.259
  observer_modal-kf_Mx_ratio_to_open-loop-sp: {max: 0.4}
  observer_modal-kf_Mx_ratio_to_open-loop-modal: {max: 0.5}
  observer_ukf-dmtp-full_Mx_ratio_to_open-loop-sp: {max: 1.0}
  observer_ukf-dmtp-paper_Mx_ratio_to_open-loop-sp: {max: 1.0}
