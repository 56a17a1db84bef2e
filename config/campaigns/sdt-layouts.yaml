# Which FBG layout should the test use? Grating count and placement x interrogator noise x 8 seeds
# of the noise, each case the tunnel test with the SDT against the truth: the table of tip RMS
# errors (results.parquet, grouped by layout and noise) tells which layout to choose.
#   flexwing campaign config/campaigns/sdt-layouts.yaml --plots campaigns/sdt-layouts/plots
name: sdt-layouts
base: ../meng2021.yaml
analysis: compare
args: {duration: 4.0}
grid:
  sensors.fbg.stations:
    - [0.1, 0.5, 0.9]                  # three gratings
    - [0.1, 0.3, 0.5, 0.7, 0.9]        # the paper's five
    - [0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95]   # seven, root to tip
  sensors.fbg.noise_pm: [1.0, 5.0]
  run.seed: [1, 2, 3, 4, 5, 6, 7, 8]
outputs: [tip_rms_error, tip_max_error, tip_rms_error_fraction_of_peak]
