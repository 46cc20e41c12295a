// The batched (vectorised) pair loop of core/contact_batch.hpp against one scalar call of the
// same laws per contact: every lane, in runs of different parameter sets, sticking and sliding,
// spinning and not, both cohesion models. The batch must give the scalar result to the bit, so
// that a contact's force does not depend on where it lands in a batch.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "core/contact_batch.hpp"
#include "core/material.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Contact {
  Vec3 d, relative_velocity, spin_i, spin_j, spring;
  double radius_i, radius_j;
  const pb::ContactParameters* params;
};

// Random touching pairs of the paper's sizes: overlaps up to 1 % of the smaller radius, springs
// from zero to well past the Coulomb cap (so both branches of the friction law occur), and one
// in five with no spin at all (the rolling law's zero-spin case).
std::vector<Contact> random_contacts(int count, const std::vector<const pb::ContactParameters*>& sets) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double radii[] = {6.5e-6, 10.5e-6, 14e-6, 21e-6};
  std::vector<Contact> out;
  for (int c = 0; c < count; ++c) {
    Contact k;
    k.radius_i = radii[rng() % 4];
    k.radius_j = radii[rng() % 4];
    Vec3 n(unit(rng), unit(rng), unit(rng));
    n.normalize();
    const double overlap = 0.01 * std::min(k.radius_i, k.radius_j) * (0.5 + 0.5 * unit(rng));
    k.d = (k.radius_i + k.radius_j - overlap) * n;
    k.relative_velocity = Vec3(unit(rng), unit(rng), unit(rng)) * 1e-2;
    const bool spins = rng() % 5 != 0;
    k.spin_i = spins ? Vec3(Vec3(unit(rng), unit(rng), unit(rng)) * 1e3) : Vec3(Vec3::Zero());
    k.spin_j = spins ? Vec3(Vec3(unit(rng), unit(rng), unit(rng)) * 1e3) : Vec3(Vec3::Zero());
    k.spring = Vec3(unit(rng), unit(rng), unit(rng)) * overlap * std::abs(unit(rng));
    k.params = sets[(c / 7) % sets.size()];  // runs of 7 contacts per parameter set
    out.push_back(k);
  }
  return out;
}

TEST(PairBatch, EveryLaneEqualsTheScalarLawsToTheBit) {
  const pb::Material sjkr = pbtest::paper_material();
  pb::Material stiff = sjkr;
  stiff.youngs_modulus *= 10.0;
  stiff.sliding_friction = 0.2;
  stiff.rolling_friction = 0.0;  // no rolling resistance: the rolling law's other zero case
  pb::Material sjkr2 = sjkr;
  sjkr2.cohesion_model = pb::CohesionModel::sjkr2;
  pb::Material dry = sjkr;
  dry.cohesion_energy_density = 0.0;
  const pb::ContactParameters sets[] = {pb::particle_pair_parameters(sjkr, sjkr),
                                        pb::particle_pair_parameters(stiff, stiff),
                                        pb::particle_pair_parameters(sjkr2, sjkr2),
                                        pb::particle_pair_parameters(dry, dry)};
  const double dt = 4e-8;
  const auto contacts = random_contacts(pb::PairBatch::capacity, {&sets[0], &sets[1], &sets[2], &sets[3]});

  auto batch = std::make_unique<pb::PairBatch>();
  for (const Contact& k : contacts) {
    const int c = batch->size++;
    batch->dx[c] = k.d.x(), batch->dy[c] = k.d.y(), batch->dz[c] = k.d.z();
    batch->radius_i[c] = k.radius_i, batch->radius_j[c] = k.radius_j;
    batch->mass_i[c] = 3e-11 * k.radius_i / k.radius_j;
    batch->mass_j[c] = 3e-11 * k.radius_j / k.radius_i;
    batch->vx[c] = k.relative_velocity.x(), batch->vy[c] = k.relative_velocity.y();
    batch->vz[c] = k.relative_velocity.z();
    batch->wix[c] = k.spin_i.x(), batch->wiy[c] = k.spin_i.y(), batch->wiz[c] = k.spin_i.z();
    batch->wjx[c] = k.spin_j.x(), batch->wjy[c] = k.spin_j.y(), batch->wjz[c] = k.spin_j.z();
    batch->sx[c] = k.spring.x(), batch->sy[c] = k.spring.y(), batch->sz[c] = k.spring.z();
    batch->params[c] = k.params;
  }
  pb::evaluate_pair_batch(*batch, dt);

  int sliding = 0, resting_spin = 0;
  for (int c = 0; c < batch->size; ++c) {
    const Contact& k = contacts[c];
    const double r = std::sqrt(k.d.squaredNorm());
    const pb::ContactKinematics kin =
        pb::pair_kinematics(k.d, r, k.radius_i, k.radius_j,
                            k.radius_i * k.radius_j / (k.radius_i + k.radius_j),
                            batch->mass_i[c] * batch->mass_j[c] / (batch->mass_i[c] + batch->mass_j[c]),
                            *k.params, k.relative_velocity, k.spin_i, k.spin_j);
    const pb::ContactResult want = pb::evaluate_contact(kin, *k.params, k.spring, dt);
    const Vec3 got_f(batch->fx[c], batch->fy[c], batch->fz[c]);
    const Vec3 got_ti(batch->tix[c], batch->tiy[c], batch->tiz[c]);
    const Vec3 got_tj(batch->tjx[c], batch->tjy[c], batch->tjz[c]);
    const Vec3 got_s(batch->sx[c], batch->sy[c], batch->sz[c]);
    for (int a = 0; a < 3; ++a) {
      EXPECT_TRUE(same_bits(got_f[a], want.force_on_i[a])) << "contact " << c << " force " << a;
      EXPECT_TRUE(same_bits(got_ti[a], want.torque_on_i[a])) << "contact " << c << " torque i " << a;
      EXPECT_TRUE(same_bits(got_tj[a], want.torque_on_j[a])) << "contact " << c << " torque j " << a;
      EXPECT_TRUE(same_bits(got_s[a], want.spring[a])) << "contact " << c << " spring " << a;
    }
    EXPECT_TRUE(same_bits(batch->overlap[c], kin.geometry.overlap));
    // A sliding contact's spring sits on the Coulomb cap: k_t |xi| = mu |F_n|.
    const pb::NormalContact normal =
        pb::hertz_normal(kin.geometry.overlap, k.relative_velocity.dot(kin.geometry.normal),
                         kin.geometry.effective_radius, kin.geometry.effective_mass, *k.params);
    const double limit = k.params->sliding_friction * std::abs(normal.force);
    sliding += std::abs(normal.tangential_stiffness * want.spring.norm() - limit) < 1e-9 * limit;
    resting_spin += k.spin_i.isZero() && k.spin_j.isZero();
  }
  // The random set exercises both friction regimes and the zero-spin case.
  EXPECT_GT(sliding, 10);
  EXPECT_LT(sliding, batch->size - 10);
  EXPECT_GT(resting_spin, 5);
}

}  // namespace
