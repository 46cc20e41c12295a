# PowderBed: the paper's full job at full scale: the calibration of section 3
# (data/paper/calibrate.yaml), the spreading study of section 4 (data/paper/spreading.yaml) with
# the fitted mu_s and k, and the report. Under an hour on two cores (docs/spreading-results.md); a rerun with the same --out
# continues from the finished evaluations and cases.
#
#   powderbed pipeline data/paper/pipeline.yaml --out results/pipeline-paper
description: >-
  The paper's calibration (Newton search from the far start mu_s 0.3, k 2e4, two seeds) and spreading study
  (20 and 100 mm/s, layer gap 100 um, three seeds) at full scale.

calibration:
  file: calibrate.yaml
spreading:
  file: spreading.yaml
