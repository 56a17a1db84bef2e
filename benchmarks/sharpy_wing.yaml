# SHARPy's flexible cantilever, as issue 12 times it against SHARPy 2.4 (benchmarks/bench_sharpy.py):
# the meng2021 wing (config/meng2021.yaml, whose comments give the derivation of every number kept)
# with the issue's numbers: 32 elements, GA 3.544e6 N in both shear directions (not rigid), GJ 3.103,
# EI 2.067 / 1125.5, 0.5569 kg/m, a 62 g tip mass, a 10-chord wake, 14 m/s, 3 deg root angle of attack,
# gravity along the span. dt = (c / M) / V, the panel-matched step: the bench sets run.dt and
# aero.chordwise_panels together (4 and 8 panels); the value here is the 4-panel one.
name: sharpy-cantilever
wing:
  # estimate: a cantilever with the spar's EI and a 62 g tip mass has its first bending mode near 1 Hz
  # for L ~ 0.9 m with ~0.55 kg/m: f1 ~ sqrt(3 EI / ((0.236 m L + M_tip) L^3)) / 2 pi = 1.1 Hz.
  span: 0.9
  # estimate: 20 % span tip deflection at 18 m/s, 3 deg needs a running lift of ~4.5 N/m
  # (w L^4 / 8 EI = 0.18 m), i.e. q c CL_alpha alpha with CL_alpha ~ 4.5 /rad -> c ~ 0.1 m.
  chord: 0.10
  elastic_axis: 0.5            # given: the spar lies on the half-chord line
  elements: 32
  spar: {width: 0.035, thickness: 0.0015, youngs_modulus: 2.10e+11, density: 7750.0}   # given
  section:
    EA: 1.1025e+7              # E b h = 210e9 * 0.035 * 0.0015 N (given spar)
    GA_chord: 3.544e+6
    GA_flap: 3.544e+6
    GJ: 3.103                  # G J, G = E / 2(1 + 0.3), J = b h^3 / 3 (1 - 0.63 h / b) (thin strip)
    EI_flap: 2.067             # E b h^3 / 12 (about the chord line)
    EI_chord: 1125.5           # E h b^3 / 12 (in-plane)
    # estimate: spar 0.407 kg/m (rho b h) + ribs and film ~0.14 kg/m
    mass: 0.5569
    cg: 0.5                    # estimate: symmetric ribs, mass centre on the spar
    # calibrated (docs/meng2021.md): spar rho b^3 h / 12 = 4.2e-5 kg m plus ribs and film, 0.143 kg/m
    # spread over the 0.1 m chord (radius of gyration ~ c / sqrt(12)): 1.2e-4 -> 1.6e-4 kg m. With it
    # the flutter speed about the undeformed wing is 31.2 m/s (time domain, alpha 0, no gravity) and
    # 30.5 m/s (5-mode eigenvalues), the paper's linear 31 m/s (its 14.2 Hz is not matched: ours 10-12 Hz)
    inertia: 1.6e-4
  point_masses:
    # given: 200 mm, 62 g aluminium bar; estimate: mounted chordwise, centred on the spar, so its
    # inertia about the span axis is m l^2 / 12 = 2.07e-4 kg m^2 (Iyy, about its own long axis: ~0).
    - {s: 1.0, mass: 0.062, chord_offset: 0.0, inertia: [2.07e-4, 1.0e-6, 2.07e-4]}
  root_alpha_deg: 3.0          # given
  gravity: [9.81, 0.0, 0.0]    # given: hung vertically, root at the top, gravity toward the tip
  damping: {modal_ratio: 0.01} # estimate: typical of a bolted steel-strip model
aero:
  density: 1.225
  chordwise_panels: 4
  spanwise_panels: null        # one strip per beam element (the paper's mapping)
  wake_length_chords: 10
  mirror_root: false           # estimate: the root sits on the suspension, not on a wall
tunnel:
  speed: 14.0                  # given: the gust test speed
  settle_time: 1.0
gust:
  kind: sinusoidal
  frequency_hz: 2.0            # given: 1, 2 and 3 Hz were tested
  blade_amplitude_deg: 5.0     # estimate within the given +-7 deg travel
  coefficient: null            # null: A_g from the rig's blade model (docs/rig.md)
  distance: 2.0                # given
  blade_chord: 0.3             # given
  blade_span: 2.0              # given
  blade_spacing: 0.6           # given
  servo: {bandwidth_hz: 12.0, damping_ratio: 0.7, rate_limit_deg_s: 400.0, travel_deg: 7.0}
sensors:
  fbg:
    stations: [0.1, 0.3, 0.5, 0.7, 0.9]   # given: the reported curvature stations
    faces: [flap]
    rate_hz: 500.0             # estimate: a typical static/dynamic interrogator rate
    noise_pm: 1.0              # estimate
    resolution_pm: 1.0         # estimate
  adxl345: {station: 0.667, range_g: 4, odr_hz: 400.0, full_resolution: true}
sdt: {method: curvature, output_stations: 20}
run: {duration: 10.0, dt: 0.00178571428571428571, seed: 0, transport: inproc, realtime_factor: 0.0}
