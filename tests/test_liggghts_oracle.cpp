// LIGGGHTS 3.8.0 as an oracle for the contact laws and the integrator.
//
// tests/data/liggghts/*.txt hold trajectories that LIGGGHTS computed for tiny deterministic cases
// (bench/liggghts/oracle/generate.sh regenerates them; tests/data/liggghts/README.md says how).
// Each test builds the same case with pb::Simulation from the step-0 state in the file (the
// numbers are %.17g, so they are the exact doubles LIGGGHTS used), runs the same number of steps
// with the same dt, and compares positions, velocities, spins, forces and torques at every stored
// sample. Both codes use the same velocity Verlet (fix nve/sphere) and, if our laws are the same
// as LIGGGHTS's, differ only by round-off (different order of the floating-point operations).
//
// Error measures, per case, over all stored samples and particles:
//   position: max |x - x_ref| / max |x_ref(t) - x_ref(0)|    (relative to the distance travelled)
//   velocity: max |v - v_ref| / max |v_ref|, spin likewise with omega
//   force:    max |f - f_ref| / max |f_ref|, torque likewise.
// Tolerances are justified next to each case.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/simulation.hpp"

namespace {

struct Sample {
  long step = 0;
  int id = 0;
  pb::Vec3 x, v, w, f, t;
};

struct Reference {
  std::string name;
  double dt = 0.0;
  long steps = 0;
  std::string cohesion = "sjkr";
  pb::Vec3 gravity = pb::Vec3::Zero();
  std::string wall = "none";
  struct Particle {
    int id;
    double diameter, density;
  };
  std::vector<Particle> particles;
  std::map<long, std::vector<Sample>> samples;  // by step, sorted by id
};

Reference load_reference(const std::string& file) {
  const std::string path = std::string(POWDERBED_SOURCE_DIR) + "/tests/data/liggghts/" + file;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Reference ref;
  std::string line;
  bool rows = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    if (rows) {
      Sample a;
      s >> a.step >> a.id;
      for (pb::Vec3* q : {&a.x, &a.v, &a.w, &a.f, &a.t}) s >> (*q)[0] >> (*q)[1] >> (*q)[2];
      if (!s) throw std::runtime_error("bad row in " + path + ": " + line);
      ref.samples[a.step].push_back(a);
      continue;
    }
    std::string key;
    s >> key;
    if (key == "case") s >> ref.name;
    else if (key == "dt") s >> ref.dt;
    else if (key == "steps") s >> ref.steps;
    else if (key == "cohesion") s >> ref.cohesion;
    else if (key == "gravity") s >> ref.gravity[0] >> ref.gravity[1] >> ref.gravity[2];
    else if (key == "wall") s >> ref.wall;
    else if (key == "particle") {
      Reference::Particle p;
      s >> p.id >> p.diameter >> p.density;
      ref.particles.push_back(p);
    } else if (key == "columns") rows = true;
  }
  for (auto& [step, v] : ref.samples)
    std::sort(v.begin(), v.end(), [](const Sample& a, const Sample& b) { return a.id < b.id; });
  if (ref.samples.empty() || !ref.samples.count(0) || ref.dt <= 0.0)
    throw std::runtime_error(path + " has no step-0 sample or no dt");
  return ref;
}

// The seed paper's material (as in bench/liggghts/oracle/common_material.in).
pb::Material paper_material(const std::string& cohesion, double density) {
  pb::Material m;
  m.name = "powder";
  m.density = density;
  m.youngs_modulus = 0.2e9;
  m.poisson_ratio = 0.3;
  m.restitution = 0.7;
  m.sliding_friction = 0.7;
  m.rolling_friction = 0.15;
  m.cohesion_energy_density = 9e4;
  m.cohesion_model = cohesion == "sjkr2" ? pb::CohesionModel::sjkr2 : pb::CohesionModel::sjkr;
  return m;
}

struct Errors {
  double x = 0, v = 0, w = 0, f = 0, t = 0;
};

using Trajectory = std::map<long, std::vector<Sample>>;  // by step, sorted by LIGGGHTS id

// Runs the case with pb::Simulation from the reference's step-0 state and records our state at
// the reference's sample steps. `perturbation` > 0 scales every initial velocity and spin
// component by (1 + perturbation): a round-off-sized kick used to measure how strongly the case
// amplifies round-off on its own.
Trajectory simulate(const Reference& ref, double perturbation = 0.0) {
  omp_set_num_threads(1);  // a handful of particles: threads only add overhead
  std::vector<pb::Material> materials;
  materials.push_back(paper_material(ref.cohesion, ref.particles.front().density));
  std::vector<pb::Wall> walls;
  if (ref.wall == "zplane0") {
    pb::Wall w;  // LIGGGHTS: fix wall/gran ... primitive type 1 zplane 0.0 (same material)
    w.name = "floor";
    w.shape = pb::WallShape::plane;
    w.point = pb::Vec3::Zero();
    w.normal = pb::Vec3::UnitZ();
    w.material = 0;
    walls.push_back(w);
  } else if (ref.wall != "none") {
    throw std::runtime_error("unknown wall " + ref.wall);
  }
  pb::SimulationSettings settings;
  settings.domain.min = pb::Vec3::Constant(-1e-3);
  settings.domain.max = pb::Vec3::Constant(1e-3);
  settings.gravity.initial = ref.gravity;
  settings.timestep = ref.dt;
  pb::Simulation sim(materials, walls, settings);

  const std::vector<Sample>& initial = ref.samples.at(0);
  std::map<std::int64_t, int> liggghts_id;  // our id -> LIGGGHTS id
  for (std::size_t k = 0; k < ref.particles.size(); ++k) {
    const auto& p = ref.particles[k];
    if (p.density != ref.particles.front().density) throw std::runtime_error("mixed densities");
    const Sample& s = initial.at(k);
    if (s.id != p.id) throw std::runtime_error("particle ids out of order");
    const std::int64_t our = sim.add_particle(s.x, p.diameter, 0, s.v * (1.0 + perturbation),
                                              s.w * (1.0 + perturbation));
    liggghts_id[our] = p.id;
  }

  Trajectory out;
  auto record = [&](long step) {
    if (!ref.samples.count(step)) return;
    const pb::Particles& P = sim.particles();
    std::vector<Sample>& row = out[step];
    for (std::size_t i = 0; i < P.size(); ++i)
      row.push_back(Sample{step, liggghts_id.at(P.id[i]), P.position[i], P.velocity[i],
                           P.angular_velocity[i], P.force[i], P.torque[i]});
    std::sort(row.begin(), row.end(), [](const Sample& a, const Sample& b) { return a.id < b.id; });
  };
  sim.prepare();  // first force evaluation, no history increment (LIGGGHTS setup)
  record(0);
  for (long s = 1; s <= ref.steps; ++s) {
    sim.step();
    record(s);
  }
  return out;
}

// Cumulative relative errors of `ours` against `ref` (scales from `ref`), per sample step.
std::vector<std::pair<long, Errors>> compare(const Trajectory& ours, const Trajectory& ref) {
  Errors num, den;
  std::vector<std::pair<long, Errors>> history;
  const std::vector<Sample>& ref0 = ref.at(0);
  for (const auto& [step, rows] : ref) {
    const std::vector<Sample>& mine = ours.at(step);
    if (mine.size() != rows.size()) throw std::runtime_error("particle count differs");
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const Sample &a = mine[k], &r = rows[k];
      if (a.id != r.id) throw std::runtime_error("particle ids differ");
      num.x = std::max(num.x, (a.x - r.x).norm());
      num.v = std::max(num.v, (a.v - r.v).norm());
      num.w = std::max(num.w, (a.w - r.w).norm());
      num.f = std::max(num.f, (a.f - r.f).norm());
      num.t = std::max(num.t, (a.t - r.t).norm());
      den.x = std::max(den.x, (r.x - ref0[k].x).norm());
      den.v = std::max(den.v, r.v.norm());
      den.w = std::max(den.w, r.w.norm());
      den.f = std::max(den.f, r.f.norm());
      den.t = std::max(den.t, r.t.norm());
    }
    auto q = [](double n, double d) { return d > 0 ? n / d : n; };
    history.emplace_back(step, Errors{q(num.x, den.x), q(num.v, den.v), q(num.w, den.w),
                                      q(num.f, den.f), q(num.t, den.t)});
  }
  return history;
}

struct Tolerance {
  double x, v, w, f, t;
};

void expect_within(const char* what, const Errors& e, const Tolerance& tol) {
  EXPECT_LT(e.x, tol.x) << what << ": position";
  EXPECT_LT(e.v, tol.v) << what << ": velocity";
  EXPECT_LT(e.w, tol.w) << what << ": angular velocity";
  EXPECT_LT(e.f, tol.f) << what << ": force";
  EXPECT_LT(e.t, tol.t) << what << ": torque";
}

void print(const char* label, const std::string& name, const Errors& e) {
  std::printf("[oracle] %-18s %-22s x %.2e  v %.2e  omega %.2e  f %.2e  torque %.2e\n",
              name.c_str(), label, e.x, e.v, e.w, e.f, e.t);
}

// Runs a stored case, prints its errors against LIGGGHTS and, for scale, how far two of our own
// runs drift apart when the initial velocities and spins differ by a relative 1e-15 (the case's
// own amplification of round-off; for the long wall cases only with POWDERBED_ORACLE_SELF=1:
// measured v 1.4e-15, omega 1.7e-15 for (b)), then checks the LIGGGHTS errors against `whole_run`, and
// against `early` up to sample step `early_until` if that is > 0.
Errors check_case(const std::string& file, const Tolerance& whole_run, long early_until = 0,
                  const Tolerance& early = {}) {
  const Reference ref = load_reference(file);
  const Trajectory ours = simulate(ref);
  const auto history = compare(ours, ref.samples);
  const Errors all = history.back().second;
  print("vs LIGGGHTS:", ref.name, all);
  // The self-sensitivity run doubles the cost; by default only for the short cases.
  const char* env = std::getenv("POWDERBED_ORACLE_SELF");
  if (ref.steps <= 10000 || (env && std::string(env) == "1")) {
    const auto self = compare(simulate(ref, 1e-15), ours);
    print("self, 1e-15 kick:", ref.name, self.back().second);
  }
  expect_within("whole run", all, whole_run);
  if (early_until > 0) {
    Errors e;
    for (const auto& [step, err] : history)
      if (step <= early_until) e = err;
    char label[64];
    std::snprintf(label, sizeof label, "vs LIGGGHTS, <= %ld:", early_until);
    print(label, ref.name, e);
    expect_within("early window", e, early);
  }
  return all;
}

// (a) Two spheres, oblique collision with spin: one contact (steps ~200-400 of 600) with every
// law active (Hertz with damping, history spring sliding then sticking, SJKR cohesion, CDT
// rolling). A single two-body contact does not amplify round-off (the self-sensitivity stays at
// ~1e-15), so the codes should differ by round-off alone: measured ~1e-15. 1e-9 leaves a wide
// margin and still fails for any real difference of a law: e.g. lever arms R instead of
// R - delta/2 change the torque by delta/2R ~ 1e-3 here, the friction cap with cohesion changes
// the sliding force by F_coh/F_n ~ 1e-2.
TEST(LiggghtsOracle, PairObliqueCollisionSjkr) {
  check_case("case_a_pair.txt", {1e-9, 1e-9, 1e-9, 1e-9, 1e-9});
}

// (d) The same collision with the sjkr2 cohesion area (4 pi R* delta): same reasoning.
TEST(LiggghtsOracle, PairObliqueCollisionSjkr2) {
  check_case("case_d_pair_sjkr2.txt", {1e-9, 1e-9, 1e-9, 1e-9, 1e-9});
}

// (b) A 42 um sphere dropped (0.003 m/s down, 0.05 m/s sideways, spin) onto the wall z = 0 with
// gravity: ~5 bounces in 125k steps, sliding, then rolling against the wall's CDT torque with
// cohesion (it still rolls at the end, 200k steps = 2 ms). The laws are the same, but LIGGGHTS
// writes the wall SJKR area as pi (R^2 - r^2), r = R - delta, which cancels catastrophically for
// delta ~ 1e-10..1e-8 m << R (relative error ~ 1e-16 R / 2 delta ~ 1e-12 per step), while
// core/ uses the equivalent pi (2 R delta - delta^2). That per-step difference accumulates over
// the 1e5 steps of resting contact: measured x 4e-11, v 2e-10, omega 6e-10, f 7e-9, torque 1e-8
// (with LIGGGHTS's form in a scratch copy of core/ everything drops to <= 2e-14). Hence 1e-10 up
// to the end of the first impact (measured v 3e-14, f 2e-12) and 1e-8 (x, v, omega) / 1e-7
// (f, torque) over the whole run. A real difference is far larger: sjkr2's 2 pi R delta for
// sjkr on the wall gives v 1.7e-4, R - delta/2 as the wall's rolling radius v 1.1e-6, omega 3e-6.
TEST(LiggghtsOracle, WallBounceSlideRollSjkr) {
  check_case("case_b_wall.txt", {1e-8, 1e-8, 1e-8, 1e-7, 1e-7}, 5000,
             {1e-10, 1e-10, 1e-10, 1e-10, 1e-10});
}

// (e) The same drop with sjkr2 on the wall (2 pi R delta), first 100k steps (~3 bounces).
// LIGGGHTS writes this area as 2 pi R (R - r), which rounds exactly like our 2 pi R delta with
// delta = R - r, so here the codes agree to round-off (measured: x 0, v 3e-16, omega 7e-17,
// f 2e-16): the pair tolerances apply.
TEST(LiggghtsOracle, WallBounceSjkr2) {
  check_case("case_e_wall_sjkr2.txt", {1e-9, 1e-9, 1e-9, 1e-9, 1e-9}, 5000,
             {1e-10, 1e-10, 1e-10, 1e-10, 1e-10});
}

// (c) Cluster: 7 spheres (d 13-35 um) driven into a spinning 42 um sphere, 800 steps (all
// collisions are over by ~700); at least 8 distinct contacts, up to 5 at once, two of them
// between outer spheres. Multi-body contact networks amplify round-off exponentially in time
// (chaos: each sticking/sliding switch or contact opening is a threshold), so a long or dense run
// can only be compared over a short window. This window is short and its collisions brief: the
// self-sensitivity (1e-15 kick) stays ~1e-15 and the LIGGGHTS difference is x 2e-15, v 5e-16,
// omega 5e-16, so the pair tolerance 1e-9 still holds with a wide margin and stays far below any
// law difference (the mutations listed in tests/data/liggghts/README.md give >= 3e-5).
TEST(LiggghtsOracle, ClusterMultiContact) {
  check_case("case_c_cluster.txt", {1e-9, 1e-9, 1e-9, 1e-9, 1e-9});
}

}  // namespace
