#pragma once
// Rayleigh time step (contact-physics.md "Integration and time step").
#include <string>
#include <vector>

#include "material.hpp"

namespace pb {

// Policy for a given time step, as fractions of the smallest particle's Rayleigh time.
struct TimestepPolicy {
  double warn_fraction = 0.15;   // the customary DEM bound; the paper's 4e-8 s is 16.6 % and runs
  double limit_fraction = 0.40;  // above this the step is refused as unstable
};

// T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time(double radius, const Material& material);

struct TimestepChoice {
  double timestep = 0.0;
  double rayleigh_time = 0.0;  // of the smallest particle
  double fraction = 0.0;       // timestep / rayleigh_time
  std::string warning;         // non-empty when above the warn fraction
};

// Exactly one of `given_timestep` (> 0) or `rayleigh_fraction` (> 0) is used; given wins.
// Throws std::invalid_argument (with T_R and the limit) when the step exceeds the hard limit.
TimestepChoice choose_timestep(double given_timestep, double rayleigh_fraction,
                               double smallest_radius, const Material& smallest_material,
                               const TimestepPolicy& policy = {});

}  // namespace pb
