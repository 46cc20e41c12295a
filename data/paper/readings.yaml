# The paper's spreading study under each reading of its Figure 1 that can change the reservoir
# numbers (docs/spreading-geometry.md, "Which reading"): data/paper/spreading.yaml with the same
# material, powder, time step and analysis, one seed per reading at 20 and 100 mm/s.
#
#   powderbed spread data/paper/readings.yaml --out results/readings-paper
#
# 14 cases: about 17 min each at 20 mm/s and 3 min at 100 mm/s on one thread. The file's own
# reading is the first one we chose (a 250 um pocket); `shallow_pocket`, the closest to the
# paper, is data/paper/spreading.yaml itself (its cases have the same key: a finished case of
# either study can be copied into the other under the other's name). Compare the readings with
#   python3 studies/scripts/spreading_table.py results/readings-paper
description: >-
  The paper's study (4500 particles, 20 and 100 mm/s, layer gap 100 um) under seven readings of
  the unstated geometry: pocket or heaped feedstock, pocket depth, fill height, blade clearance.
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
  reservoir_depth: 250.0e-6         # * floor of the reservoir below the table surface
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
  seeds: 1
  variants:
    - name: pocket            # the first reading: a 250 um pocket, 4500 particles, 42 um clearance
    - name: heap              # the feedstock heaped on a flat table in front of the blade, no pocket
      set: {geometry.reservoir: heap}
    - name: shallow_pocket    # a pocket half as deep, the paper preset's: more feedstock above the blade's edge
      set: {geometry.reservoir_depth: 125.0e-6}
    - name: low_fill          # less powder above the tables: its level 80 um above them
      set: {fill.particles: ~, fill.height_m: 330.0e-6}
    - name: high_fill         # more: its level 250 um above the tables
      set: {fill.particles: ~, fill.height_m: 500.0e-6}
    - name: clearance_21um    # the blade's edge half a largest diameter above the tables
      set: {geometry.blade_clearance: 21.0e-6}
    - name: clearance_0       # the blade gliding on the tables; particles wedged at the rims are removed
      set: {geometry.blade_clearance: 0.0, crush.max_particles: 2000}
