#include "bed_fill.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/insertion.hpp"

namespace pb::studies {

void insert_fill_cloud(Simulation& sim, const SpreadingLayout& layout, const FillSettings& fill) {
  double mean_volume = 0.0;
  for (std::size_t k = 0; k < fill.diameters.size(); ++k)
    mean_volume += fill.number_fractions[k] * std::numbers::pi / 6.0 * std::pow(fill.diameters[k], 3);
  const double area = (layout.accumulation_end - layout.accumulation_begin) *
                      (layout.domain.max.y() - layout.domain.min.y());
  const double cloud_height = fill.count * mean_volume / (fill.cloud_packing * area);
  InsertionSpec spec;
  spec.count = fill.count;
  spec.region_min = Vec3(layout.accumulation_begin, layout.domain.min.y(), layout.feed_floor);
  spec.region_max = Vec3(layout.accumulation_end, layout.domain.max.y(),
                         std::min(layout.feed_floor + cloud_height, layout.domain.max.z()));
  spec.diameters = fill.diameters;
  spec.number_fractions = fill.number_fractions;
  spec.seed = fill.seed;
  spec.material = fill.material;
  for (const auto& s : random_insertion(spec, layout.domain, sim.particles(), sim.walls()))
    sim.add_particle(s.position, s.diameter, fill.material);
}

SettleResult settle(Simulation& sim, double rest_energy, double rest_window, double max_time,
                    const std::function<void(const SettleResult&)>& progress) {
  const double check_interval = std::max(rest_window / 5.0, sim.timestep());
  const auto steps_per_check = static_cast<std::int64_t>(std::ceil(check_interval / sim.timestep()));
  SettleResult r;
  const double t0 = sim.time();
  double rest_since = -1.0;
  while (sim.time() - t0 < max_time) {
    sim.run(steps_per_check);
    const std::size_t n = std::max<std::size_t>(1, sim.particles().size());
    r.kinetic_energy_per_particle = sim.kinetic_energy() / static_cast<double>(n);
    r.time = sim.time() - t0;
    if (r.kinetic_energy_per_particle < rest_energy) {
      if (rest_since < 0.0) rest_since = sim.time();
      if (sim.time() - rest_since >= rest_window - 0.5 * sim.timestep()) r.settled = true;
    } else {
      rest_since = -1.0;
    }
    if (progress) progress(r);
    if (r.settled) break;
  }
  return r;
}

}  // namespace pb::studies
