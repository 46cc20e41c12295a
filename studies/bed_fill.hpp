#pragma once
// Fill stage: insert particles in a loose cloud above the reservoir and let them settle.
#include <cstdint>
#include <functional>

#include "core/simulation.hpp"
#include "powder/powder.hpp"
#include "spreading_geometry.hpp"

namespace pb::studies {

struct FillSettings {
  std::size_t count = 4500;
  std::uint64_t seed = 1;
  std::vector<double> diameters = powder::paper_diameters();
  std::vector<double> number_fractions = powder::paper_number_fractions();
  int material = 0;
  double cloud_packing = 0.30;            // solid fraction of the inserted cloud
  double rest_energy_per_particle = 1e-16;  // J; "at rest" below this mean kinetic energy
  double rest_window = 1e-3;              // s the bed must stay at rest
  double max_time = 0.05;                 // s of settling before giving up
};

struct SettleResult {
  bool settled = false;
  double time = 0.0;  // s of simulated settling
  double kinetic_energy_per_particle = 0.0;
};

// Inserts `count` particles above the accumulation zone (seeded) into `sim`.
void insert_fill_cloud(Simulation& sim, const SpreadingLayout& layout, const FillSettings& fill);

// Runs until the mean kinetic energy per particle stays below the threshold for the window,
// or max_time passes. `progress` (optional) is called at every check.
SettleResult settle(Simulation& sim, double rest_energy_per_particle, double rest_window,
                    double max_time, const std::function<void(const SettleResult&)>& progress = {});

}  // namespace pb::studies
