# The seed's consecutive double lane change (Fig. 16a): two double lane changes 100 m apart,
# each a 45 m change, 45 m hold and 45 m change back, at 70 km/h; default tank at 50 %.
# The liquid is the embedded DMTP. The observers use the geometry-based DMTP / SP defaults;
# the "true" liquid differs from them on purpose (5 % higher frequencies, 2/3 of the damping),
# because observing a model with itself proves nothing. Against CFD truth (OpenFOAM, the same
# manoeuvre) the observers are scored by `slosh-cosim observe data/truth/f50_cdlc.h5` and by
# scenarios/cdlc_70kmh_openfoam.yaml.
name: cdlc_70kmh
description: Consecutive double lane change at 70 km/h, default tank 50 % water, DMTP liquid, observers
stop_time_s: 25.0
seed: 1
tank:
  a_m: 1.24
  b_m: 0.90
  length_m: 11.0
  fill: 0.5
fluid:
  backend: dmtp
  frequency_scale: 1.05
  damping_scale: 0.67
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
  use_images: true   # the mission's chain: rendered images -> edges -> float board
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
expect:
  max_path_error_m: {max: 0.5}
  peak_LTR_trailer: {max: 0.9}
  observer_ukf-dmtp-full_Mx_ratio_to_open-loop-sp: {max: 1.0}
  observer_ukf-dmtp-paper_Mx_ratio_to_open-loop-sp: {max: 1.0}
  observer_modal-kf_Mx_ratio_to_open-loop-sp: {max: 1.0}
