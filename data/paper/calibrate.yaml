# PowderBed: the paper's calibration (section 3) of mu_s and k against the measured angle of
# repose (28.7 deg) and slipping angle (41.6 deg), started far from the paper's result
# (mu_s 0.7, k 9e4 J/m3) at mu_s 0.3, k 2e4. Expensive: every evaluation runs both paper-size
# experiments for each seed (hours on a workstation); use several machines or --parallel.
#
#   powderbed calibrate data/paper/calibrate.yaml --out results/calibrate-paper
description: >-
  Surrogate search over the paper's bounds from a 3 x 3 design (as the paper's grid) plus the far
  start point; two seeds per evaluation give the replicate spread.

experiments:
  repose: {file: repose.yaml}   # data/paper/repose.yaml (the experiments' paper presets)
  slip: {file: slip.yaml}

targets:
  repose: {angle_deg: 28.7, uncertainty_deg: 1.0}
  slip: {angle_deg: 41.6, uncertainty_deg: 1.0}

parameters:
  sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}
  cohesion_energy_density: {lower: 0.0, upper: 2.0e5, start: 2.0e4}
  rolling_friction: {fixed: 0.15}

seeds: [1, 2]
strategy: surrogate
grid: {points: [3, 3]}
search: {max_evaluations: 12, initial_grid: true, tolerance_rel: 0.04}
nlopt: {algorithm: LN_BOBYQA, xtol_rel: 1.0e-3, ftol_abs: 1.0e-6}   # for strategy: nlopt
parallel: {evaluations: 1}
