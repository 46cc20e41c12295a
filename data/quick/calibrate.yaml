# PowderBed quick demo: calibrate mu_s and k so that the quick virtual experiments match the
# paper's measured angles. A demo of the machinery (small piles, coarse bisection, one seed), not
# a converged calibration: see data/paper/calibrate.yaml and docs/calibration.md.
#
#   powderbed calibrate data/quick/calibrate.yaml --out results/calibrate-quick
#
# Rerunning with the same --out reuses every stored evaluation (DIR/evaluations/NNNN.json).
description: >-
  Surrogate search (quadratic response surfaces refitted after every evaluation) over mu_s and k,
  starting from a 2 x 2 design plus the start point, on shrunken quick experiments.

experiments:
  repose:
    file: repose.yaml            # relative to this file
    # A 0.3 mm base is too small for five points on a low-friction pile's slope (it is two or
    # three diameters high): the demo reads the height angle atan(H / R), the lab's eq. (9).
    set: [base.diameter=0.3e-3, settle.max_time=0.02, settle.rest_window=0.5e-3,
          settle.rest_energy_per_particle=1.0e-15, extractor.angle=height]
  slip:
    file: slip.yaml
    set: [layer.thickness_diameters=2, layer.length_diameters=8, layer.width_diameters=8,
          settle.max_time=0.01, settle.rest_window=0.5e-3, onset.bisection.tolerance_deg=4,
          onset.bisection.hold_time=2.0e-3]

targets:
  repose: {angle_deg: 28.7, uncertainty_deg: 1.0}   # paper section 3, three repetitions
  slip: {angle_deg: 41.6, uncertainty_deg: 1.0}

parameters:
  sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}          # mu_s
  cohesion_energy_density: {lower: 0.0, upper: 2.0e5, start: 2.0e4}  # k, J/m3
  rolling_friction: {fixed: 0.15}                                   # mu_r, kept fixed

seeds: [1]
strategy: surrogate
grid: {points: [2, 2]}
search: {max_evaluations: 4, initial_grid: true, tolerance_rel: 0.04}
parallel: {evaluations: 2}
