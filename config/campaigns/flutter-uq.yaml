# The nonlinear flutter boundary over the inputs the meng2021 reconstruction had to estimate (the
# paper's Table 1 did not survive): a Latin hypercube of 64 cases over the range of each estimate.
# docs/meng2021.md ("The estimated inputs and their ranges") gives each range and its reason; the
# spread of flutter_speed and flutter_frequency_hz is the boundary's uncertainty from them, and
# docs/reproduction.md reports its median, 5-95 % band and rank correlations.
#   flexwing campaign config/campaigns/flutter-uq.yaml --out campaigns/flutter-uq --plots campaigns/flutter-uq/plots
#   python -m flexwing_ros.campaign.uq campaigns/flutter-uq      # the band and the sensitivities
name: flutter-uq
base: ../meng2021.yaml
analysis: flutter
# strongly coupled (3 sub-iterations) at dt = 1 ms: within 0.1 m/s of the dt -> 0 limit on the
# reconstruction (analyze flutter --converged); the paper's scheme (loose, 2 ms) sits 0.6 m/s higher
args: {speeds: [14.0, 26.0], duration: 3.0, dt: 0.001, subiterations: 3}
sample:
  method: latin_hypercube
  n: 64
  seed: 1
  ranges:
    wing.span: [0.85, 0.95]                      # estimate 0.9 m: first bending 1.22-0.99 Hz, "near 1 Hz"
    wing.chord: [0.095, 0.105]                   # estimate 0.10 m: 20-22 % tip deflection at 18 m/s
    wing.section.mass: [0.50, 0.60]              # estimate 0.55 kg/m: spar 0.407 + ribs and film 0.09-0.19
    wing.section.inertia: [1.1e-4, 2.2e-4]       # estimate 1.6e-4 kg m: rib and film mass nearer or farther from the spar
    wing.section.GJ: [2.9, 3.6]                  # thin-strip 3.09 N m^2: G 77-81 GPa, up to +15 % from the rib clamps
    wing.point_masses.0.mass: [0.062, 0.075]     # given bar 62 g, plus up to 13 g of clamp and screws
    wing.point_masses.0.inertia.0: [2.0e-4, 2.4e-4]   # m l^2 / 12 = 2.07e-4 kg m^2, bar up to 20 mm off the spar
    wing.damping.modal_ratio: [0.005, 0.02]      # estimate 0.01: bolted steel-strip models 0.5-2 %
outputs: [flutter_speed, flutter_frequency_hz, lco_amplitude]
