#pragma once
// Shared helpers of the verification suite (tests/test_verification_*.cpp, test_contact_laws.cpp).
// Everything here is written from the formulas of docs/contact-physics.md and textbook Hertz theory,
// not from the engine's code, so that a test compares the engine against an independent statement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>

#include "core/contact_laws.hpp"
#include "core/material.hpp"
#include "core/simulation.hpp"

namespace pbtest {

using pb::Vec3;
constexpr double pi = std::numbers::pi;

// The seed paper's powder (Table 2 and section 3: mu_s 0.7, k 9e4 J/m3, mu_r 0.15).
inline pb::Material paper_material() {
  pb::Material m;
  m.name = "paper_in718";
  m.density = 9187.0;
  m.youngs_modulus = 0.2e9;
  m.poisson_ratio = 0.3;
  m.restitution = 0.7;
  m.sliding_friction = 0.7;
  m.rolling_friction = 0.15;
  m.cohesion_energy_density = 9.0e4;
  m.cohesion_model = pb::CohesionModel::sjkr;
  return m;
}

// An elastic, frictionless, cohesionless material (Hertz only).
inline pb::Material elastic_material(const std::string& name, double E, double nu, double rho) {
  pb::Material m;
  m.name = name;
  m.density = rho;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.restitution = 1.0;
  return m;
}

inline double sphere_mass(double radius, double density) {
  return density * 4.0 / 3.0 * pi * radius * radius * radius;
}

// Hand formulas of contact-physics.md "Effective parameters", written out independently.
inline double hand_ystar(double E1, double nu1, double E2, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / E1 + (1.0 - nu2 * nu2) / E2);
}
inline double hand_gstar(double E1, double nu1, double E2, double nu2) {
  return 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / E1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / E2);
}
inline double hand_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + pi * pi);
}

// Elastic Hertz impact theory (Johnson 1985, ch. 11): approach speed v.
inline double hertz_delta_max(double mstar, double rstar, double ystar, double v) {
  return std::pow(15.0 * mstar * v * v / (16.0 * ystar * std::sqrt(rstar)), 0.4);
}
inline double hertz_force(double ystar, double rstar, double delta) {
  return 4.0 / 3.0 * ystar * std::sqrt(rstar) * std::pow(delta, 1.5);
}
// t_c = 2.87 (m*^2 / (R* Y*^2 v))^(1/5); the exact prefactor is 2.9432 (15/16)^(2/5) = 2.8683.
inline double hertz_contact_time(double mstar, double rstar, double ystar, double v) {
  constexpr double exact_prefactor = 2.868265;
  return exact_prefactor * std::pow(mstar * mstar / (rstar * ystar * ystar * v), 0.2);
}

// Slot of a particle id (slots change when the engine sorts particles spatially).
inline std::size_t slot_of(const pb::Simulation& sim, std::int64_t id) {
  const auto& ids = sim.particles().id;
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (ids[k] == id) return k;
  ADD_FAILURE() << "particle id " << id << " not found";
  return 0;
}

// A number with 6 significant digits, for notes.
inline std::string num(double x) {
  std::ostringstream s;
  s << std::setprecision(6) << x;
  return s.str();
}

// One verification record: printed in a fixed format that docs/verification.md is filled from,
// and stored as a GoogleTest property (visible in --gtest_output=xml).
inline void report(const std::string& name, double measured, double reference,
                   const std::string& note = "") {
  std::ostringstream line;
  line << std::setprecision(6) << "[verify] " << name << ": measured " << measured
       << "  reference " << reference;
  if (reference != 0.0)
    line << "  rel.diff " << std::setprecision(3) << (measured - reference) / reference;
  if (!note.empty()) line << "  (" << note << ")";
  std::cout << line.str() << std::endl;
  std::ostringstream value;
  value << std::setprecision(8) << measured << " (ref " << reference << ")";
  ::testing::Test::RecordProperty(name, value.str());
}

#define EXPECT_REL_NEAR(measured, reference, rel_tol)                                      \
  EXPECT_NEAR((measured), (reference), std::abs(static_cast<double>(reference)) * (rel_tol)) \
      << "relative tolerance " << (rel_tol)

// Independent integration of the damped Hertz two-body ODE of contact-physics.md, for a normal
// impact that starts at first touch (delta = 0) with approach speed v0:
//   m* delta'' = -(k_n(delta) delta + gamma_n(delta) delta'),   v_n = -delta'
//   k_n = 4/3 Y* sqrt(R* delta),  gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* delta) m*).
// Classical RK4 with `steps` steps per elastic contact time, run until delta returns to zero
// (the crossing is located by linear interpolation). Returns the restitution -delta'_end / v0.
struct OdeImpact {
  double restitution = 0.0;
  double contact_time = 0.0;
  double max_overlap = 0.0;
};

inline OdeImpact integrate_damped_hertz(double mstar, double rstar, double ystar, double beta,
                                        double v0, int steps_per_tc = 200000) {
  auto accel = [&](double d, double ddot) {
    const double s = std::sqrt(rstar * std::max(d, 0.0));
    const double kn = 4.0 / 3.0 * ystar * s;
    const double gamma = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * ystar * s * mstar);
    return -(kn * d + gamma * ddot) / mstar;
  };
  const double h = hertz_contact_time(mstar, rstar, ystar, v0) / steps_per_tc;
  double d = 0.0, w = v0, t = 0.0;  // w = delta'
  OdeImpact out;
  for (long n = 0; n < 100L * steps_per_tc; ++n) {
    const double k1d = w, k1w = accel(d, w);
    const double k2d = w + 0.5 * h * k1w, k2w = accel(d + 0.5 * h * k1d, w + 0.5 * h * k1w);
    const double k3d = w + 0.5 * h * k2w, k3w = accel(d + 0.5 * h * k2d, w + 0.5 * h * k2w);
    const double k4d = w + h * k3w, k4w = accel(d + h * k3d, w + h * k3w);
    const double d_new = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double w_new = w + h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
    out.max_overlap = std::max(out.max_overlap, d_new);
    if (n > 0 && d_new <= 0.0) {
      const double f = d / (d - d_new);  // fraction of the step where delta crosses zero
      out.contact_time = t + f * h;
      out.restitution = -(w + f * (w_new - w)) / v0;
      return out;
    }
    d = d_new;
    w = w_new;
    t += h;
  }
  ADD_FAILURE() << "ODE impact did not end";
  return out;
}

}  // namespace pbtest
