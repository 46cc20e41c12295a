# The paper's spreading study (sections 2.2 and 4): Inconel 718 powder, Table 1 recoater,
# blade at 20 and 100 mm/s, layer gap 100 um, three seeds, 4500 particles.
#
#   powderbed spread data/paper/spreading.yaml --out results/spreading-paper
#
# Each case (speed x gap x seed) is one simulation: about 4 million steps at 20 mm/s and
# 1.5 million at 100 mm/s for 4500 particles (roughly 30 and 10 minutes on 2 threads).
# Results: results/spreading-paper/summary.json and cases/<case>/result.{json,h5}; a rerun skips
# the finished cases. All values are SI (m, s, kg, Pa, J/m3); change any with --set, e.g.
#   --set sweep.seeds=1   --set 'sweep.blade_speeds_m_s=[0.1]'   --calibration results/calibration
# The layout (our reading of the paper's Figure 1) is drawn in docs/spreading-geometry.md.
description: >-
  Paper reproduction: 4500 particles settle in the reservoir pocket, the blade sweeps them over
  the 1250 um deposition pocket at 20 and 100 mm/s; three seeds per speed.

# The calibrated powder (Table 2; the calibration found mu_s 0.7 and k 9e4 J/m3). The walls
# (blade, tables, floor, build plate) use the powder's material, as in the paper's LIGGGHTS
# input; give materials.wall to change that.
materials:
  powder:
    density: 9187                   # kg/m3
    youngs_modulus: 0.2e9           # Pa (softened)
    poisson_ratio: 0.3
    restitution: 0.7
    sliding_friction: 0.7           # mu_s (calibrated)
    rolling_friction: 0.15          # mu_r, constant directional torque
    cohesion_energy_density: 9.0e4  # k, J/m3 (calibrated)
    cohesion_model: sjkr

# Four sizes at number fractions 0.2 0.2 0.5 0.1: mean diameter 25 um.
distribution:
  diameters: [13.0e-6, 21.0e-6, 28.0e-6, 42.0e-6]
  number_fractions: [0.2, 0.2, 0.5, 0.1]

# Table 1 and our choices where it is silent (marked *). x: spreading direction, y: periodic,
# z: up; z = 0 is the reservoir floor, the table surface is at reservoir_depth, the blade's
# lower edge blade_clearance above it, the build plate one layer gap below the blade's edge.
geometry:
  length_x: 3250.0e-6               # L_x
  width_y: 175.0e-6                 # L_y (periodic)
  height_z: 1125.0e-6               # L_z
  accumulation_length: 1250.0e-6    # L_acc: the reservoir pocket
  zone_gap: 150.0e-6                # L_in: table between reservoir and deposition pocket
  deposition_length: 1250.0e-6      # L_dep: the deposition pocket (its far wall: the rebound wall)
  blade_width: 250.0e-6             # W_blade
  reservoir_depth: 125.0e-6         # * floor of the reservoir below the table surface: of the
                                    #   readings in data/paper/readings.yaml the closest to the
                                    #   paper's reservoir (docs/spreading-results.md)
  accumulation_start: 300.0e-6      # * x where the reservoir begins (the blade parks before it)
  blade_start_clearance: 25.0e-6    # * parked blade's leading face to the reservoir edge
  blade_overrun: 275.0e-6           # * travel of the leading face past the deposition pocket
  fillet_radius: 10.0e-6            # * rounded edges of the tables ("all the edges have been rounded")
  blade_fillet_radius: 2.0e-6       # * the blade's edges: nearly square (see the geometry doc)
  blade_clearance: 42.0e-6          # * blade's lower edge above the tables (one largest diameter);
                                    #   the build plate is layer_gap below the blade's lower edge

timestep: 4.0e-8                    # s, the paper's (16.6 % of the 13 um Rayleigh time: a warning)

# A particle wedged between the moving blade and a table corner cannot escape (with mu_s 0.7 the
# frictional wedge locks) and the rigid blade would crush it: the run stops at the overlap limit.
# Such particles are removed and logged (result.json: crushed) instead; more fail the case.
max_overlap_fraction: 0.3           # of the smaller radius
crush:
  remove: true
  max_particles: 100

fill:
  particles: 4500
  cloud_packing: 0.30               # solid fraction of the inserted cloud
  rest_energy_per_particle: 1.0e-16 # J: "at rest" below this mean kinetic energy ...
  rest_window_s: 1.0e-3             # ... for this long
  max_time_s: 0.08

relax:                              # after the blade stops
  rest_energy_per_particle: 1.0e-16
  rest_window_s: 1.0e-3
  max_time_s: 0.05

analysis:
  sub_regions: 15                   # of the deposition pocket along x
  surface_cell_m: 3.25e-6           # columns of the surface grid (a quarter of 13 um)
  heap_window_m: 800.0e-6           # searched ahead of the blade for the heap's slope
  heap_sample_distance_m: 25.0e-6   # blade travel between heap samples
  heap_min_displacement_m: 25.0e-6  # moved this far since the start: part of the heap
  heap_min_particles: 50            # a smaller heap has no angle
  heap_min_mass_kg: 0.0             # nor a lighter one (0: no limit by mass)
  heap_max_residual_diameters: 0.75 # fit rejected if its points' rms about the line is larger
  heap_face_margin_diameters: 1.0   # sample rejected if a fitted point is this close to the blade
  plateau_tolerance_deg: 2.0        # steady angle: the longest run of valid samples within
  plateau_travel_m: 250.0e-6        # +- this, over at least this much blade travel
  heap_extractor:                   # the five-point fit of powder/repose_extractor
    points: 5
    band_low: 0.15
    band_high: 0.85

output:
  snapshot_interval_s: 0.01         # snapshots in result.h5 (plus the final state)

sweep:
  blade_speeds_m_s: [0.02, 0.1]
  layer_gaps_m: [100.0e-6]
  seeds: 3                          # seeds 1, 2, 3 (or a list, e.g. [11, 12, 13])
