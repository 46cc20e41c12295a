// Scene file: the lists of explicit particles, insertions and walls.
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "io/job_size.hpp"
#include "io/scene_parts.hpp"

namespace pb::io::detail {

std::string format_vec3(const Vec3& v) {
  std::string out("[");
  out.append(format_number(v[0])).append(", ").append(format_number(v[1])).append(", ");
  return out.append(format_number(v[2])).append("]");
}

int MaterialIndex::find(const MapReader& reader, const std::string& key, bool allow_rigid) const {
  const std::string name = reader.string(key);
  std::string known;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (!allow_rigid && materials[k].rigid) continue;
    known += (known.empty() ? "" : ", ") + names[k];
    if (names[k] == name) return static_cast<int>(k);
  }
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name)
      throw reader.error(key, "a non-rigid material (" + known + "); rigid ones are for walls only",
                         name);
  throw reader.error(key, "a material defined under materials (" + known + ")", name);
}

namespace {

// Along non-periodic axes the engine removes particles outside the domain.
bool inside(const Domain& d, const Vec3& lo, const Vec3& hi) {
  for (int a = 0; a < 3; ++a)
    if (!d.periodic[a] && (lo[a] < d.min[a] || hi[a] > d.max[a])) return false;
  return true;
}

std::string domain_text(const Domain& d) {
  return "the domain " + format_vec3(d.min) + " .. " + format_vec3(d.max);
}

SceneParticle read_particle(const MapReader& p, const MaterialIndex& materials, const Domain& d) {
  p.allow_only({"diameter", "position", "velocity", "angular_velocity", "material"});
  SceneParticle out;
  out.diameter = p.number("diameter", Range::positive());
  out.position = p.vec3("position");
  if (!inside(d, out.position, out.position))
    throw p.error("position", "a position inside " + domain_text(d), format_vec3(out.position));
  out.velocity = p.vec3_or("velocity", Vec3::Zero());
  out.angular_velocity = p.vec3_or("angular_velocity", Vec3::Zero());
  out.material = materials.find(p, "material", false);
  return out;
}

void read_region(const MapReader& insert, const Domain& d, InsertionSpec& spec) {
  const MapReader region = insert.map("region");
  region.allow_only({"min", "max"});
  spec.region_min = region.vec3("min");
  spec.region_max = region.vec3("max");
  if ((spec.region_max.array() <= spec.region_min.array()).any())
    throw region.error("max", "a max above min " + format_vec3(spec.region_min) + " on every axis",
                       format_vec3(spec.region_max));
  if (!inside(d, spec.region_min, spec.region_max))
    throw region.error("max", "a region inside " + domain_text(d) + " along non-periodic axes",
                       format_vec3(spec.region_min) + " .. " + format_vec3(spec.region_max));
}

void read_size_distribution(const MapReader& insert, InsertionSpec& spec) {
  spec.diameters = insert.numbers("diameters", Range::positive());
  spec.number_fractions = insert.numbers("number_fractions", Range::closed(0.0, 1.0));
  if (spec.number_fractions.size() != spec.diameters.size())
    throw insert.error("number_fractions",
                       "one fraction per diameter (" + std::to_string(spec.diameters.size()) + ")",
                       std::to_string(spec.number_fractions.size()));
  const double sum = std::accumulate(spec.number_fractions.begin(), spec.number_fractions.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-6)
    throw insert.error("number_fractions", "fractions summing to 1", "a sum of " + format_number(sum));
  const Vec3 extent = spec.region_max - spec.region_min;
  for (double diameter : spec.diameters)
    if (extent.minCoeff() < diameter)
      throw insert.error("region", "a region wider than every diameter on every axis",
                         "a side of " + format_number(extent.minCoeff()) + " m for a diameter of " +
                             format_number(diameter) + " m");
}

InsertionSpec read_insertion(const MapReader& insert, const MaterialIndex& materials,
                             const Domain& d) {
  insert.allow_only(
      {"count", "region", "diameters", "number_fractions", "seed", "material", "velocity"});
  InsertionSpec spec;
  const double count = static_cast<double>(insert.integer("count", 1));
  read_region(insert, d, spec);
  read_size_distribution(insert, spec);
  // Checked before the count is used: an insertion that cannot fit would try for minutes, and
  // one the memory cannot hold would end in bad_alloc.
  double mean_volume = 0.0;
  for (std::size_t i = 0; i < spec.diameters.size(); ++i)
    mean_volume += spec.number_fractions[i] * std::pow(spec.diameters[i], 3) * std::numbers::pi / 6.0;
  const Vec3 extent = spec.region_max - spec.region_min;
  check_particles_fit(count, mean_volume, extent.prod(), insert.location("count"));
  check_particle_memory(count, insert.location("count"), "an insertion");
  spec.count = static_cast<std::size_t>(count);
  spec.seed = insert.unsigned_integer("seed");
  spec.material = materials.find(insert, "material", false);
  spec.velocity = insert.vec3_or("velocity", Vec3::Zero());
  return spec;
}

WallShape read_shape(const MapReader& w) {
  const std::string type = w.choice("type", {"plane", "box", "disk", "cylinder"});
  if (type == "plane") {
    w.allow_only({"type", "name", "material", "velocity", "move_start_s", "move_stop_s", "point",
                  "normal"});
    return WallShape::plane;
  }
  if (type == "box") {
    w.allow_only({"type", "name", "material", "velocity", "move_start_s", "move_stop_s", "min",
                  "max", "fillet_radius"});
    return WallShape::box;
  }
  if (type == "disk") {
    w.allow_only({"type", "name", "material", "velocity", "move_start_s", "move_stop_s", "center",
                  "normal", "radius"});
    return WallShape::disk;
  }
  w.allow_only({"type", "name", "material", "velocity", "move_start_s", "move_stop_s", "point",
                "axis", "radius", "length"});
  return WallShape::cylinder;
}

void read_geometry(const MapReader& w, Wall& out) {
  switch (out.shape) {
    case WallShape::plane:
      out.point = w.vec3("point");
      out.normal = w.direction("normal");
      break;
    case WallShape::box:
      out.box_min = w.vec3("min");
      out.box_max = w.vec3("max");
      if ((out.box_max.array() <= out.box_min.array()).any())
        throw w.error("max", "a max above min " + format_vec3(out.box_min) + " on every axis",
                      format_vec3(out.box_max));
      out.fillet_radius = w.number_or("fillet_radius", 0.0, Range::non_negative());
      break;
    case WallShape::disk:
      out.point = w.vec3("center");
      out.normal = w.direction("normal");
      out.radius = w.number("radius", Range::positive());
      break;
    case WallShape::cylinder:
      out.point = w.vec3("point");
      out.normal = w.direction("axis");
      out.radius = w.number("radius", Range::positive());
      out.length = w.number_or("length", 0.0, Range::non_negative());
      break;
  }
}

Wall read_wall(const MapReader& w, std::size_t index, const MaterialIndex& materials) {
  Wall out;
  out.shape = read_shape(w);
  out.name = w.string_or("name", "walls[" + std::to_string(index) + "]");
  read_geometry(w, out);
  out.material = w.has("material") ? materials.find(w, "material", true)
                                   : materials.default_wall_material;
  out.motion.velocity = w.vec3_or("velocity", Vec3::Zero());
  out.motion.start_time = w.number_or("move_start_s", 0.0, Range::non_negative());
  out.motion.stop_time =
      w.number_or("move_stop_s", std::numeric_limits<double>::infinity(), Range::non_negative());
  if (out.motion.stop_time < out.motion.start_time)
    throw w.error("move_stop_s", "a time >= move_start_s (" + format_number(out.motion.start_time) + " s)",
                  format_number(out.motion.stop_time));
  try {
    validate_wall(out);
  } catch (const std::invalid_argument& e) {
    throw InputError(w.location(), e.what());
  }
  return out;
}

}  // namespace

std::vector<SceneParticle> read_particles(const MapReader& root, const MaterialIndex& materials,
                                          const Domain& domain) {
  std::vector<SceneParticle> out;
  for (const MapReader& p : root.maps("particles", true))
    out.push_back(read_particle(p, materials, domain));
  return out;
}

void read_insertions(const MapReader& root, const MaterialIndex& materials, const Domain& domain,
                     SceneConfig& scene) {
  for (const MapReader& insert : root.maps("insert", true)) {
    scene.insertions.push_back(read_insertion(insert, materials, domain));
    scene.insertion_sources.push_back(insert.location());
  }
}

std::vector<Wall> read_walls(const MapReader& root, const MaterialIndex& materials) {
  std::vector<Wall> out;
  const auto walls = root.maps("walls", true);
  for (std::size_t k = 0; k < walls.size(); ++k) out.push_back(read_wall(walls[k], k, materials));
  return out;
}

}  // namespace pb::io::detail
