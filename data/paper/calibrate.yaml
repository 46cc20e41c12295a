# PowderBed: the paper's calibration (section 3) of mu_s and k against the measured angle of
# repose (28.7 deg) and slipping angle (41.6 deg), started far from the paper's result
# (mu_s 0.7, k 9e4 J/m3) at mu_s 0.3, k 2e4, within the paper's bounds. Each evaluation runs both
# paper presets for each seed, the two seeds at once on 2 cores (a few minutes an evaluation);
# several machines: mpirun.
#
#   powderbed calibrate data/paper/calibrate.yaml --out results/calibrate-paper
#
# The measured result is in docs/calibration.md.
description: >-
  Newton search from the far start: the start point and one step along each parameter, then
  Newton steps on a local linear model of both angles; two seeds per evaluation.

experiments:
  # The angle of repose by the paper's five-point fit (a pile too flat for it is unmeasurable, a
  # poor point for the search); the slipping angle as the paper defines it, without the creep
  # onset that `powderbed slip` reports beside it.
  repose: {file: repose.yaml}                                    # data/paper/repose.yaml
  slip: {file: slip.yaml, set: [onset.creep_onset.enabled=false]}  # data/paper/slip.yaml

targets:
  repose: {angle_deg: 28.7, uncertainty_deg: 1.0}
  slip: {angle_deg: 41.6, uncertainty_deg: 1.0}

parameters:
  sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}
  cohesion_energy_density: {lower: 0.0, upper: 2.0e5, start: 2.0e4}
  rolling_friction: {fixed: 0.15}

seeds: [1, 2]
strategy: newton
search: {max_evaluations: 6, tolerance_rel: 0.04, step: 0.2, trust: 0.5}
parallel: {evaluations: 2}
