#pragma once
// Time-dependent gravity (implemented in simulation.cpp).
#include "types.hpp"

namespace pb {

// Gravity that can rotate about an axis at a constant rate (tilt tests).
struct GravitySchedule {
  Vec3 initial = Vec3(0.0, 0.0, -9.81);  // m/s2 at t <= tilt_start
  Vec3 tilt_axis = Vec3::UnitY();        // unit
  double tilt_rate = 0.0;                // rad/s
  double tilt_start = 0.0;               // s
  double tilt_max = 0.0;                 // rad; the rotation stops there
  Vec3 at(double t) const;
  double tilt_angle(double t) const;
};

}  // namespace pb
