#include "studies/spread_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "io/input_error.hpp"
#include "io/material_schema.hpp"
#include "studies/sweep_points.hpp"

namespace pb::studies {

using io::describe_node;
using io::InputError;
using io::Location;
using io::MapReader;
using io::Range;

namespace {

std::string significant(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  std::string t = s.str();
  std::replace(t.begin(), t.end(), '.', 'p');
  std::replace(t.begin(), t.end(), '+', '_');
  return t;
}

RestCriterion read_rest(const MapReader& m, const RestCriterion& fallback) {
  m.allow_only({"rest_energy_per_particle", "rest_window_s", "max_time_s"});
  RestCriterion r;
  r.energy_per_particle =
      m.number_or("rest_energy_per_particle", fallback.energy_per_particle, Range::positive());
  r.window = m.number_or("rest_window_s", fallback.window, Range::positive());
  r.max_time = m.number_or("max_time_s", fallback.max_time, Range::positive());
  if (!(r.max_time > r.window))
    throw m.error("max_time_s", "a time above rest_window_s = " + io::format_number(r.window),
                  io::format_number(r.max_time));
  return r;
}

// The checks a heap sample must pass (analysis.heap_*): a size in particles and in mass, the
// fit's residual and its distance from the blade's face in mean diameters.
void read_heap_checks(const MapReader& a, HeapChecks& c) {
  if (a.has("heap_min_particles"))
    c.min_particles = static_cast<std::size_t>(a.integer("heap_min_particles", 0, 100000000));
  c.min_mass = a.number_or("heap_min_mass_kg", c.min_mass, Range::non_negative());
  c.max_residual_diameters =
      a.number_or("heap_max_residual_diameters", c.max_residual_diameters, Range::positive());
  c.face_margin_diameters =
      a.number_or("heap_face_margin_diameters", c.face_margin_diameters, Range::non_negative());
}

SpreadingGeometry read_geometry(const MapReader& root) {
  SpreadingGeometry g;
  if (!root.has("geometry")) return g;
  const MapReader m = root.map("geometry");
  if (m.has("layer_gap"))
    throw m.error("layer_gap", "no layer_gap here: the layer gap is swept (sweep.layer_gaps_m)",
                  describe_node(m.value("layer_gap")));
  m.allow_only({"length_x", "width_y", "height_z", "accumulation_length", "zone_gap", "deposition_length",
                "blade_width", "reservoir", "reservoir_depth", "accumulation_start", "blade_start_clearance",
                "fillet_radius", "blade_fillet_radius", "blade_clearance", "blade_overrun"});
  const Range pos = Range::positive(), nonneg = Range::non_negative();
  g.length_x = m.number_or("length_x", g.length_x, pos);
  g.width_y = m.number_or("width_y", g.width_y, pos);
  g.height_z = m.number_or("height_z", g.height_z, pos);
  g.accumulation_length = m.number_or("accumulation_length", g.accumulation_length, pos);
  g.zone_gap = m.number_or("zone_gap", g.zone_gap, pos);
  g.deposition_length = m.number_or("deposition_length", g.deposition_length, pos);
  g.blade_width = m.number_or("blade_width", g.blade_width, pos);
  g.reservoir = m.choice("reservoir", {"pocket", "heap"}, "pocket") == "heap" ? FeedstockReading::heap
                                                                             : FeedstockReading::pocket;
  g.reservoir_depth = m.number_or("reservoir_depth", g.reservoir_depth, pos);
  g.accumulation_start = m.number_or("accumulation_start", g.accumulation_start, pos);
  g.blade_start_clearance = m.number_or("blade_start_clearance", g.blade_start_clearance, nonneg);
  g.fillet_radius = m.number_or("fillet_radius", g.fillet_radius, nonneg);
  g.blade_fillet_radius = m.number_or("blade_fillet_radius", g.blade_fillet_radius, nonneg);
  g.blade_clearance = m.number_or("blade_clearance", g.blade_clearance, nonneg);
  g.blade_overrun = m.number_or("blade_overrun", g.blade_overrun, pos);
  return g;
}

// validate_geometry's messages start with the offending field's name.
void check_geometry(const MapReader& root, const SpreadingGeometry& g, const std::string& context) {
  try {
    validate_geometry(g);
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    const std::string field = message.substr(0, message.find(' '));
    const std::string key = field == "layer_gap" ? "sweep.layer_gaps_m" : "geometry." + field;
    Location where = root.location(field == "layer_gap" ? "sweep" : "geometry");
    where.key = key;
    throw InputError(where, message + context);
  }
}

std::vector<std::uint64_t> read_seeds(const MapReader& sweep) {
  std::vector<std::uint64_t> seeds;
  if (!sweep.has("seeds")) {
    const std::uint64_t first = sweep.has("first_seed") ? sweep.unsigned_integer("first_seed") : 1;
    for (std::uint64_t k = 0; k < 3; ++k) seeds.push_back(first + k);
    return seeds;
  }
  const YAML::Node node = sweep.value("seeds");
  if (node.IsSequence()) {
    if (sweep.has("first_seed"))
      throw sweep.error("first_seed", "no first_seed with a list of seeds",
                        describe_node(sweep.value("first_seed")));
    for (std::size_t k = 0; k < node.size(); ++k) {
      std::uint64_t v = 0;
      bool ok = node[k].IsScalar();
      if (ok) {
        try {
          v = node[k].as<std::uint64_t>();
        } catch (const YAML::Exception&) {
          ok = false;
        }
      }
      if (!ok || node[k].Scalar().find_first_not_of("0123456789") != std::string::npos)
        throw InputError(
            sweep.location_of(sweep.child_path("seeds") + "[" + std::to_string(k) + "]", node[k]),
            "a non-negative integer seed", describe_node(node[k]));
      if (std::find(seeds.begin(), seeds.end(), v) != seeds.end())
        throw sweep.error("seeds", "distinct seeds", describe_node(node));
      seeds.push_back(v);
    }
    if (seeds.empty()) throw sweep.error("seeds", "at least one seed", "an empty list");
    return seeds;
  }
  const long long count = sweep.integer("seeds", 1, 1000);
  const std::uint64_t first = sweep.has("first_seed") ? sweep.unsigned_integer("first_seed") : 1;
  for (long long k = 0; k < count; ++k) seeds.push_back(first + static_cast<std::uint64_t>(k));
  return seeds;
}

double mean_particle_volume(const std::vector<double>& diameters, const std::vector<double>& fractions) {
  double v = 0.0;
  for (std::size_t k = 0; k < diameters.size(); ++k) v += fractions[k] * std::numbers::pi / 6.0 * std::pow(diameters[k], 3);
  return v;
}

void check_distinct(const MapReader& m, const std::string& key, const std::vector<double>& v) {
  for (std::size_t a = 0; a < v.size(); ++a)
    for (std::size_t b = a + 1; b < v.size(); ++b)
      if (v[a] == v[b]) throw m.error(key, "distinct values", describe_node(m.value(key)));
}

}  // namespace

double SpreadConfig::mean_diameter() const {
  double m = 0.0;
  for (std::size_t k = 0; k < diameters.size(); ++k) m += number_fractions[k] * diameters[k];
  return m;
}

std::string group_name(double blade_speed, double layer_gap, const std::string& label) {
  return (label.empty() ? "" : label + "-") + "speed" + significant(blade_speed * 1e3) + "mm_s-gap" +
         significant(layer_gap * 1e6) + "um";
}

std::string case_name(double blade_speed, double layer_gap, std::uint64_t seed, const std::string& label) {
  return group_name(blade_speed, layer_gap, label) + "-seed" + std::to_string(seed);
}

std::vector<SpreadCase> SpreadConfig::cases() const {
  std::vector<SpreadCase> out;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const std::string& label = points[p].label;
    for (double u : blade_speeds)
      for (double gap : layer_gaps)
        for (std::uint64_t s : seeds)
          out.push_back({u, gap, s, case_name(u, gap, s, label), group_name(u, gap, label), p});
  }
  return out;
}

const SpreadConfig& SpreadConfig::config_for(const SpreadCase& c) const {
  if (c.point < points.size() && points[c.point].config) return *points[c.point].config;
  return *this;
}

SpreadingGeometry SpreadConfig::geometry_for(const SpreadCase& c) const {
  SpreadingGeometry g = config_for(c).geometry;
  g.layer_gap = c.layer_gap;
  return g;
}

std::vector<std::string> apply_calibration(io::YamlDocument& doc, const std::string& dir,
                                           std::vector<std::string>* warnings) {
  if (dir.empty()) throw InputError(Location{"", "--calibration", 0}, "a calibration folder (powderbed calibrate --out)", "''");
  const std::string path = (std::filesystem::path(dir) / "summary.json").string();
  if (!std::filesystem::is_regular_file(path))
    throw InputError(Location{path, "--calibration", 0}, "the summary.json of a calibration folder",
                     std::filesystem::is_directory(path) ? "a folder" : "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(Location{path, "--calibration", 0}, "cannot open the calibration summary");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(Location{path, "--calibration", 0}, "a calibration summary in JSON",
                     "text that is not JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const std::exception& e) {
    throw InputError(Location{path, "--calibration", 0}, "a readable calibration summary", "an unreadable file");
  }
  if (!j.is_object() || !j.contains("parameters") || !j["parameters"].is_object())
    throw InputError(Location{path, "parameters", 0},
                     "an object of material parameters, e.g. {\"sliding_friction\": 0.7}",
                     j.is_object() && j.contains("parameters") ? j["parameters"].type_name() : "nothing");
  if (!doc.root.IsMap() || !doc.root["materials"].IsMap() || !doc.root["materials"]["powder"].IsMap())
    throw InputError(Location{doc.file, "materials.powder", 0},
                     "a materials.powder map for the calibration to set", "nothing");
  const std::string expected = "a material parameter (" + io::material_parameter_list() + ")";
  std::vector<std::string> keys;
  // The fitted parameters, and the ones the calibration held fixed (e.g. mu_r): the study must
  // run with the set the angles were matched with, not with its own file's values.
  const auto apply = [&](const std::string& group) {
    if (!j.contains(group)) return;
    if (!j[group].is_object())
      throw InputError(Location{path, group, 0}, "an object of material parameters", j[group].type_name());
    for (const auto& [key, value] : j[group].items()) {
      const io::MaterialParameter* parameter = io::find_material_parameter(key);
      if (!parameter || key != parameter->key)
        throw InputError(Location{path, group + "." + key, 0}, expected, "'" + key + "'");
      // `powderbed calibrate` writes {"value": x, "std": ..., "lower": ..., "upper": ...}; a bare
      // number is accepted too (a hand-written set, or a fixed parameter).
      const nlohmann::json& v = value.is_object() && value.contains("value") ? value["value"] : value;
      if (!v.is_number())
        throw InputError(Location{path, group + "." + key, 0}, "a number or {\"value\": number}", value.dump());
      const std::string assignment = "materials.powder." + key + "=" + io::format_number(v.get<double>());
      doc.overrides.push_back({io::apply_override(doc.root, assignment, path), path});
      keys.push_back(key);
    }
  };
  apply("parameters");
  apply("fixed_parameters");
  // What the calibration warned of (a parameter at a bound, a target not met, no convergence)
  // travels with the set it fitted.
  if (warnings) {
    if (j.contains("converged") && j["converged"].is_boolean() && !j["converged"].get<bool>())
      warnings->push_back("the calibration did not converge: the fitted set does not meet its targets within tolerance");
    if (j.contains("notes") && j["notes"].is_array())
      for (const auto& n : j["notes"])
        if (n.is_string()) warnings->push_back("calibration: " + n.get<std::string>());
  }
  return keys;
}

namespace {

// Materials: powder (required) and wall (optional; the powder's material by default).
void read_materials(const MapReader& root, SpreadConfig& c) {
  const MapReader mats = root.map("materials");
  mats.allow_only({"powder", "wall"});
  c.powder = io::read_material("powder", mats.map("powder"));
  if (mats.has("wall")) {
    c.wall = io::read_material("wall", mats.map("wall"));
    c.wall_is_powder = false;
    if (c.wall.cohesion_model != c.powder.cohesion_model)
      throw mats.map("wall").error(
          "cohesion_model",
          std::string("the powder's cohesion model (") + to_string(c.powder.cohesion_model) + ")",
          to_string(c.wall.cohesion_model));
  } else {
    c.wall = c.powder;
    c.wall.name = "wall";
  }
}

void read_distribution(const MapReader& root, SpreadConfig& c) {
  const MapReader dist = root.map("distribution");
  dist.allow_only({"diameters", "number_fractions"});
  c.diameters = dist.numbers("diameters", Range::positive());
  c.number_fractions = dist.numbers("number_fractions", Range::closed(0.0, 1.0));
  if (c.number_fractions.size() != c.diameters.size())
    throw dist.error("number_fractions",
                     "one fraction per diameter (" + std::to_string(c.diameters.size()) + ")",
                     describe_node(dist.value("number_fractions")));
  const double sum = std::accumulate(c.number_fractions.begin(), c.number_fractions.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-6)
    throw dist.error("number_fractions", "fractions summing to 1", "a sum of " + io::format_number(sum));
}

double smallest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double largest(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// Time step: exactly one of timestep / timestep_rayleigh_fraction, on the smallest particle; the
// list skin and the overlap limit.
void read_timestep(const MapReader& root, SpreadConfig& c) {
  const bool given = root.has("timestep"), fraction = root.has("timestep_rayleigh_fraction");
  if (given == fraction)
    throw root.error(given ? "timestep_rayleigh_fraction" : "timestep",
                     "exactly one of timestep, timestep_rayleigh_fraction", given ? "both" : "nothing");
  const std::string key = given ? "timestep" : "timestep_rayleigh_fraction";
  const double v = root.number(key, Range::positive());
  try {
    c.timestep = choose_timestep(given ? v : 0.0, given ? 0.0 : v, 0.5 * smallest(c.diameters), c.powder);
  } catch (const std::invalid_argument& e) {
    throw root.error(key, e.what());
  }
  c.skin = root.number_or("skin", 0.0, Range::positive());
  c.max_overlap_fraction = root.number_or("max_overlap_fraction", 0.3, Range::open_closed(0.0, 1.0));
}

void read_crush(const MapReader& root, SpreadConfig& c) {
  if (!root.has("crush")) return;
  const MapReader m = root.map("crush");
  m.allow_only({"remove", "max_particles"});
  c.crush.remove = m.boolean_or("remove", true);
  if (m.has("max_particles")) c.crush.max_particles = static_cast<std::size_t>(m.integer("max_particles", 0, 1000000));
}

// The fill's particle count: given, or as many as fill the reservoir's footprint to height_m at
// the packing a settled bed of the powder reaches (0.56 for the paper's powder in its pocket).
void read_fill_count(const MapReader& f, SpreadConfig& c) {
  if (f.has("particles") == f.has("height_m"))
    throw f.error(f.has("particles") ? "height_m" : "particles", "exactly one of particles, height_m",
                  f.has("particles") ? "both" : "nothing");
  if (f.has("particles")) {
    c.particles = static_cast<std::size_t>(f.integer("particles", 1, 10000000));
    return;
  }
  c.fill_height = f.number("height_m", Range::positive());
  c.settled_packing = f.number_or("settled_packing", c.settled_packing, Range::open_closed(0.0, 0.74));
  const double count = c.fill_height * c.geometry.accumulation_length * c.geometry.width_y * c.settled_packing /
                       mean_particle_volume(c.diameters, c.number_fractions);
  if (!(count >= 1.0 && count <= 1e7))
    throw f.error("height_m", "a height holding 1 to 10 million particles", io::format_number(c.fill_height));
  c.particles = static_cast<std::size_t>(std::llround(count));
}

void read_fill(const MapReader& root, SpreadConfig& c) {
  const MapReader f = root.map("fill");
  f.allow_only({"particles", "height_m", "settled_packing", "cloud_packing", "remove_spill",
                "rest_energy_per_particle", "rest_window_s", "max_time_s"});
  c.remove_spill = f.boolean_or("remove_spill", true);
  read_fill_count(f, c);
  c.cloud_packing = f.number_or("cloud_packing", 0.30, Range::open_closed(0.0, 0.35));
  RestCriterion defaults;
  defaults.max_time = 0.05;
  RestCriterion r;
  r.energy_per_particle = f.number_or("rest_energy_per_particle", defaults.energy_per_particle, Range::positive());
  r.window = f.number_or("rest_window_s", defaults.window, Range::positive());
  r.max_time = f.number_or("max_time_s", defaults.max_time, Range::positive());
  if (!(r.max_time > r.window))
    throw f.error("max_time_s", "a time above rest_window_s = " + io::format_number(r.window),
                  io::format_number(r.max_time));
  c.fill_rest = r;
  // The cloud must fit under the domain's top.
  const double d_max = largest(c.diameters);
  const double mean_volume = mean_particle_volume(c.diameters, c.number_fractions);
  const double area = c.geometry.accumulation_length * c.geometry.width_y;
  const double height = static_cast<double>(c.particles) * mean_volume / (c.cloud_packing * area);
  const double floor = c.geometry.reservoir == FeedstockReading::heap ? c.geometry.reservoir_depth : 0.0;
  if (floor + height > c.geometry.height_z - d_max)
    throw f.error(f.has("particles") ? "particles" : "height_m",
                  "a cloud (" + io::format_number(height) + " m high at cloud_packing " +
                      io::format_number(c.cloud_packing) + " from z = " + io::format_number(floor) +
                      ") below the domain top height_z - largest diameter = " +
                      io::format_number(c.geometry.height_z - d_max) + " m: fewer particles or a denser cloud",
                  std::to_string(c.particles));
}

void read_heap_extractor(const MapReader& e, powder::ReposeExtractorOptions& x) {
  e.allow_only({"points", "band_low", "band_high", "resolution_m", "point_window_m"});
  x.points = static_cast<int>(e.has("points") ? e.integer("points", 2, 100) : 5);
  x.band_low = e.number_or("band_low", x.band_low, Range::half_open(0.0, 1.0));
  x.band_high = e.number_or("band_high", x.band_high, Range::open_closed(0.0, 1.0));
  if (!(x.band_high > x.band_low)) throw e.error("band_high", "a fraction above band_low", io::format_number(x.band_high));
  x.resolution = e.number_or("resolution_m", 0.0, Range::positive());
  x.point_window = e.number_or("point_window_m", 0.0, Range::positive());
}

void read_analysis(const MapReader& root, SpreadConfig& c) {
  if (root.has("analysis")) {
    const MapReader a = root.map("analysis");
    a.allow_only({"sub_regions", "surface_cell_m", "heap_window_m", "heap_sample_distance_m",
                  "heap_min_displacement_m", "heap_min_particles", "heap_min_mass_kg",
                  "heap_max_residual_diameters", "heap_face_margin_diameters", "plateau_tolerance_deg",
                  "plateau_travel_m", "heap_extractor"});
    SpreadAnalysisSettings& s = c.analysis;
    if (a.has("sub_regions")) s.sub_regions = static_cast<int>(a.integer("sub_regions", 1, 10000));
    s.surface_cell = a.number_or("surface_cell_m", 0.0, Range::positive());
    s.heap_window = a.number_or("heap_window_m", s.heap_window, Range::positive());
    s.heap_sample_distance = a.number_or("heap_sample_distance_m", s.heap_sample_distance, Range::positive());
    s.heap_min_displacement = a.number_or("heap_min_displacement_m", 0.0, Range::positive());
    read_heap_checks(a, s.heap_checks);
    s.plateau.tolerance_deg =
        a.number_or("plateau_tolerance_deg", s.plateau.tolerance_deg, Range::open_closed(0.0, 90.0));
    s.plateau.travel = a.number_or("plateau_travel_m", s.plateau.travel, Range::positive());
    if (a.has("heap_extractor")) read_heap_extractor(a.map("heap_extractor"), s.extractor);
  }
  if (!(c.analysis.heap_min_displacement > 0.0)) c.analysis.heap_min_displacement = c.mean_diameter();
}

// Every case's geometry must be buildable, and the periodic width must hold twice the
// neighbour cell (the engine's requirement).
void check_case_geometries(const MapReader& root, const SpreadConfig& c) {
  for (double gap : c.layer_gaps) {
    SpreadingGeometry g = c.geometry;
    g.layer_gap = gap;
    check_geometry(root, g, " (layer gap " + io::format_number(gap) + " m)");
  }
  const double d_max = largest(c.diameters);
  const double skin = c.skin > 0.0 ? c.skin : 0.2 * smallest(c.diameters);
  if (c.geometry.width_y < 2.0 * (d_max + skin)) {
    Location where = root.location("geometry");
    where.key = "geometry.width_y";
    throw InputError(where, "a periodic width >= " + io::format_number(2.0 * (d_max + skin)) +
                                " m (twice the largest diameter + skin)",
                     io::format_number(c.geometry.width_y));
  }
}

// Blade speeds x layer gaps x seeds; returns the cases per sweep point.
std::size_t read_sweep_axes(const MapReader& sweep, SpreadConfig& c) {
  sweep.allow_only({"blade_speeds_m_s", "layer_gaps_m", "seeds", "first_seed", "keys", "variants"});
  c.blade_speeds = sweep.numbers("blade_speeds_m_s", Range::positive());
  c.layer_gaps = sweep.numbers("layer_gaps_m", Range::positive());
  check_distinct(sweep, "blade_speeds_m_s", c.blade_speeds);
  check_distinct(sweep, "layer_gaps_m", c.layer_gaps);
  c.seeds = read_seeds(sweep);
  const std::size_t cases_per_point = c.blade_speeds.size() * c.layer_gaps.size() * c.seeds.size();
  if (cases_per_point > max_spread_cases)
    throw sweep.error("seeds", "a sweep of at most " + std::to_string(max_spread_cases) + " cases",
                      std::to_string(cases_per_point) + " cases (speeds x gaps x seeds)");
  return cases_per_point;
}

}  // namespace

SpreadConfig parse_spread_config(const io::YamlDocument& doc) {
  const MapReader root = MapReader::root(doc);
  root.allow_only({"description", "materials", "distribution", "geometry", "timestep",
                   "timestep_rayleigh_fraction", "skin", "max_overlap_fraction", "crush", "fill", "relax",
                   "analysis", "output", "sweep"});
  SpreadConfig c;
  c.file = doc.file;
  c.resolved_yaml = io::to_yaml_text(doc.root);
  {
    YAML::Node copy = YAML::Clone(doc.root);
    copy.remove("sweep");
    copy.remove("description");
    c.case_yaml = io::to_yaml_text(copy);
    for (const char* spread_only : {"analysis", "relax", "crush"}) copy.remove(spread_only);
    c.fill_yaml = io::to_yaml_text(copy);
  }
  if (root.has("description")) c.description = root.string("description");
  read_materials(root, c);
  read_distribution(root, c);
  c.geometry = read_geometry(root);
  read_timestep(root, c);
  read_crush(root, c);
  read_fill(root, c);
  c.relax_rest = root.has("relax") ? read_rest(root.map("relax"), RestCriterion{}) : RestCriterion{};
  read_analysis(root, c);
  if (root.has("output")) {
    const MapReader o = root.map("output");
    o.allow_only({"snapshot_interval_s"});
    c.snapshot_interval = o.number_or("snapshot_interval_s", 0.0, Range::positive());
  }
  const MapReader sweep = root.map("sweep");
  const std::size_t cases_per_point = read_sweep_axes(sweep, c);
  check_case_geometries(root, c);
  // The other swept keys: each point is this study with its settings, read by this schema.
  c.points = read_sweep_points(doc, sweep, cases_per_point);
  return c;
}

SpreadConfig load_spread_config(const std::string& path, const std::vector<io::Assignment>& settings,
                                const std::string& calibration_dir) {
  io::YamlDocument doc = io::load_yaml_file(path);
  io::apply_overrides(doc, settings);
  std::vector<std::string> keys, warnings;
  std::string source;
  if (!calibration_dir.empty()) {
    keys = apply_calibration(doc, calibration_dir, &warnings);
    source = (std::filesystem::path(calibration_dir) / "summary.json").string();
  }
  SpreadConfig c = parse_spread_config(doc);
  c.calibration_source = source;
  c.calibration_keys = keys;
  c.calibration_warnings = warnings;
  return c;
}

}  // namespace pb::studies
