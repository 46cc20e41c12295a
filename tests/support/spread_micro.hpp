#pragma once
// The micro spreading study of the tests: small enough to run a case in seconds.

namespace pbtest {

// ~60 particles in a 150 um reservoir, a 150 um bed, the blade at 1 m/s: a few seconds.
inline constexpr const char* micro_spread_study = R"(description: micro spreading case for the tests
materials:
  powder: {density: 9187, youngs_modulus: 0.2e9, poisson_ratio: 0.3, restitution: 0.7,
           sliding_friction: 0.7, rolling_friction: 0.15, cohesion_energy_density: 9.0e4,
           cohesion_model: sjkr}
distribution: {diameters: [21.0e-6, 28.0e-6], number_fractions: [0.5, 0.5]}
geometry:
  length_x: 600.0e-6
  width_y: 70.0e-6
  height_z: 600.0e-6
  accumulation_length: 150.0e-6
  zone_gap: 60.0e-6
  deposition_length: 150.0e-6
  blade_width: 50.0e-6
  reservoir_depth: 100.0e-6
  accumulation_start: 80.0e-6
  blade_start_clearance: 10.0e-6
  blade_overrun: 60.0e-6
  fillet_radius: 5.0e-6
  blade_fillet_radius: 1.0e-6
  blade_clearance: 28.0e-6
timestep: 4.0e-8
fill: {particles: 60, cloud_packing: 0.25, rest_energy_per_particle: 1.0e-14, rest_window_s: 2.0e-4,
       max_time_s: 2.0e-3}
relax: {rest_energy_per_particle: 1.0e-14, rest_window_s: 2.0e-4, max_time_s: 5.0e-4}
analysis: {sub_regions: 15, heap_window_m: 200.0e-6, heap_sample_distance_m: 20.0e-6}
output: {snapshot_interval_s: 1.0e-3}
sweep: {blade_speeds_m_s: [1.0], layer_gaps_m: [80.0e-6], seeds: 1}
)";

}  // namespace pbtest
