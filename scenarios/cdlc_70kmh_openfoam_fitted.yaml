# The consecutive double lane change against OpenFOAM (as cdlc_70kmh_openfoam.yaml) on the
# 40 mm mesh of the shipped CFD datasets, with the observers' models FITTED to those datasets
# (data/fits/no1_step: DMTP for the UKFs and the open-loop DMTP, the fitted SP as the
# controller's linearised SP) instead of the linear-theory defaults. The sweep
# scenarios/sweeps/observers_fitted_vs_default.yaml runs it beside the defaults. ~2 wall s per
# simulated s on one core. Needs OpenFOAM (see scenarios/openfoam_smoke.yaml).
name: cdlc_70kmh_openfoam_fitted
description: CDLC 70 km/h, default tank 50 %, OpenFOAM 40 mm liquid, observers with models fitted to the CFD datasets
stop_time_s: 25.0
seed: 1
tank:
  a_m: 1.24
  b_m: 0.90
  length_m: 11.0
  fill: 0.5
fluid:
  backend: openfoam
  cell_size_m: 0.04
  n_procs: 1
  timeout_s: 300
  write_interval_s: 1.0
  max_time_s: 26.0
  keep_case: false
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
  model_params_files:
    dmtp: ../data/fits/no1_step/dmtp/fill_50.yaml
    linear-sp: ../data/fits/no1_step/sp/fill_50.yaml
  run:
    - name: open-loop-sp
    - name: open-loop-dmtp
    - name: ukf-dmtp-paper
    - name: ukf-dmtp-full
expect:
  max_path_error_m: {max: 0.5}
  peak_LTR_trailer: {max: 0.9}
