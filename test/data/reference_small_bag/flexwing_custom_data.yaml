config: small-test
dt: '0.002'
flexwing_config: "name: small-test\nwing:\n  span: 0.9\n  chord: 0.1\n  elements:\
  \ 8\n  section:\n  - {EI_flap: 2.0672, EI_chord: 1125.5, GJ: 3.09, mass: 0.55, EA:\
  \ 11025000.0, GA_chord: null, GA_flap: null,\n    cg: 0.5, inertia: 0.0004, s: 0.0}\n\
  \  elastic_axis: 0.5\n  spar: {width: 0.035, thickness: 0.0015, youngs_modulus:\
  \ 210000000000.0, density: 7750.0}\n  point_masses:\n  - s: 1.0\n    mass: 0.062\n\
  \    chord_offset: 0.0\n    span_offset: 0.0\n    inertia: [0.000207, 1.0e-06, 0.000207]\n\
  \  root_alpha_deg: 3.0\n  gravity: [9.81, 0.0, 0.0]\n  damping: {modal_ratio: 0.01,\
  \ rayleigh: null}\n  rigid: false\naero: {density: 1.225, chordwise_panels: 2, spanwise_panels:\
  \ null, wake_length_chords: 4.0, mirror_root: false,\n  core_radius: 0.001, far_wake:\
  \ horseshoe, wake_merge_ratio: 0.25}\ntunnel: {speed: 14.0, schedule: null, settle_time:\
  \ 0.01}\ngust:\n  kind: one_minus_cosine\n  frequency_hz: 2.0\n  blade_amplitude_deg:\
  \ 5.0\n  coefficient: null\n  distance: 2.0\n  blade_chord: 0.3\n  blade_span: 2.0\n\
  \  blade_spacing: 0.6\n  blade_pivot: 0.25\n  finite_span: true\n  model: vortex\n\
  \  ramp_cycles: 0.0\n  length: 0.28\n  amplitude: 0.5\n  samples: []\n  servo: {bandwidth_hz:\
  \ 12.0, damping_ratio: 0.7, rate_limit_deg_s: 400.0, travel_deg: 7.0, linkage_gain:\
  \ 1.0,\n    backlash_deg: 0.0}\nsensors:\n  fbg:\n    stations: [0.1, 0.3, 0.5,\
  \ 0.7, 0.9]\n    faces: [flap]\n    rate_hz: 500.0\n    noise_pm: 1.0\n    resolution_pm:\
  \ 1.0\n    photoelastic: 0.22\n    grating_length: 0.01\n    temperature_offset:\
  \ 0.0\n    strain_range: 0.002\n    channels: 1\n    strain_field: linear\n    dropout_probability:\
  \ 0.0\n  adxl345:\n    station: 0.667\n    chord_offset: 0.0\n    range_g: 4\n \
  \   odr_hz: 400.0\n    full_resolution: true\n    noise_mg: [2.9, 2.9, 4.3]\n  \
  \  mount_rpy_deg: [0.0, 0.0, 0.0]\n    offset_mg: [0.0, 0.0, 0.0]\nsdt: {method:\
  \ curvature, output_stations: 10}\nrun:\n  duration: 0.04\n  dt: 0.002\n  seed:\
  \ 3\n  transport: inproc\n  realtime_factor: 0.0\n  blas_threads: 1\n  dds:\n  \
  \  domain_id: null\n    peers: []\n    interface: null\n    node_timeout: 30.0\n"
flexwing_version: 0.1.0
seed: '3'
transport: inproc
