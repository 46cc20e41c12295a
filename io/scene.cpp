// Scene file: top-level keys, materials, domain, gravity and the time step.
#include "io/scene.hpp"
#include "io/material_schema.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "io/scene_parts.hpp"

namespace pb::io {

namespace {

using detail::MaterialIndex;

constexpr double degree = std::numbers::pi / 180.0;

MaterialIndex read_materials(const MapReader& root) {
  MaterialIndex index;
  const auto entries = root.named_maps("materials");
  if (entries.empty()) throw root.error("materials", "at least one material", "an empty map");
  for (const auto& [name, reader] : entries) {
    index.materials.push_back(read_material(name, reader, true));
    index.names.push_back(name);
    const Material& first = index.materials.front();
    const Material& m = index.materials.back();
    // The engine tabulates every pair of materials, and a pair needs one cohesion model.
    if (m.cohesion_model != first.cohesion_model)
      throw reader.error("cohesion_model",
                         std::string("the cohesion model of material '") + first.name + "' (" +
                             to_string(first.cohesion_model) + "): one scene uses one model",
                         to_string(m.cohesion_model));
    if (!m.rigid && index.default_wall_material < 0)
      index.default_wall_material = static_cast<int>(index.materials.size()) - 1;
  }
  if (index.default_wall_material < 0)
    throw root.error("materials", "at least one non-rigid (particle) material",
                     "only rigid materials");
  return index;
}

Domain read_domain(const MapReader& root) {
  const MapReader d = root.map("domain");
  d.allow_only({"min", "max", "periodic"});
  Domain out;
  out.min = d.vec3("min");
  out.max = d.vec3("max");
  if ((out.max.array() <= out.min.array()).any())
    throw d.error("max", "a max above min " + detail::format_vec3(out.min) + " on every axis",
                  describe_node(d.value("max")));
  if (d.has("periodic")) out.periodic = d.bools3("periodic");
  return out;
}

GravitySchedule read_gravity(const MapReader& root) {
  GravitySchedule g;
  if (!root.has("gravity")) return g;  // (0, 0, -9.81)
  if (root.value("gravity").IsSequence()) {
    g.initial = root.vec3("gravity");
    return g;
  }
  const MapReader m = root.map("gravity");
  m.allow_only({"vector", "tilt"});
  g.initial = m.vec3("vector");
  if (!m.has("tilt")) return g;
  const MapReader tilt = m.map("tilt");
  tilt.allow_only({"axis", "rate_deg_per_s", "start_s", "max_deg"});
  g.tilt_axis = tilt.direction("axis");
  g.tilt_rate = tilt.number("rate_deg_per_s", Range::positive()) * degree;
  g.tilt_start = tilt.number_or("start_s", 0.0, Range::non_negative());
  g.tilt_max = tilt.number_or("max_deg", 90.0, Range::open_closed(0.0, 180.0)) * degree;
  return g;
}

// The particle sizes and materials the scene will contain.
struct SizeRange {
  double smallest_radius = std::numeric_limits<double>::infinity();
  double largest_radius = 0.0;
  double shortest_rayleigh_time = std::numeric_limits<double>::infinity();
  int shortest_material = 0;
  double shortest_radius = 0.0;

  void add(double diameter, int material, const std::vector<Material>& materials) {
    const double r = 0.5 * diameter;
    smallest_radius = std::min(smallest_radius, r);
    largest_radius = std::max(largest_radius, r);
    const double t = rayleigh_time(r, materials[material]);
    if (t < shortest_rayleigh_time) {
      shortest_rayleigh_time = t;
      shortest_material = material;
      shortest_radius = r;
    }
  }
};

SizeRange size_range(const SceneConfig& scene) {
  SizeRange s;
  for (const SceneParticle& p : scene.particles) s.add(p.diameter, p.material, scene.materials);
  for (const InsertionSpec& spec : scene.insertions)
    for (double d : spec.diameters) s.add(d, spec.material, scene.materials);
  return s;
}

// Exactly one of timestep / timestep_rayleigh_fraction, checked against the Rayleigh time.
TimestepChoice read_timestep(const MapReader& root, const SceneConfig& scene, const SizeRange& s) {
  const bool given = root.has("timestep"), fraction = root.has("timestep_rayleigh_fraction");
  if (given && fraction)
    throw root.error("timestep_rayleigh_fraction",
                     "exactly one of timestep, timestep_rayleigh_fraction", "both");
  if (!given && !fraction)
    throw root.error("timestep", "timestep or timestep_rayleigh_fraction (required)", "nothing");
  const std::string key = given ? "timestep" : "timestep_rayleigh_fraction";
  const double value = root.number(key, Range::positive());
  try {
    return choose_timestep(given ? value : 0.0, given ? 0.0 : value, s.shortest_radius,
                           scene.materials[s.shortest_material]);
  } catch (const std::invalid_argument& e) {
    throw root.error(key, e.what());
  }
}

// The engine refuses a periodic length shorter than twice its neighbour cell.
void check_periodic_lengths(const MapReader& root, const SimulationSettings& settings,
                            const SizeRange& s) {
  const double skin = settings.skin > 0.0 ? settings.skin : default_skin(s.smallest_radius);
  const double cell = neighbour_cell_size(s.largest_radius, skin);
  const Domain& d = settings.domain;
  if (const int a = short_periodic_axis(d, s.largest_radius, skin); a >= 0)
      throw InputError(root.map("domain").location("periodic"),
                       "a periodic length >= " + format_number(2.0 * cell) + " m along axis " +
                           "xyz"[a] + " (twice the neighbour cell: largest diameter + skin)",
                       format_number(d.length()[a]) + " m");
}

}  // namespace

SceneConfig parse_scene(const YamlDocument& doc) {
  const MapReader root = MapReader::root(doc);
  root.allow_only({"description", "materials", "domain", "gravity", "timestep",
                   "timestep_rayleigh_fraction", "duration", "skin", "max_overlap_fraction",
                   "output", "particles", "insert", "walls"});
  if (root.has("description")) root.string("description");
  SceneConfig scene;
  scene.file = doc.file;
  scene.resolved_yaml = to_yaml_text(doc.root);
  const MaterialIndex materials = read_materials(root);
  scene.materials = materials.materials;
  scene.material_names = materials.names;
  scene.settings.domain = read_domain(root);
  scene.settings.gravity = read_gravity(root);
  scene.duration = root.number("duration", Range::positive());
  scene.settings.skin = root.number_or("skin", 0.0, Range::positive());
  scene.settings.max_overlap_fraction =
      root.number_or("max_overlap_fraction", 0.3, Range::open_closed(0.0, 1.0));
  if (root.has("output")) {
    const MapReader out = root.map("output");
    out.allow_only({"snapshot_interval_s"});
    scene.output.snapshot_interval = out.number_or("snapshot_interval_s", 0.0, Range::positive());
  }
  scene.walls = detail::read_walls(root, materials);
  scene.particles = detail::read_particles(root, materials, scene.settings.domain);
  detail::read_insertions(root, materials, scene.settings.domain, scene);
  if (scene.particles.empty() && scene.insertions.empty())
    throw root.error("particles", "at least one entry in particles or insert", "none");

  const SizeRange sizes = size_range(scene);
  detail::check_particles_fit(root, scene.settings.domain, 2.0 * sizes.largest_radius);
  detail::check_initial_overlaps(root, scene.settings.domain, scene.particles, scene.settings.max_overlap_fraction);
  scene.timestep = read_timestep(root, scene, sizes);
  scene.settings.timestep = scene.timestep.timestep;
  check_periodic_lengths(root, scene.settings, sizes);
  // 1e13 steps is years of wall time at any speed: a larger count is a typo (and would overflow).
  const double steps = scene.duration / scene.settings.timestep;
  if (!(steps <= 1e13))
    throw root.error("duration", "a duration of at most 1e13 time steps of " + format_number(scene.settings.timestep) + " s",
                     format_number(scene.duration) + " s (" + format_number(steps) + " steps)");
  return scene;
}

SceneConfig load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  YamlDocument doc = load_yaml_file(path);
  apply_overrides(doc, overrides);
  return parse_scene(doc);
}

std::int64_t SceneConfig::step_count() const {
  // A relative tolerance keeps 1e-3 / 4e-8 at 25000 steps despite rounding.
  return static_cast<std::int64_t>(std::ceil(duration / settings.timestep * (1.0 - 1e-12)));
}

std::vector<std::string> SceneConfig::cohesion_models() const {
  std::vector<std::string> out;
  for (const Material& m : materials) {
    const std::string name = to_string(m.cohesion_model);
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  }
  return out;
}

std::vector<std::uint64_t> SceneConfig::seeds() const {
  std::vector<std::uint64_t> out;
  for (const InsertionSpec& spec : insertions) out.push_back(spec.seed);
  return out;
}

}  // namespace pb::io
