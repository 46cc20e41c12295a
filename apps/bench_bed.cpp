#include "apps/bench_bed.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <type_traits>

#include "core/fnv1a.hpp"
#include "io/material_schema.hpp"
#include "powder/powder.hpp"
#include "studies/bed_fill.hpp"

namespace fs = std::filesystem;

namespace pb::app {

// FNV-1a of the geometry's values and the powder's material: a settled bed cached for another
// geometry (e.g. before a default dimension changed) must not be reused, it would overlap the walls.
// The doubles are hashed as bytes around `reservoir`, an enum whose padding holds whatever the stack
// held (hashed, it gave the same bed another cache name in every run); the reading is mixed in only
// when it is not the pocket, so that a pocket bed keeps the name it had before the enum existed, and
// bench/liggghts/geometry.py (which hashes the doubles) computes the same name.
std::string bed_fingerprint(const studies::SpreadingGeometry& g, const Material& m) {
  using Geometry = studies::SpreadingGeometry;
  static_assert(std::is_standard_layout_v<Geometry>);
  constexpr std::size_t enum_at = offsetof(Geometry, reservoir), after = offsetof(Geometry, reservoir_depth);
  static_assert(enum_at % sizeof(double) == 0 && after == enum_at + sizeof(double) &&
                    (sizeof(Geometry) - after) % sizeof(double) == 0,
                "doubles only, but for the reservoir reading");
  Fnv1a h;
  h.add(&g, enum_at);
  h.add(reinterpret_cast<const unsigned char*>(&g) + after, sizeof(Geometry) - after);
  if (g.reservoir != studies::FeedstockReading::pocket) {
    const int reading = static_cast<int>(g.reservoir);
    h.add(&reading, sizeof reading);
  }
  for (const io::MaterialParameter& p : io::material_parameters()) {
    const double v = m.*p.member;
    h.add(&v, sizeof v);
  }
  return h.hex();
}

std::string cache_file(const BedSpec& o) {
  const std::string hash = bed_fingerprint(studies::SpreadingGeometry{}, powder::paper_powder());
  return o.cache_dir + "/settled-" + std::to_string(o.particles) + "-seed" + std::to_string(o.seed) +
         "-dt" + std::to_string(static_cast<long>(std::lround(o.timestep * 1e12))) + "ps-" + hash + ".bin";
}

// Bytes of a cached bed of n particles: the count, three Vec3 and a diameter per particle.
constexpr std::uintmax_t state_bytes(std::uint64_t n) { return sizeof n + n * (3 * sizeof(Vec3) + sizeof(double)); }

// The particle count of the cached bed at `path`; none when there is no file, or one that is cut
// short or not a cached bed at all (the bed is then settled afresh and the file replaced).
std::optional<std::uint64_t> cached_count(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const std::uintmax_t size = fs::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  std::uint64_t n = 0;
  if (ec || !in.read(reinterpret_cast<char*>(&n), sizeof n)) return std::nullopt;
  if (n > size || state_bytes(n) != size) return std::nullopt;
  return n;
}

static bool load_state(const std::string& path, SavedState& s) {
  const std::optional<std::uint64_t> count = cached_count(path);
  if (!count) return false;
  const std::uint64_t n = *count;
  std::ifstream in(path, std::ios::binary);
  in.seekg(sizeof n);
  s.position.resize(n);
  s.velocity.resize(n);
  s.spin.resize(n);
  s.diameter.resize(n);
  in.read(reinterpret_cast<char*>(s.position.data()), n * sizeof(Vec3));
  in.read(reinterpret_cast<char*>(s.velocity.data()), n * sizeof(Vec3));
  in.read(reinterpret_cast<char*>(s.spin.data()), n * sizeof(Vec3));
  in.read(reinterpret_cast<char*>(s.diameter.data()), n * sizeof(double));
  return static_cast<bool>(in);
}

static void save_state(const std::string& path, const Particles& p) {
  fs::create_directories(fs::path(path).parent_path());
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    const std::uint64_t n = p.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(p.position.data()), n * sizeof(Vec3));
    out.write(reinterpret_cast<const char*>(p.velocity.data()), n * sizeof(Vec3));
    out.write(reinterpret_cast<const char*>(p.angular_velocity.data()), n * sizeof(Vec3));
    std::vector<double> d(n);
    for (std::size_t i = 0; i < n; ++i) d[i] = 2.0 * p.radius[i];
    out.write(reinterpret_cast<const char*>(d.data()), n * sizeof(double));
  }
  fs::rename(tmp, path);
}

Simulation make_bed(const BedSpec& o, const studies::SpreadingLayout& layout) {
  SimulationSettings settings;
  settings.domain = layout.domain;
  settings.timestep = o.timestep;
  return Simulation({powder::paper_powder()}, layout.walls, settings);
}

SavedState settled_bed(const BedSpec& o, const studies::SpreadingLayout& layout) {
  SavedState s;
  const std::string path = cache_file(o);
  if (load_state(path, s)) {
    std::cout << "bench: settled bed from cache " << path << "\n";
    return s;
  }
  Simulation sim = make_bed(o, layout);
  studies::FillSettings fill;
  fill.count = o.particles;
  fill.seed = o.seed;
  studies::insert_fill_cloud(sim, layout, fill);  // --particles is checked against the bed: it fits
  std::cout << "bench: settling " << o.particles << " particles once (cached in " << path << ")\n";
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = studies::settle(sim, fill.rest_energy_per_particle, fill.rest_window, fill.max_time,
                                 [&](const studies::SettleResult& r) {
                                   std::fprintf(stderr, "\r  settling: t = %.4f s, KE/particle = %.3e J",
                                                r.time, r.kinetic_energy_per_particle);
                                 });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "\n");
  std::cout << "bench: settle " << (r.settled ? "reached rest" : "stopped at max time") << " after "
            << r.time << " s simulated, " << wall << " s wall, " << sim.particles().size()
            << " particles kept\n";
  save_state(path, sim.particles());
  load_state(path, s);
  return s;
}

}  // namespace pb::app
