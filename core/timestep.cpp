#include "timestep.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace pb {

double rayleigh_time(double radius, const Material& m) {
  const double shear_modulus = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(m.density / shear_modulus) /
         (0.1631 * m.poisson_ratio + 0.8766);
}

TimestepChoice choose_timestep(double given_timestep, double rayleigh_fraction,
                               double smallest_radius, const Material& material,
                               const TimestepPolicy& policy) {
  TimestepChoice c;
  c.rayleigh_time = rayleigh_time(smallest_radius, material);
  if (given_timestep > 0.0)
    c.timestep = given_timestep;
  else if (rayleigh_fraction > 0.0)
    c.timestep = rayleigh_fraction * c.rayleigh_time;
  else
    throw std::invalid_argument("no time step: give a timestep or a timestep_rayleigh_fraction");
  c.fraction = c.timestep / c.rayleigh_time;
  std::ostringstream msg;
  msg.precision(4);
  if (c.fraction > policy.limit_fraction) {
    msg << "time step " << c.timestep << " s is " << 100.0 * c.fraction
        << " % of the Rayleigh time T_R = " << c.rayleigh_time << " s of the smallest particle (R = "
        << smallest_radius << " m); the limit is " << 100.0 * policy.limit_fraction
        << " % (dt <= " << policy.limit_fraction * c.rayleigh_time << " s)";
    throw std::invalid_argument(msg.str());
  }
  if (c.fraction > policy.warn_fraction) {
    msg << "time step " << c.timestep << " s is " << 100.0 * c.fraction
        << " % of the Rayleigh time T_R = " << c.rayleigh_time << " s, above the customary "
        << 100.0 * policy.warn_fraction << " % and below the limit of " << 100.0 * policy.limit_fraction
        << " % (the paper's own 4e-8 s is 16.6 % for its 13 µm fines; timestep_rayleigh_fraction: 0.15 keeps "
           "to the custom)";
    c.warning = msg.str();
  }
  return c;
}

}  // namespace pb
