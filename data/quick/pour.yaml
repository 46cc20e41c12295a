# PowderBed quick demo: pour the paper's Inconel 718 powder onto a floor and let it settle.
#
#   powderbed run data/quick/pour.yaml --out results/pour
#
# All values are SI (m, s, kg, Pa, J/m3). Override any value without editing the file, e.g.
#   --set duration=0.01   --set insert[0].count=500   --set materials.powder.cohesion_model=sjkr2
description: >-
  About 1200 particles of the paper's powder fall from a loose cloud onto a flat floor
  (periodic in x and y) and settle into a bed a few particles deep.

# The paper's calibrated powder (Inconel 718; the calibration found mu_s 0.7 and k 9e4 J/m3).
# The floor below uses this material too (walls default to the first non-rigid material),
# as in the paper, where every wall had the powder's properties.
materials:
  powder:
    density: 9187                   # kg/m3
    youngs_modulus: 0.2e9           # Pa (softened, as in the paper)
    poisson_ratio: 0.3
    restitution: 0.7
    sliding_friction: 0.7           # mu_s
    rolling_friction: 0.15          # mu_r, constant directional torque
    cohesion_energy_density: 9.0e4  # k, J/m3
    cohesion_model: sjkr            # the paper's input used sjkr (its text shows sjkr2)

# A 0.4 mm x 0.4 mm periodic column; particles leaving through the top would be removed.
# The settled bed is about 0.15 mm (5-6 mean diameters) deep.
domain:
  min: [0.0, 0.0, -0.05e-3]
  max: [0.4e-3, 0.4e-3, 0.6e-3]
  periodic: [true, true, false]

gravity: [0.0, 0.0, -9.81]          # m/s2

# The paper's time step. It is 16.6 % of the Rayleigh time of the 13 um particles, above the
# customary 15 %, so the run prints a warning; `timestep_rayleigh_fraction: 0.15` is the
# conservative alternative (give exactly one of the two).
timestep: 4.0e-8                    # s
duration: 0.015                     # s of simulated time: ~5 ms of fall, then settling

walls:
  - type: plane                     # the floor
    name: floor
    point: [0.0, 0.0, 0.0]
    normal: [0.0, 0.0, 1.0]         # particles live on the +z side

# The paper's size distribution (number fractions), placed at random without overlaps in a
# cloud above the floor (about 23 % solid), falling at 0.05 m/s to shorten the fall. A low,
# dense cloud matters: with e = 0.7 a particle that hits the bare floor rebounds to half its
# fall height, so a high cloud takes much longer to come to rest.
insert:
  - count: 1200
    region:
      min: [0.0, 0.0, 0.01e-3]
      max: [0.4e-3, 0.4e-3, 0.36e-3]
    diameters: [13.0e-6, 21.0e-6, 28.0e-6, 42.0e-6]
    number_fractions: [0.2, 0.2, 0.5, 0.1]
    seed: 20240607
    material: powder
    velocity: [0.0, 0.0, -0.05]     # m/s
