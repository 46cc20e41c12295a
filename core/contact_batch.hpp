#pragma once
// Touching particle pairs gathered in structure-of-arrays form, and the loop that applies the
// contact laws to them. The laws have no branches on the data (contact_laws.hpp uses selects),
// so the compiler vectorises this loop across contacts. Each lane does the same IEEE operations
// in the same order as one scalar call of evaluate_contact (no fused multiply-add, see
// CMakeLists.txt), so a contact's force does not depend on which lane or batch it lands in.
#include <cstdint>

#include "contact_laws.hpp"

namespace pb {

// Geometry of a touching pair, computed once (contact-physics.md "Geometry"); d = x_i - x_j
// (minimum image), r = |d|.
[[gnu::always_inline]] inline ContactKinematics pair_kinematics(
    const Vec3& d, double r, double radius_i, double radius_j, double effective_radius,
    double effective_mass, const ContactParameters& p, const Vec3& relative_velocity,
    const Vec3& spin_i, const Vec3& spin_j) {
  ContactKinematics kin;
  ContactGeometry& g = kin.geometry;
  g.normal = d * (1.0 / r);
  g.overlap = (radius_i + radius_j) - r;
  g.effective_radius = effective_radius;
  g.effective_mass = effective_mass;
  g.lever_i = radius_i - 0.5 * g.overlap;
  g.lever_j = radius_j - 0.5 * g.overlap;
  // Computed either way and then selected: a branch here would stop the loop from vectorising.
  const double area =
      pair_cohesion_area(p.cohesion_model, r, radius_i, radius_j, g.effective_radius, g.overlap);
  g.cohesion_area = p.cohesion_energy_density > 0.0 ? area : 0.0;
  kin.relative_velocity = relative_velocity;
  kin.spin_i = spin_i;
  kin.spin_j = spin_j;
  return kin;
}

// R* = R_i R_j / (R_i + R_j) and m* = m_i m_j / (m_i + m_j) (contact-physics.md "Effective
// parameters"): computed per contact inside the vectorised loop, where the two divisions cost less
// than keeping them per candidate pair in memory.
[[gnu::always_inline]] inline double effective_value(double a, double b) { return a * b / (a + b); }

struct PairBatch {
  static constexpr int capacity = 64;
  int size = 0;
  // Inputs, one entry per touching pair.
  alignas(64) double dx[capacity], dy[capacity], dz[capacity];  // x_i - x_j, minimum image
  alignas(64) double radius_i[capacity], radius_j[capacity];
  alignas(64) double mass_i[capacity], mass_j[capacity];
  alignas(64) double vx[capacity], vy[capacity], vz[capacity];  // v_i - v_j
  alignas(64) double wix[capacity], wiy[capacity], wiz[capacity];
  alignas(64) double wjx[capacity], wjy[capacity], wjz[capacity];
  alignas(64) double sx[capacity], sy[capacity], sz[capacity];  // spring xi in, updated xi out
  // Outputs.
  alignas(64) double fx[capacity], fy[capacity], fz[capacity];     // force on i
  alignas(64) double tix[capacity], tiy[capacity], tiz[capacity];  // torque on i
  alignas(64) double tjx[capacity], tjy[capacity], tjz[capacity];  // torque on j
  alignas(64) double overlap[capacity];
  // Where each entry came from.
  std::uint32_t pair[capacity], particle[capacity];
  const ContactParameters* params[capacity];
};

// The laws over entries [begin, end), which share one parameter set.
inline void evaluate_pair_run(PairBatch& b, int begin, int end, const ContactParameters& p,
                              double dt) {
  for (int c = begin; c < end; ++c) {
    const Vec3 d(b.dx[c], b.dy[c], b.dz[c]);
    const double r = std::sqrt(d.squaredNorm());
    const ContactKinematics kin = pair_kinematics(
        d, r, b.radius_i[c], b.radius_j[c], effective_value(b.radius_i[c], b.radius_j[c]),
        effective_value(b.mass_i[c], b.mass_j[c]), p,
        Vec3(b.vx[c], b.vy[c], b.vz[c]), Vec3(b.wix[c], b.wiy[c], b.wiz[c]),
        Vec3(b.wjx[c], b.wjy[c], b.wjz[c]));
    const ContactResult res = evaluate_contact(kin, p, Vec3(b.sx[c], b.sy[c], b.sz[c]), dt);
    b.fx[c] = res.force_on_i.x();
    b.fy[c] = res.force_on_i.y();
    b.fz[c] = res.force_on_i.z();
    b.tix[c] = res.torque_on_i.x();
    b.tiy[c] = res.torque_on_i.y();
    b.tiz[c] = res.torque_on_i.z();
    b.tjx[c] = res.torque_on_j.x();
    b.tjy[c] = res.torque_on_j.y();
    b.tjz[c] = res.torque_on_j.z();
    b.sx[c] = res.spring.x();
    b.sy[c] = res.spring.y();
    b.sz[c] = res.spring.z();
    b.overlap[c] = kin.geometry.overlap;
  }
}

// All entries, in runs of equal parameters (one run when the powder is one material).
inline void evaluate_pair_batch(PairBatch& b, double dt) {
  for (int begin = 0; begin < b.size;) {
    int end = begin + 1;
    while (end < b.size && b.params[end] == b.params[begin]) ++end;
    evaluate_pair_run(b, begin, end, *b.params[begin], dt);
    begin = end;
  }
}

}  // namespace pb
