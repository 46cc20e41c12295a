#pragma once
// The contact laws of contact-physics.md as small pure functions.
// Each takes the contact's kinematics and its parameters and returns forces; none keeps state.
// Walls use the same functions with R* = R_i, m* = m_i, lever_j = 0 and omega_j = 0.
#include <cmath>
#include <numbers>

#include "material.hpp"
#include "types.hpp"

namespace pb {

// a x b, written out: inlined and vectorisable across contacts, unlike Eigen's cross().
[[gnu::always_inline]] inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return Vec3(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
}

// ---- Geometry and kinematics of one contact, computed once per contact per step. ----
struct ContactGeometry {
  Vec3 normal;                  // unit, from j (or the wall) towards i
  double overlap = 0.0;         // delta > 0 in contact
  double effective_radius = 0;  // R*
  double effective_mass = 0;    // m*
  double lever_i = 0.0;         // c_i = R_i - delta / 2
  double lever_j = 0.0;         // c_j = R_j - delta / 2, 0 for a wall
  double cohesion_area = 0.0;   // area A that the cohesion model multiplies by k
};

struct ContactKinematics {
  ContactGeometry geometry;
  Vec3 relative_velocity;  // v_i - v_j (wall: v_i - v_wall)
  Vec3 spin_i;             // omega_i
  Vec3 spin_j;             // omega_j, zero for a wall
};

// Exact area of the circle where two sphere surfaces intersect (sjkr pair).
inline double lens_area(double distance, double radius_i, double radius_j) {
  const double r = distance;
  return std::numbers::pi / (4.0 * r * r) * (radius_i + radius_j - r) * (r + radius_i - radius_j) *
         (r - radius_i + radius_j) * (r + radius_i + radius_j);
}

// Cohesion area for the given model. pair: sjkr exact lens, sjkr2 4 pi R* delta.
inline double pair_cohesion_area(CohesionModel model, double distance, double radius_i,
                                 double radius_j, double effective_radius, double overlap) {
  return model == CohesionModel::sjkr ? lens_area(distance, radius_i, radius_j)
                                      : 4.0 * std::numbers::pi * effective_radius * overlap;
}

// Wall: sjkr pi (2 R delta - delta^2) (the spherical cap cut by the plane), sjkr2 2 pi R delta.
inline double wall_cohesion_area(CohesionModel model, double radius_i, double overlap) {
  if (model == CohesionModel::sjkr)
    return std::numbers::pi * (2.0 * radius_i * overlap - overlap * overlap);
  return 2.0 * std::numbers::pi * radius_i * overlap;
}

// ---- Normal: Hertz with damping (contact-physics.md "Normal force"). ----
struct NormalContact {
  double force = 0.0;                 // F_n = k_n delta - gamma_n v_n, scalar along n on i
  double elastic_force = 0.0;         // k_n delta (used by the rolling model)
  double tangential_stiffness = 0.0;  // k_t = 8 G* sqrt(R* delta)
  double tangential_damping = 0.0;    // gamma_t
};

inline NormalContact hertz_normal(double overlap, double normal_velocity, double effective_radius,
                                  double effective_mass, const ContactParameters& p) {
  constexpr double two_sqrt_5_6 = 1.8257418583505538;  // 2 sqrt(5/6)
  const double s = std::sqrt(effective_radius * overlap);
  const double stiffness_n = 2.0 * p.effective_youngs_modulus * s;  // S_n
  const double stiffness_t = 8.0 * p.effective_shear_modulus * s;   // S_t
  const double k_n = (4.0 / 3.0) * p.effective_youngs_modulus * s;
  const double gamma_n = -two_sqrt_5_6 * p.damping_beta * std::sqrt(stiffness_n * effective_mass);
  NormalContact out;
  out.elastic_force = k_n * overlap;
  out.force = out.elastic_force - gamma_n * normal_velocity;
  out.tangential_stiffness = stiffness_t;
  // gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*) = gamma_n sqrt(S_t / S_n), S_t / S_n = 4 G* / Y*.
  const double ratio = p.tangential_damping_ratio > 0.0
                           ? p.tangential_damping_ratio
                           : std::sqrt(4.0 * p.effective_shear_modulus / p.effective_youngs_modulus);
  out.tangential_damping = gamma_n * ratio;
  return out;
}

// ---- Cohesion: SJKR, F = -k A along n (attractive), only while delta > 0. ----
inline double sjkr_cohesion_force(double cohesion_energy_density, double area) {
  return -cohesion_energy_density * area;
}

// ---- Tangential: history spring with projection and Coulomb cap. ----
struct TangentialContact {
  Vec3 force;   // on i
  Vec3 spring;  // updated xi
};

// spring: xi from the previous step (zero at first contact); slip_velocity: v_tr;
// friction_limit: mu |F_n| with F_n the Hertz force without cohesion.
inline TangentialContact tangential_history(const Vec3& spring, const Vec3& slip_velocity,
                                            const Vec3& normal, double dt, double stiffness,
                                            double damping, double friction_limit) {
  Vec3 xi = spring + slip_velocity * dt;
  xi -= xi.dot(normal) * normal;  // onto the current tangent plane; length not restored
  // Sliding: cap at mu |F_n|, no damping, spring reset to the capped force. Written as selects,
  // not branches, so that the force loop vectorises across contacts.
  const double elastic_squared = stiffness * stiffness * xi.squaredNorm();
  const bool sliding = elastic_squared > friction_limit * friction_limit;
  const double cap = sliding ? friction_limit / std::sqrt(elastic_squared) : 1.0;
  const double slip_damping = sliding ? 0.0 : damping;
  TangentialContact out;
  out.force = (-stiffness * xi) * cap - slip_damping * slip_velocity;
  xi = sliding ? Vec3(-out.force / stiffness) : xi;
  out.spring = xi;
  return out;
}

// ---- Rolling: constant directional torque (CDT). Returns M; i receives -M, j receives +M. ----
inline Vec3 cdt_rolling_torque(const Vec3& relative_spin, const Vec3& normal, double rolling_friction,
                               double elastic_normal_force, double effective_radius) {
  const double spin_magnitude = relative_spin.norm();
  const bool rolls = spin_magnitude > 0.0 && rolling_friction != 0.0;  // a select, not a branch
  const double scale =
      rolls ? rolling_friction * elastic_normal_force * effective_radius / spin_magnitude : 0.0;
  Vec3 torque = scale * relative_spin;
  torque -= torque.dot(normal) * normal;  // no torsion component
  return torque;
}

// ---- One contact, in the order of contact-physics.md:
//      geometry -> normal -> cohesion -> tangential (reads F_n) -> rolling. ----
struct ContactResult {
  Vec3 force_on_i;
  Vec3 torque_on_i;
  Vec3 torque_on_j;
  Vec3 spring;
  double normal_force = 0.0;  // F_n + cohesion, scalar along n
};

[[gnu::always_inline]] inline ContactResult evaluate_contact(const ContactKinematics& kin, const ContactParameters& p,
                                      const Vec3& spring, double dt) {
  const ContactGeometry& g = kin.geometry;
  const Vec3& n = g.normal;
  const double normal_velocity = kin.relative_velocity.dot(n);
  const NormalContact normal =
      hertz_normal(g.overlap, normal_velocity, g.effective_radius, g.effective_mass, p);
  const double cohesion = sjkr_cohesion_force(p.cohesion_energy_density, g.cohesion_area);

  const Vec3 tangential_velocity = kin.relative_velocity - normal_velocity * n;
  const Vec3 slip_velocity =
      tangential_velocity + cross(n, g.lever_i * kin.spin_i + g.lever_j * kin.spin_j);
  const TangentialContact tangential =
      tangential_history(spring, slip_velocity, n, dt, normal.tangential_stiffness,
                         normal.tangential_damping, p.sliding_friction * std::abs(normal.force));

  const Vec3 rolling = cdt_rolling_torque(kin.spin_i - kin.spin_j, n, p.rolling_friction,
                                          normal.elastic_force, g.effective_radius);

  ContactResult out;
  out.normal_force = normal.force + cohesion;
  out.force_on_i = out.normal_force * n + tangential.force;
  const Vec3 n_cross_ft = cross(n, tangential.force);
  out.torque_on_i = -g.lever_i * n_cross_ft - rolling;
  out.torque_on_j = -g.lever_j * n_cross_ft + rolling;
  out.spring = tangential.spring;
  return out;
}

}  // namespace pb
