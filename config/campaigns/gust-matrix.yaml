# The paper's gust test matrix: three tunnel speeds x the three gust frequencies it tested, each
# case the full tunnel test (node graph, rig, SDT) compared with the structural truth.
#   flexwing campaign config/campaigns/gust-matrix.yaml --plots campaigns/gust-matrix/plots
name: gust-matrix
base: ../meng2021.yaml
analysis: compare                 # run the tunnel test, then compare the SDT with the truth
args: {duration: 6.0}             # flexwing run --duration 6
grid:
  tunnel.speed: [10.0, 12.0, 14.0]
  gust.frequency_hz: [1.0, 2.0, 3.0]
outputs: [tip_oscillation_amplitude, tip_peak_truth, tip_rms_error, tip_rms_error_fraction_of_peak, phase_lag]
keep_bags: false
