// Pass 1's candidate scan (core/candidate_scan.hpp) against a plain reference written from its
// definition: a candidate touches when |x_i - x_j + shift| < R_i + R_j; the touching ones enter the
// batch in candidate order with their inputs; one that touched at the last step and no longer does
// loses its history; every other history is left as it was.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "core/candidate_scan.hpp"
#include "core/domain.hpp"
#include "core/material.hpp"
#include "support/verification.hpp"

namespace {

using pb::Vec3;

struct Scene {
  std::vector<Vec3> position, velocity, spin, spring;
  std::vector<double> radius, mass;
  std::vector<int> material;
  std::vector<std::uint32_t> partner;
  std::vector<std::uint8_t> image, touching;
};

// Particle 0 at the centre of a periodic box, `count` partners around it at distances from well
// inside contact to well outside, some across the periodic boundary; every candidate's "touched
// at the last step" flag and spring are random, so all four (then, now) cases occur.
Scene random_scene(int count, const pb::Domain& domain, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double radii[] = {6.5e-6, 10.5e-6, 14e-6, 21e-6};
  Scene s;
  const Vec3 centre = 0.5 * (domain.min + domain.max);
  auto add = [&](const Vec3& x, double r) {
    s.position.push_back(x);
    s.velocity.push_back(Vec3(unit(rng), unit(rng), unit(rng)) * 1e-2);
    s.spin.push_back(Vec3(unit(rng), unit(rng), unit(rng)) * 1e3);
    s.radius.push_back(r);
    s.mass.push_back(1e-10 * r / 2e-5);
    s.material.push_back(0);
  };
  add(centre, radii[3]);
  for (int k = 0; k < count; ++k) {
    const double r = radii[rng() % 4];
    Vec3 n(unit(rng), unit(rng), unit(rng));
    n.normalize();
    const double gap = (radii[3] + r) * (1.0 + 0.02 * unit(rng));  // half touch, half not
    Vec3 x = centre + gap * n;
    if (k % 3 == 0) x.y() += (x.y() > centre.y() ? -1.0 : 1.0) * domain.length().y();  // other image
    add(x, r);
    s.partner.push_back(static_cast<std::uint32_t>(k + 1));
    s.image.push_back(domain.image_code(centre - x));
    s.touching.push_back(rng() % 3 != 0);
    s.spring.push_back(Vec3(unit(rng), unit(rng), unit(rng)) * 1e-8);
  }
  return s;
}

TEST(CandidateScan, TouchingCandidatesInOrderAndOpenedOnesLoseTheirHistory) {
  pb::Domain domain;
  domain.min = Vec3::Zero();
  domain.max = Vec3(4e-4, 1.75e-4, 4e-4);
  domain.periodic = {false, true, false};
  const pb::ContactTable table({pbtest::paper_material()}, {});
  const auto shifts = domain.image_shifts();
  int touching_seen = 0, opened_seen = 0, kept_seen = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int count = 1 + static_cast<int>(seed % pb::scan_chunk);
    Scene s = random_scene(count, domain, seed);
    const Scene before = s;
    const pb::CandidateInputs in{s.position.data(), s.velocity.data(), s.spin.data(),
                                 s.radius.data(),   s.mass.data(),     s.material.data(),
                                 s.partner.data(),  s.image.data(),    shifts.data(),
                                 s.spring.data(),   s.touching.data(), &table};
    auto batch = std::make_unique<pb::PairBatch>();
    batch->size = 3;  // entries of earlier particles stay as they are
    pb::scan_candidates(in, 0, 0, static_cast<std::uint32_t>(count), *batch);

    int c = 3;
    for (int p = 0; p < count; ++p) {
      const std::uint32_t j = s.partner[p];
      Vec3 d = before.position[0] - before.position[j];
      domain.minimum_image(d);
      const bool touches = d.norm() < before.radius[0] + before.radius[j];
      if (touches) {
        ++touching_seen;
        ASSERT_LT(c, batch->size);
        EXPECT_EQ(batch->pair[c], static_cast<std::uint32_t>(p));
        EXPECT_EQ(batch->particle[c], 0u);
        EXPECT_EQ(batch->dx[c], d.x());  // the stored image shift is the minimum image to the bit
        EXPECT_EQ(batch->dy[c], d.y());
        EXPECT_EQ(batch->dz[c], d.z());
        EXPECT_EQ(batch->radius_j[c], before.radius[j]);
        EXPECT_EQ(batch->mass_j[c], before.mass[j]);
        EXPECT_EQ(batch->vx[c], before.velocity[0].x() - before.velocity[j].x());
        EXPECT_EQ(batch->wjz[c], before.spin[j].z());
        EXPECT_EQ(batch->sy[c], before.spring[p].y());
        EXPECT_EQ(batch->params[c], &table.pair(0, 0));
        ++c;
      }
      const bool opened = before.touching[p] && !touches;
      opened_seen += opened;
      kept_seen += !opened;
      EXPECT_EQ(s.touching[p], opened ? 0 : before.touching[p]) << "candidate " << p;
      EXPECT_EQ(s.spring[p], opened ? Vec3(Vec3::Zero()) : before.spring[p]) << "candidate " << p;
    }
    EXPECT_EQ(batch->size, c);
  }
  // The scenes exercise every case.
  EXPECT_GT(touching_seen, 20);
  EXPECT_GT(opened_seen, 10);
  EXPECT_GT(kept_seen, 20);
}

}  // namespace
