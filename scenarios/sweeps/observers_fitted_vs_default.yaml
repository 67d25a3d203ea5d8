# Observers against OpenFOAM truth: models fitted to the shipped CFD datasets vs the
# linear-theory defaults, same run otherwise (2 cases, ~2 x 60-90 s on two workers).
#   slosh-cosim sweep scenarios/sweeps/observers_fitted_vs_default.yaml
name: observers_fitted_vs_default
description: CDLC 70 km/h against OpenFOAM (40 mm) - observers with fitted vs default models
base: ../cdlc_70kmh_openfoam_fitted.yaml
set:
  expect: {}
cases:
  - {observer.model_params_files: {dmtp: ../data/fits/no1_step/dmtp/fill_50.yaml, linear-sp: ../data/fits/no1_step/sp/fill_50.yaml}}
  - {observer.model_params_files: {}}
metrics: [observer_open-loop-sp_Mx_error_Nm, observer_open-loop-dmtp_Mx_error_Nm, observer_ukf-dmtp-paper_Mx_error_Nm,
          observer_ukf-dmtp-full_Mx_error_Nm, observer_floor_Mx_error_Nm, observer_ukf-dmtp-full_Mx_ratio_to_open-loop-sp]
plot: {x: observer.model_params_files}
