# PowderBed quick demo: calibrate mu_s and k so that the quick virtual experiments match the
# paper's measured angles, from the paper calibration's far start (mu_s 0.3, k 2e4 J/m3). A demo
# of the machinery on small experiments and one seed (a few minutes), not a converged calibration:
# see data/paper/calibrate.yaml and docs/calibration.md. The summary and the report say whether
# it met its tolerance.
#
#   powderbed calibrate data/quick/calibrate.yaml --out results/calibrate-quick
#
# Rerunning with the same --out reuses every stored evaluation (DIR/evaluations/NNNN.json).
description: >-
  Newton search over mu_s and k from the far start, on the quick experiments (a 0.4 mm pile read
  by the five-point fit, a 10 x 10 mean-diameter slip layer on a glued plate).

experiments:
  repose:
    file: repose.yaml            # relative to this file
    set: [settle.max_time=0.04]
  slip:
    file: slip.yaml
    set: [onset.creep_onset.enabled=false]

targets:
  repose: {angle_deg: 28.7, uncertainty_deg: 1.0}   # paper section 3, three repetitions
  slip: {angle_deg: 41.6, uncertainty_deg: 1.0}

parameters:
  sliding_friction: {lower: 0.1, upper: 1.0, start: 0.3}          # mu_s
  cohesion_energy_density: {lower: 0.0, upper: 2.0e5, start: 2.0e4}  # k, J/m3
  rolling_friction: {fixed: 0.15}                                   # mu_r, kept fixed

seeds: [1]
strategy: newton
search: {max_evaluations: 4, tolerance_rel: 0.04, step: 0.2, trust: 0.5}
parallel: {evaluations: 2}
