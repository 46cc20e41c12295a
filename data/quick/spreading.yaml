# Quick spreading study: the paper's recoater shrunk so that the whole sweep runs in a few
# minutes on 2 cores, with the paper's powder, size distribution and time step.
#
#   powderbed spread data/quick/spreading.yaml --out results/spreading-quick
#
# What is smaller than data/paper/spreading.yaml (and why it still means something):
#   * zones: reservoir 400 um (paper 1250), deposition pocket 450 um (1250), gap 100 um (150),
#     blade 100 um wide (250); the layer gap stays 100 um, so the bed is still ~4 mean diameters
#     thick and the 15 sub-regions are 30 um (1.2 mean diameters) long;
#   * width 120 um (175), still more than twice the largest particle plus skin (periodic images);
#   * 700 particles (4500): the reservoir is filled as deep as in the paper case (the settled bed
#     stands ~150 um above the table), so the blade meets a comparable heap;
#   * two seeds, and 40 and 100 mm/s instead of 20 and 100 mm/s: a 20 mm/s pass would alone take
#     most of the budget (1.1 mm of travel at 20 mm/s is 1.4 million steps).
# Read the quick numbers as a check that the pipeline and the trends work, not as the paper's.
description: >-
  Small recoater (reservoir 400 um, bed 450 um), 700 particles of the paper's powder, blade at
  40 and 100 mm/s, layer gap 100 um, two seeds.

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

distribution:
  diameters: [13.0e-6, 21.0e-6, 28.0e-6, 42.0e-6]
  number_fractions: [0.2, 0.2, 0.5, 0.1]

geometry:
  length_x: 1150.0e-6
  width_y: 100.0e-6
  height_z: 900.0e-6
  accumulation_length: 350.0e-6
  zone_gap: 100.0e-6
  deposition_length: 400.0e-6
  blade_width: 100.0e-6
  reservoir_depth: 250.0e-6
  accumulation_start: 150.0e-6
  blade_start_clearance: 25.0e-6
  blade_overrun: 125.0e-6
  fillet_radius: 10.0e-6
  blade_fillet_radius: 2.0e-6
  blade_clearance: 42.0e-6

timestep: 4.0e-8

# A particle wedged between the moving blade and a table corner cannot escape (with mu_s 0.7 the
# frictional wedge locks) and the rigid blade would crush it: the run stops at the overlap limit.
# Such particles are removed and logged (result.json: crushed) instead; more fail the case.
max_overlap_fraction: 0.3           # of the smaller radius
crush:
  remove: true
  max_particles: 100

fill:
  particles: 730
  cloud_packing: 0.30
  rest_energy_per_particle: 1.0e-15
  rest_window_s: 0.5e-3
  max_time_s: 0.04

relax:
  rest_energy_per_particle: 1.0e-15
  rest_window_s: 0.5e-3
  max_time_s: 0.006

analysis:
  sub_regions: 15
  surface_cell_m: 3.25e-6
  heap_window_m: 400.0e-6
  heap_sample_distance_m: 10.0e-6
  heap_min_displacement_m: 25.0e-6
  heap_min_particles: 50
  heap_min_mass_kg: 0.0
  heap_max_residual_diameters: 0.75
  heap_face_margin_diameters: 1.0
  plateau_tolerance_deg: 2.0
  plateau_travel_m: 100.0e-6

output:
  snapshot_interval_s: 0.005

sweep:
  blade_speeds_m_s: [0.04, 0.1]
  layer_gaps_m: [100.0e-6]
  seeds: 2
