# The nonlinear flutter boundary over the inputs the meng2021 reconstruction had to estimate (the
# paper's Table 1 did not survive; docs/meng2021.md gives each estimate and its derivation): a
# Latin hypercube over plausible ranges about each estimate. The spread of flutter_speed and
# flutter_frequency_hz is the boundary's uncertainty from those estimates.
#   flexwing campaign config/campaigns/flutter-uq.yaml --plots campaigns/flutter-uq/plots
name: flutter-uq
base: ../meng2021.yaml
analysis: flutter
args: {speeds: [14.0, 26.0], duration: 3.0}
sample:
  method: latin_hypercube
  n: 32
  seed: 1
  ranges:
    wing.chord: [0.095, 0.105]                  # estimate 0.10 m (from the 20 % deflection at 18 m/s)
    wing.section.mass: [0.50, 0.60]              # estimate 0.55 kg/m (spar + ribs and film)
    wing.section.inertia: [1.2e-4, 2.0e-4]       # calibrated 1.6e-4 kg m
    wing.damping.modal_ratio: [0.005, 0.02]      # estimate 0.01
outputs: [flutter_speed, flutter_frequency_hz, lco_amplitude]
