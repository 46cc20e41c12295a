# PowderBed: the paper's calibration (section 3) of mu_s and k against the measured angle of
# repose (28.7 deg) and slipping angle (41.6 deg), started far from the paper's result
# (mu_s 0.7, k 9e4 J/m3) at mu_s 0.3, k 2e4. Each evaluation runs both paper presets for each seed
# (about 3.2 min per seed on 2 cores); use --parallel, or several machines with mpirun.
#
#   powderbed calibrate data/paper/calibrate.yaml --out results/calibrate-paper
#
# k's upper bound is 4e5 J/m3, twice the issue's default: with k up to 2e5 the two targets cannot
# both be met (one seed: 13 evaluations, 32 min). With 4e5 and two seeds, measured 2026-12-15:
# 11 evaluations, mu_s 0.100 +- 0.051 (at its lower bound), k 2.25e5 +- 6.5e3 J/m3, repose +1.9 %,
# slip +3.5 % (docs/calibration.md, "The paper calibration").
description: >-
  Surrogate search over the paper's bounds from a 3 x 3 design (as the paper's grid) plus the far
  start point; two seeds per evaluation give the replicate spread.

experiments:
  # The repose angle is read as the lab read it, atan(H / R) (the paper's eq. 9): at the
  # low-friction, cohesionless corner of the bounds the 0.6 mm pile is too flat for the five-point
  # fit, and an angle that cannot be read would stop the calibration.
  repose: {file: repose.yaml, set: [extractor.angle=height]}   # data/paper/repose.yaml
  slip: {file: slip.yaml}

targets:
  repose: {angle_deg: 28.7, uncertainty_deg: 1.0}
  slip: {angle_deg: 41.6, uncertainty_deg: 1.0}

parameters:
  sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}
  cohesion_energy_density: {lower: 0.0, upper: 4.0e5, start: 2.0e4}
  rolling_friction: {fixed: 0.15}

seeds: [1, 2]
strategy: surrogate
grid: {points: [3, 3]}
search: {max_evaluations: 12, initial_grid: true, tolerance_rel: 0.04}
nlopt: {algorithm: LN_BOBYQA, xtol_rel: 1.0e-3, ftol_abs: 1.0e-6}   # for strategy: nlopt
parallel: {evaluations: 1}
