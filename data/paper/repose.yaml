# PowderBed paper preset: angle of repose by the cloud method (paper section 3) with the paper's
# calibrated powder on a 0.6 mm base (24 mean diameters; about 2050 particles in the cloud, 1300 stay
# on the base). 105 s on 2 cores (measured alone).
#
#   powderbed repose data/paper/repose.yaml --out results/repose-paper [--set seed=2]
#
# Size chosen by the convergence study in docs/virtual-experiments.md
# (calibration/scripts/convergence_study.py): at the paper's set this preset reads 28.6 +- 0.4 deg
# over seeds 1-3 (target 28.7); the base diameter, the cloud's shape and the rest criterion are
# varied there one at a time.
description: >-
  About 2050 particles of the paper's powder in a loose cone-shaped cloud above a 0.6 mm disk
  (24 mean diameters) settle into a pile; those that fall past the edge are removed.

# The paper's calibrated powder (Table 2, section 3: mu_s 0.7, k 9e4 J/m3).
materials:
  powder:
    density: 9187                   # kg/m3
    youngs_modulus: 0.2e9           # Pa (softened, as in the paper)
    poisson_ratio: 0.3
    restitution: 0.7
    sliding_friction: 0.7           # mu_s
    rolling_friction: 0.15          # mu_r, constant directional torque
    cohesion_energy_density: 9.0e4  # k, J/m3
    cohesion_model: sjkr

# The paper's four sizes and number fractions (mean diameter 25 um).
powder:
  material: powder
  diameters: [13.0e-6, 21.0e-6, 28.0e-6, 42.0e-6]
  number_fractions: [0.2, 0.2, 0.5, 0.1]

timestep: 4.0e-8   # s, the paper's (16.6 % of the Rayleigh time of 13 um: a warning is printed)
seed: 1            # the cloud; the same seed gives the same cloud for any material

# The round base: a disk of the powder's material (as in the paper, one material for everything).
base:
  diameter: 0.6e-3
  material: powder

# The cloud: a cone over the whole base holding the particles of a 55 deg cone at a settled
# solid fraction of 0.55, inserted at a solid fraction of 0.40 just above the base.
cloud:
  shape: cone
  angle_deg: 55
  packing: 0.40
  bulk_packing: 0.55
  radius_fraction: 1.0
  gap_diameters: 0.5

# At rest: mean kinetic energy below 1e-16 J per particle for 1 ms.
settle:
  rest_energy_per_particle: 1.0e-16
  rest_window: 1.0e-3
  max_time: 0.12

# The paper's reading: four directions, five points on the slope, a least-squares line.
extractor:
  directions: 4
  points: 5
  band_low: 0.15
  band_high: 0.85
  strip_half_width: 50.0e-6     # m, two mean diameters either side of the ray
