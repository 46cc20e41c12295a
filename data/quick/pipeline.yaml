# PowderBed quick pipeline: the quick calibration (data/quick/calibrate.yaml), then the quick
# spreading study (data/quick/spreading.yaml) with the fitted mu_s and k, then the report.
#
#   powderbed pipeline data/quick/pipeline.yaml --out results/pipeline-quick
#   open results/pipeline-quick/report/index.html
#
# A demo of the whole job on 2 cores, not a converged result: see data/paper/pipeline.yaml.
# Rerunning with the same --out reuses the finished evaluations and cases.
description: >-
  Quick calibration of mu_s and k against the paper's angles, the quick spreading study with the
  fitted set, and the report.

calibration:
  file: calibrate.yaml       # relative to this file
  set: []                    # KEY=VALUE overrides of the calibration file, as with --set
spreading:
  file: spreading.yaml
  set: []
