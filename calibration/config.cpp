#include "calibration/config.hpp"

#include <cmath>
#include <numeric>
#include <stdexcept>

#include "core/timestep.hpp"
#include "io/job_size.hpp"
#include "io/material_schema.hpp"

namespace pb::calibration {

using io::InputError;
using io::MapReader;
using io::Range;

namespace {

struct Common {
  std::vector<std::pair<std::string, Material>> materials;
  powder::PowderSpec powder;
  std::uint64_t seed = 1;

  const Material& find(const MapReader& reader, const std::string& key) const {
    const std::string name = reader.string(key);
    std::string names;
    for (const auto& [n, m] : materials) {
      if (n == name) return m;
      names += (names.empty() ? "" : ", ") + n;
    }
    throw reader.error(key, "the name of a material (" + names + ")", name);
  }
};

// materials, powder, timestep, seed. `wall_reader`/`wall_key` name the wall's material.
Common read_common(const MapReader& root, const MapReader& wall_reader, std::string& wall_name) {
  Common c;
  for (const auto& [name, reader] : root.named_maps("materials"))
    c.materials.emplace_back(name, io::read_material(name, reader));
  if (c.materials.empty()) throw root.error("materials", "at least one material", "an empty map");

  const MapReader p = root.map("powder");
  p.allow_only({"material", "diameters", "number_fractions"});
  c.powder.powder = c.find(p, "material");
  c.powder.diameters = p.numbers("diameters", Range::positive());
  c.powder.number_fractions = p.numbers("number_fractions", Range::closed(0.0, 1.0));
  if (c.powder.number_fractions.size() != c.powder.diameters.size())
    throw p.error("number_fractions",
                  "as many entries as diameters (" + std::to_string(c.powder.diameters.size()) + ")",
                  std::to_string(c.powder.number_fractions.size()));
  const double sum = std::accumulate(c.powder.number_fractions.begin(), c.powder.number_fractions.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-6)
    throw p.error("number_fractions", "fractions summing to 1", "a sum of " + io::format_number(sum));

  wall_name = wall_reader.string_or("material", p.string("material"));
  c.powder.wall = wall_reader.has("material") ? c.find(wall_reader, "material") : c.powder.powder;
  if (c.powder.wall.cohesion_model != c.powder.powder.cohesion_model)
    throw wall_reader.error("material", "a material with the powder's cohesion model (" +
                                            std::string(to_string(c.powder.powder.cohesion_model)) + ")",
                            wall_name);

  const bool given = root.has("timestep"), fraction = root.has("timestep_rayleigh_fraction");
  if (given && fraction)
    throw root.error("timestep_rayleigh_fraction", "exactly one of timestep, timestep_rayleigh_fraction", "both");
  if (!given && !fraction)
    throw root.error("timestep", "timestep or timestep_rayleigh_fraction (required)", "nothing");
  const std::string key = given ? "timestep" : "timestep_rayleigh_fraction";
  const double value = root.number(key, Range::positive());
  c.powder.timestep = given ? value : 0.0;
  c.powder.timestep_rayleigh_fraction = given ? 0.0 : value;
  try {
    powder::resolve_timestep(c.powder);
  } catch (const std::invalid_argument& e) {
    throw root.error(key, e.what());
  }
  c.seed = root.has("seed") ? root.unsigned_integer("seed") : 1;
  return c;
}

SettleSpec read_settle(const MapReader& root, const SettleSpec& defaults) {
  SettleSpec s = defaults;
  if (!root.has("settle")) return s;
  const MapReader m = root.map("settle");
  m.allow_only({"rest_energy_per_particle", "rest_window", "max_time"});
  s.rest_energy_per_particle = m.number_or("rest_energy_per_particle", s.rest_energy_per_particle, Range::positive());
  s.rest_window = m.number_or("rest_window", s.rest_window, Range::positive());
  s.max_time = m.number_or("max_time", s.max_time, Range::positive());
  if (!(s.max_time > s.rest_window))
    throw m.error("max_time", "a time longer than rest_window (" + io::format_number(s.rest_window) + " s)",
                  io::format_number(s.max_time));
  return s;
}

// Any remaining inconsistency found by the experiment's own check, reported at `reader`.
template <class Setup>
void check(const MapReader& root, const Setup& setup) {
  try {
    validate(setup);
  } catch (const std::invalid_argument& e) {
    throw InputError(root.location(), e.what());
  }
}

}  // namespace

ReposeConfig parse_repose_config(const io::YamlDocument& doc) {
  const MapReader root = MapReader::root(doc);
  root.allow_only({"description", "materials", "powder", "timestep", "timestep_rayleigh_fraction", "seed",
                   "base", "cloud", "settle", "extractor"});
  if (root.has("description")) root.string("description");
  ReposeConfig out;
  out.file = doc.file;
  out.resolved_yaml = io::to_yaml_text(doc.root);
  const MapReader base = root.map("base");
  base.allow_only({"diameter", "material"});
  Common c = read_common(root, base, out.wall_material_name);
  out.powder = c.powder;
  out.seed = c.seed;
  ReposeSetup& s = out.setup;
  s.base_diameter = base.number("diameter", Range::positive());
  const double d_max = out.powder.largest_diameter();
  if (s.base_diameter < 4.0 * d_max)
    throw base.error("diameter", "a base at least 4 largest diameters wide (" + io::format_number(4.0 * d_max) + " m)",
                     io::format_number(s.base_diameter));

  if (root.has("cloud")) {
    const MapReader m = root.map("cloud");
    m.allow_only({"shape", "angle_deg", "packing", "bulk_packing", "radius_fraction", "gap_diameters",
                  "particle_count"});
    s.cloud.shape = m.choice("shape", {"cone", "cylinder"}, "cone") == "cone" ? ReposeCloud::Shape::cone
                                                                              : ReposeCloud::Shape::cylinder;
    s.cloud.angle_deg = m.number_or("angle_deg", s.cloud.angle_deg, {0.0, 90.0, false, false});
    s.cloud.packing = m.number_or("packing", s.cloud.packing, {0.0, 0.5, false, false});
    s.cloud.bulk_packing = m.number_or("bulk_packing", s.cloud.bulk_packing, {0.0, 0.75, false, false});
    s.cloud.radius_fraction = m.number_or("radius_fraction", s.cloud.radius_fraction, Range::open_closed(0.0, 1.0));
    s.cloud.gap_diameters = m.number_or("gap_diameters", s.cloud.gap_diameters, Range::non_negative());
    if (m.has("particle_count")) s.cloud.particle_count = static_cast<std::size_t>(m.integer("particle_count", 0, 10000000));
  }
  s.settle = read_settle(root, s.settle);
  if (root.has("extractor")) {
    const MapReader m = root.map("extractor");
    m.allow_only({"directions", "first_direction_deg", "strip_half_width", "sector_half_angle_deg", "points",
                  "band_low", "band_high", "resolution", "point_window", "min_height_diameters", "angle"});
    if (m.has("angle")) {
      const std::string reading = m.string("angle");
      if (reading == "five_point")
        s.angle_reading = ReposeSetup::AngleReading::five_point;
      else if (reading == "height")
        s.angle_reading = ReposeSetup::AngleReading::height;
      else
        throw m.error("angle", "one of five_point, height", reading);
    }
    powder::ReposeExtractorOptions& e = s.extractor;
    e.directions = static_cast<int>(m.has("directions") ? m.integer("directions", 1, 360) : e.directions);
    e.first_direction_deg = m.number_or("first_direction_deg", e.first_direction_deg);
    e.strip_half_width = m.number_or("strip_half_width", e.strip_half_width, Range::non_negative());
    e.sector_half_angle_deg = m.number_or("sector_half_angle_deg", e.sector_half_angle_deg, Range::closed(0.0, 90.0));
    e.points = static_cast<int>(m.has("points") ? m.integer("points", 2, 1000) : e.points);
    e.band_low = m.number_or("band_low", e.band_low, Range::half_open(0.0, 1.0));
    e.band_high = m.number_or("band_high", e.band_high, Range::open_closed(0.0, 1.0));
    if (!(e.band_low < e.band_high))
      throw m.error("band_high", "a fraction above band_low (" + io::format_number(e.band_low) + ")",
                    io::format_number(e.band_high));
    e.resolution = m.number_or("resolution", e.resolution, Range::non_negative());
    e.point_window = m.number_or("point_window", e.point_window, Range::non_negative());
    e.min_height_diameters = m.number_or("min_height_diameters", e.min_height_diameters, Range::non_negative());
  }
  check(root, s);
  // The cloud's size follows from the base and the cloud's angle: a base in metres instead of
  // millimetres asks for millions of particles, refused here before anything is allocated.
  const double count = static_cast<double>(repose_particle_count(out.powder, s));
  const std::string key = s.cloud.particle_count > 0 ? "cloud.particle_count" : "base.diameter";
  io::check_particle_memory(count, root.location(key.substr(0, key.find('.'))),
                            "a cloud over a " + io::format_number(s.base_diameter) + " m base");
  return out;
}

ReposeConfig load_repose_config(const std::string& path, const std::vector<io::Assignment>& settings) {
  io::YamlDocument doc = io::load_yaml_file(path);
  io::apply_overrides(doc, settings);
  return parse_repose_config(doc);
}

namespace {

void read_layer(const MapReader& m, const powder::PowderSpec& powder, SlipLayer& l) {
  m.allow_only({"thickness_diameters", "length_diameters", "width_diameters", "periodic", "packing",
                "bulk_packing", "gap_diameters"});
  l.thickness_diameters = m.number_or("thickness_diameters", l.thickness_diameters, Range::positive());
  l.length_diameters = m.number_or("length_diameters", l.length_diameters, Range::positive());
  l.width_diameters = m.number_or("width_diameters", l.width_diameters, Range::positive());
  if (m.has("periodic")) {
    const std::vector<bool> periodic = m.booleans("periodic", 2);
    l.periodic_x = periodic[0];
    l.periodic_y = periodic[1];
  }
  l.packing = m.number_or("packing", l.packing, {0.0, 0.5, false, false});
  l.bulk_packing = m.number_or("bulk_packing", l.bulk_packing, {0.0, 0.75, false, false});
  l.gap_diameters = m.number_or("gap_diameters", l.gap_diameters, Range::non_negative());
  // The engine needs a periodic length of at least twice its neighbour cell.
  const double d_mean = powder.mean_diameter();
  const double cell = powder.largest_diameter() + 0.2 * powder.smallest_diameter();
  const double need = 2.0 * cell / d_mean;
  if (l.periodic_x && l.length_diameters < need)
    throw m.error("length_diameters", "at least " + io::format_number(std::ceil(need)) +
                                          " mean diameters along a periodic axis (twice the neighbour cell)",
                  io::format_number(l.length_diameters));
  if (l.periodic_y && l.width_diameters < need)
    throw m.error("width_diameters", "at least " + io::format_number(std::ceil(need)) +
                                         " mean diameters along a periodic axis (twice the neighbour cell)",
                  io::format_number(l.width_diameters));
}

void read_uniform_slip(const MapReader& r, UniformSlipSpec& u) {
  r.allow_only({"rate_deg_per_s", "start_deg", "max_deg", "approach_rate_deg_per_s", "approach_margin_deg",
                "velocity", "velocity_threshold", "forget_contact_history", "velocity_window", "moved_fraction", "distance_diameters"});
  u.rate_deg_per_s = r.number_or("rate_deg_per_s", u.rate_deg_per_s, Range::positive());
  u.start_deg = r.number_or("start_deg", u.start_deg, Range::half_open(0.0, 90.0));
  u.approach_rate_deg_per_s = r.number_or("approach_rate_deg_per_s", u.approach_rate_deg_per_s, Range::non_negative());
  u.approach_margin_deg = r.number_or("approach_margin_deg", u.approach_margin_deg, Range::positive());
  u.max_deg = r.number_or("max_deg", u.max_deg, Range::open_closed(0.0, 90.0));
  if (!(u.max_deg > u.start_deg))
    throw r.error("max_deg", "an angle above start_deg (" + io::format_number(u.start_deg) + ")",
                  io::format_number(u.max_deg));
  u.velocity = r.choice("velocity", {"mean", "median"}, u.velocity == UniformSlipSpec::Velocity::mean ? "mean" : "median") == "mean"
                   ? UniformSlipSpec::Velocity::mean
                   : UniformSlipSpec::Velocity::median;
  u.velocity_threshold = r.number_or("velocity_threshold", u.velocity_threshold, Range::positive());
  u.velocity_window = r.number_or("velocity_window", u.velocity_window, Range::non_negative());
  u.moved_fraction = r.number_or("moved_fraction", u.moved_fraction, Range::open_closed(0.0, 1.0));
  u.forget_contact_history = r.boolean_or("forget_contact_history", u.forget_contact_history);
  u.distance_diameters = r.number_or("distance_diameters", u.distance_diameters, Range::positive());
}

void read_creep_onset(const MapReader& b, CreepOnsetSpec& c) {
  b.allow_only({"enabled", "slip_distance_diameters", "slip_velocity", "low_deg", "high_deg", "tolerance_deg",
                "trial_rate_deg_per_s", "hold_time"});
  c.enabled = b.boolean_or("enabled", c.enabled);
  c.slip_distance_diameters = b.number_or("slip_distance_diameters", c.slip_distance_diameters, Range::positive());
  c.slip_velocity = b.number_or("slip_velocity", c.slip_velocity, Range::non_negative());
  c.low_deg = b.number_or("low_deg", c.low_deg, Range::half_open(0.0, 90.0));
  c.high_deg = b.number_or("high_deg", c.high_deg, Range::open_closed(0.0, 90.0));
  if (!(c.high_deg > c.low_deg))
    throw b.error("high_deg", "an angle above low_deg (" + io::format_number(c.low_deg) + ")",
                  io::format_number(c.high_deg));
  c.tolerance_deg = b.number_or("tolerance_deg", c.tolerance_deg, Range::positive());
  c.trial_rate_deg_per_s = b.number_or("trial_rate_deg_per_s", c.trial_rate_deg_per_s, Range::non_negative());
  c.hold_time = b.number_or("hold_time", c.hold_time, Range::positive());
}

}  // namespace

SlipConfig parse_slip_config(const io::YamlDocument& doc) {
  const MapReader root = MapReader::root(doc);
  root.allow_only({"description", "materials", "powder", "timestep", "timestep_rayleigh_fraction", "seed",
                   "plate", "layer", "settle", "onset"});
  if (root.has("description")) root.string("description");
  SlipConfig out;
  out.file = doc.file;
  out.resolved_yaml = io::to_yaml_text(doc.root);
  const MapReader plate = root.map("plate");
  plate.allow_only({"material", "surface"});
  Common c = read_common(root, plate, out.wall_material_name);
  out.powder = c.powder;
  out.seed = c.seed;
  SlipSetup& s = out.setup;
  s.plate_surface = plate.choice("surface", {"smooth", "glued_layer"}, "glued_layer") == "smooth" ? PlateSurface::smooth
                                                                                          : PlateSurface::glued_layer;
  if (root.has("layer")) read_layer(root.map("layer"), out.powder, s.layer);
  s.settle = read_settle(root, s.settle);
  if (root.has("onset")) {
    const MapReader m = root.map("onset");
    m.allow_only({"check_interval", "uniform_slip", "creep_onset"});
    s.check_interval = m.number_or("check_interval", s.check_interval, Range::positive());
    if (m.has("uniform_slip")) read_uniform_slip(m.map("uniform_slip"), s.uniform);
    if (m.has("creep_onset")) read_creep_onset(m.map("creep_onset"), s.creep);
  }
  check(root, s);
  io::check_particle_memory(static_cast<double>(slip_particle_count(out.powder, s)), root.location("layer"),
                            "a layer of " + io::format_number(s.layer.length_diameters) + " x " +
                                io::format_number(s.layer.width_diameters) + " x " +
                                io::format_number(s.layer.thickness_diameters) + " mean diameters");
  return out;
}

SlipConfig load_slip_config(const std::string& path, const std::vector<io::Assignment>& settings) {
  io::YamlDocument doc = io::load_yaml_file(path);
  io::apply_overrides(doc, settings);
  return parse_slip_config(doc);
}

}  // namespace pb::calibration
