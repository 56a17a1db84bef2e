# Can the reconstruction meet both of the paper's linear flutter results, 31 m/s (+-5 %) and
# 14.2 Hz (+-10 %)? The eigenvalue flutter analysis about the undeformed wing over the torsional
# stiffness GJ and the tip bar's inertia about the span axis, the two inputs that set the torsion
# mode (docs/meng2021.md, "Both linear targets").
#   flexwing campaign config/campaigns/linear-targets.yaml --out campaigns/linear-targets
name: linear-targets
base: ../meng2021.yaml
analysis: flutter-linear
args: {speeds: [10.0, 60.0]}
grid:
  wing.section.GJ: [2.9, 3.1, 3.4, 3.7, 4.0, 4.5, 5.0, 6.0]
  wing.point_masses.0.inertia.0: [0.5e-4, 1.0e-4, 1.5e-4, 2.07e-4, 2.5e-4]
outputs: [flutter_speed, flutter_frequency_hz]
