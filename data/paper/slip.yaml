# PowderBed paper preset: the slipping angle (paper section 3), "a thin layer of powder was spread on
# a flat surface which was slowly tilted until the powder started slipping uniformly". A layer of
# the paper's powder, 4 mean diameters thick (nominal; about 3.6 as settled), on a periodic 16 x 16
# mean-diameter plate whose contact layer is glued (about 180 of 813 particles, a rough plate of
# the powder itself), tilted at 125 deg/s through the slip. About 80 s on one core.
#
#   powderbed slip data/paper/slip.yaml --out results/slip-paper [--set seed=2]
#
# The choices and the criterion come from the study in docs/virtual-experiments.md
# (calibration/scripts/slip_study.py), which also checks them against LIGGGHTS 3.8
# (bench/liggghts/slip/compare_ramp.py).
description: >-
  A layer of the paper's powder, 4 mean diameters thick on a periodic 16 x 16 mean-diameter
  plate, settled; the particles touching the plate are glued to it; gravity is then tilted about y
  until the layer slips as a whole.

materials:
  powder:
    density: 9187
    youngs_modulus: 0.2e9
    poisson_ratio: 0.3
    restitution: 0.7
    sliding_friction: 0.7
    rolling_friction: 0.15
    cohesion_energy_density: 9.0e4
    cohesion_model: sjkr

powder:
  material: powder
  diameters: [13.0e-6, 21.0e-6, 28.0e-6, 42.0e-6]
  number_fractions: [0.2, 0.2, 0.5, 0.1]

timestep: 4.0e-8
seed: 1

# The plate: of the powder's material (the paper's walls had the powder's properties), its contact
# layer of powder glued in place (smooth: the bare plate).
plate:
  material: powder
  surface: glued_layer

layer:
  thickness_diameters: 4      # nominal, at a settled solid fraction of bulk_packing
  length_diameters: 16        # along x (down-slope), periodic
  width_diameters: 16         # along y (the tilt axis), periodic
  periodic: [true, true]
  packing: 0.30               # of the inserted cloud
  bulk_packing: 0.55
  gap_diameters: 0.5

settle:
  rest_energy_per_particle: 1.0e-16
  rest_window: 1.0e-3
  max_time: 0.05

onset:
  check_interval: 2.0e-5
  uniform_slip:                # the slipping angle: the tilt at which the layer slips as a whole
    rate_deg_per_s: 125
    approach_rate_deg_per_s: 2000  # a fast ramp finds the slip first; the slow one starts
    approach_margin_deg: 5         # this far below it, from the fast ramp's state there
    start_deg: 0
    max_deg: 90
    velocity: median           # the layer's down-slope velocity that half its mass exceeds ...
    velocity_threshold: 1.0e-3 # m/s: above it for at least ...
    velocity_window: 1.0e-3    # ... this long and until
    moved_fraction: 0.5        # this mass fraction of the layer has moved
    distance_diameters: 1.0    # one mean diameter down-slope
  creep_onset:                 # reported beside it: bisection over static inclinations
    enabled: true
    low_deg: 0
    high_deg: 90
    tolerance_deg: 0.5
    trial_rate_deg_per_s: 0    # 0: each trial's tilt is applied at once
    hold_time: 5.0e-3
    slip_distance_diameters: 0.5
