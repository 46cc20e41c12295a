#include "calibration/powder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "core/timestep.hpp"
#include "studies/spreading_geometry.hpp"

namespace pb::calibration {

double PowderSpec::mean_diameter() const {
  double d = 0.0;
  for (std::size_t k = 0; k < diameters.size(); ++k) d += number_fractions[k] * diameters[k];
  return d;
}

double PowderSpec::mean_volume() const {
  double v = 0.0;
  for (std::size_t k = 0; k < diameters.size(); ++k)
    v += number_fractions[k] * std::numbers::pi / 6.0 * std::pow(diameters[k], 3);
  return v;
}

double PowderSpec::smallest_diameter() const {
  return *std::min_element(diameters.begin(), diameters.end());
}

double PowderSpec::largest_diameter() const {
  return *std::max_element(diameters.begin(), diameters.end());
}

void PowderSpec::validate() const {
  if (diameters.empty()) throw std::invalid_argument("powder: no diameters");
  if (diameters.size() != number_fractions.size())
    throw std::invalid_argument("powder: diameters and number_fractions differ in length");
  for (double d : diameters)
    if (!(d > 0.0)) throw std::invalid_argument("powder: diameters must be positive");
  for (double f : number_fractions)
    if (!(f >= 0.0)) throw std::invalid_argument("powder: number_fractions must be >= 0");
  const double sum = std::accumulate(number_fractions.begin(), number_fractions.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-6) throw std::invalid_argument("powder: number_fractions must sum to 1");
  if (powder.rigid) throw std::invalid_argument("powder: the particle material cannot be rigid");
  if (powder.cohesion_model != wall.cohesion_model)
    throw std::invalid_argument("powder: powder and wall must use the same cohesion model");
}

PowderSpec paper_powder_spec() {
  PowderSpec p;
  p.powder = studies::paper_powder();
  p.wall = p.powder;
  p.wall.name = "wall";
  p.diameters = studies::paper_diameters();
  p.number_fractions = studies::paper_number_fractions();
  p.timestep = 4e-8;
  return p;
}

double resolve_timestep(const PowderSpec& powder, std::string* warning) {
  const TimestepChoice c = choose_timestep(powder.timestep > 0.0 ? powder.timestep : 0.0,
                                           powder.timestep > 0.0 ? 0.0 : powder.timestep_rayleigh_fraction,
                                           0.5 * powder.smallest_diameter(), powder.powder);
  if (warning) *warning = c.warning;
  return c.timestep;
}

}  // namespace pb::calibration
