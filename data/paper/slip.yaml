# PowderBed paper preset: slipping angle (paper section 3) of a thin layer of the paper's powder,
# 4 mean diameters thick (nominal; 3.5 as settled), on a periodic 16 x 16 mean-diameter plate of the
# powder's material (about 810 particles), by bisection over static inclinations to 0.35 deg.
# 84 s on 2 cores (measured alone; 813 particles run on one thread).
#
#   powderbed slip data/paper/slip.yaml --out results/slip-paper [--set seed=2]
#
# Sizes chosen by the convergence study in docs/virtual-experiments.md
# (calibration/scripts/convergence_study.py). At the paper's set this preset reads about 28 deg, not
# the paper's 41.6: LIGGGHTS 3.8 on the identical settled layer moves the same way
# (bench/liggghts/slip/), so the difference is not in the contact laws; the doc says where it is.
description: >-
  A layer of the paper's powder, 4 mean diameters thick on a periodic 16 x 16 mean-diameter
  plate, settled flat; gravity is then tilted about y to trial angles (bisection, 0.35 deg).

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

# The plate: of the powder's material (the paper's walls had the powder's properties).
plate:
  material: powder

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
  method: bisection
  slip_distance_diameters: 0.5
  check_interval: 2.0e-5
  bisection:
    low_deg: 0
    high_deg: 90
    tolerance_deg: 0.5
    trial_rate_deg_per_s: 0      # 0: each trial's tilt is applied at once
    hold_time: 5.0e-3
