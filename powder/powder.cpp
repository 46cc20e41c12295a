#include "powder/powder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "core/timestep.hpp"

namespace pb::powder {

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

Material paper_powder() {
  Material m;
  m.name = "inconel718";
  m.density = 9187.0;
  m.youngs_modulus = 0.2e9;
  m.poisson_ratio = 0.3;
  m.restitution = 0.7;
  m.sliding_friction = 0.7;
  m.rolling_friction = 0.15;
  m.cohesion_energy_density = 9e4;
  m.cohesion_model = CohesionModel::sjkr;
  return m;
}

std::vector<double> paper_diameters() { return {13e-6, 21e-6, 28e-6, 42e-6}; }
std::vector<double> paper_number_fractions() { return {0.2, 0.2, 0.5, 0.1}; }

PowderSpec paper_powder_spec() {
  PowderSpec p;
  p.powder = paper_powder();
  p.wall = p.powder;
  p.wall.name = "wall";
  p.diameters = paper_diameters();
  p.number_fractions = paper_number_fractions();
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

}  // namespace pb::powder
