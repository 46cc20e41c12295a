// Parsing of calibrate configs through io's MapReader (one-line InputErrors) and the real
// experiment evaluator.
#include "calibration/calibrate_config.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "core/fnv1a.hpp"
#include "io/material_schema.hpp"

namespace fs = std::filesystem;

namespace pb::calibration {

using io::MapReader;
using io::Range;

namespace {

// The parameter's key (sliding_friction for mu_s).
std::string canonical(const MapReader& m, const std::string& key) {
  if (const io::MaterialParameter* p = io::find_material_parameter(key)) return p->key;
  throw m.error(key, "a material parameter (" + io::material_parameter_list(true) + ")", key);
}

int nlopt_algorithm_from_string_checked(const std::string& name) {
  return static_cast<int>(nlopt_algorithm_from_string(name.c_str()));
}

std::string experiment_path(const MapReader& m, const std::string& base_file) {
  const std::string f = m.string("file");
  const fs::path rel = fs::path(base_file).parent_path() / f;
  if (fs::path(f).is_relative() && fs::exists(rel)) return rel.string();
  if (!fs::exists(f)) throw m.error("file", "an existing experiment config", f);
  return f;
}

// The experiment's `set:` list, each entry blamed at its own line of the calibration file.
std::vector<io::Assignment> overrides_of(const MapReader& m) {
  if (!m.has("set")) return {};
  return io::set_list(m.value("set"), m.location("set"));
}

// A target left out is the paper's angle; the user is told so (`notices`), never silently.
void read_targets(const MapReader& root, CalibrateSettings& s, const std::string& file, std::vector<std::string>& notices) {
  const auto paper = [&](int a) {
    return s.targets[a].name + " " + io::format_number(s.targets[a].angle_deg) + " deg";
  };
  if (!root.has("targets")) {
    notices.push_back("no targets in " + file + ": calibrating against the paper's angles (" + paper(0) + ", " +
                      paper(1) + ")");
    return;
  }
  const MapReader t = root.map("targets");
  t.allow_only({"repose", "slip"});
  for (int a = 0; a < 2; ++a) {
    if (!t.has(s.targets[a].name) || !t.map(s.targets[a].name).has("angle_deg"))
      notices.push_back("no targets." + s.targets[a].name + ".angle_deg in " + file + ": the paper's " + paper(a));
    if (!t.has(s.targets[a].name)) continue;
    const MapReader m = t.map(s.targets[a].name);
    m.allow_only({"angle_deg", "uncertainty_deg", "weight"});
    s.targets[a].angle_deg = m.number_or("angle_deg", s.targets[a].angle_deg, Range::open_closed(0, 90));
    s.targets[a].uncertainty_deg = m.number_or("uncertainty_deg", 1.0, Range::positive());
    s.targets[a].weight = m.number_or("weight", 1.0, Range::non_negative());
  }
}

// The values a material parameter can take (the materials' schema): bounds and fixed values of
// the calibration must lie in it.
Range physical_range(const std::string& name) { return io::find_material_parameter(name)->range; }

void read_parameters(const MapReader& root, CalibrateSettings& s) {
  if (!root.has("parameters")) {
    s.parameters = {{"sliding_friction", 0.1, 1.0}, {"cohesion_energy_density", 0.0, 2e5}};
    return;
  }
  for (const auto& [key, m] : root.named_maps("parameters")) {
    const std::string name = canonical(root.map("parameters"), key);
    if (m.has("fixed")) {
      m.allow_only({"fixed"});
      s.fixed.push_back({name, m.number("fixed", physical_range(name))});
      continue;
    }
    m.allow_only({"lower", "upper", "start"});
    FreeParameter p{name, m.number("lower", physical_range(name)), m.number("upper", physical_range(name))};
    if (!(p.upper > p.lower)) throw m.error("upper", "a number > lower (" + io::format_number(p.lower) + ")",
                                            io::format_number(p.upper));
    if (m.has("start")) p.start = m.number("start", Range::closed(p.lower, p.upper));
    s.parameters.push_back(p);
  }
  if (s.parameters.empty()) throw root.error("parameters", "at least one free parameter", "none");
}

void read_search(const MapReader& root, CalibrateSettings& s) {
  s.strategy = [&] {
    const std::string st = root.choice("strategy", {"grid", "nlopt", "surrogate", "newton"}, "surrogate");
    return st == "grid" ? Strategy::grid : st == "nlopt" ? Strategy::nlopt : st == "newton" ? Strategy::newton : Strategy::surrogate;
  }();
  s.initial_grid = s.strategy != Strategy::newton;  // newton starts from a local design
  if (root.has("grid")) {
    const MapReader g = root.map("grid");
    g.allow_only({"points"});
    const auto pts = g.numbers("points", Range::closed(1, 50), 1);
    s.grid_points.clear();
    for (double v : pts) {
      if (v != std::floor(v)) throw g.error("points", "a list of integers", io::format_number(v));
      s.grid_points.push_back(static_cast<int>(v));
    }
    if (s.grid_points.size() != s.parameters.size())
      throw g.error("points", "one count per free parameter (" + std::to_string(s.parameters.size()) + ")",
                    "a list of " + std::to_string(s.grid_points.size()));
  } else {
    s.grid_points.assign(s.parameters.size(), 3);
  }
  if (root.has("search")) {
    const MapReader m = root.map("search");
    m.allow_only({"max_evaluations", "initial_grid", "tolerance_rel", "step", "trust"});
    if (m.has("max_evaluations")) s.max_evaluations = static_cast<int>(m.integer("max_evaluations", 0, 100000));
    s.initial_grid = m.boolean_or("initial_grid", s.initial_grid);
    s.tolerance_rel = m.number_or("tolerance_rel", s.tolerance_rel, Range::positive());
    s.newton_step = m.number_or("step", s.newton_step, Range::open_closed(0.0, 0.5));
    s.newton_trust = m.number_or("trust", s.newton_trust, Range::open_closed(0.0, 1.0));
  }
  if (root.has("nlopt")) {
    const MapReader m = root.map("nlopt");
    m.allow_only({"algorithm", "xtol_rel", "ftol_abs"});
    s.nlopt_algorithm = m.string_or("algorithm", s.nlopt_algorithm);
    if (nlopt_algorithm_from_string_checked(s.nlopt_algorithm) < 0)
      throw m.error("algorithm", "an NLopt algorithm name (e.g. LN_BOBYQA, LN_NELDERMEAD, GN_DIRECT_L)",
                    s.nlopt_algorithm);
    s.xtol_rel = m.number_or("xtol_rel", s.xtol_rel, Range::positive());
    s.ftol_abs = m.number_or("ftol_abs", s.ftol_abs, Range::positive());
  }
  if (root.has("parallel")) {
    const MapReader m = root.map("parallel");
    m.allow_only({"evaluations", "threads"});
    if (m.has("evaluations")) s.parallel_evaluations = static_cast<int>(m.integer("evaluations", 1, 4096));
    if (m.has("threads")) s.threads = static_cast<int>(m.integer("threads", 0, 4096));
  }
}

}  // namespace

CalibrateConfig parse_calibrate_config(const io::YamlDocument& doc) {
  const MapReader root = MapReader::root(doc);
  root.allow_only({"description", "experiments", "targets", "parameters", "seeds", "strategy", "grid", "search",
                   "nlopt", "parallel"});
  CalibrateConfig c;
  c.file = doc.file;
  c.resolved_yaml = io::to_yaml_text(doc.root);
  const MapReader ex = root.map("experiments");
  ex.allow_only({"repose", "slip"});
  const MapReader rm = ex.map("repose"), sm = ex.map("slip");
  rm.allow_only({"file", "set"});
  sm.allow_only({"file", "set"});
  c.repose = load_repose_config(experiment_path(rm, doc.file), overrides_of(rm));
  c.slip = load_slip_config(experiment_path(sm, doc.file), overrides_of(sm));
  CalibrateSettings& s = c.settings;
  read_targets(root, s, doc.file, c.notices);
  read_parameters(root, s);
  if (root.has("seeds")) {
    s.seeds.clear();
    for (double v : root.numbers("seeds", Range::non_negative(), 1)) {
      if (v != std::floor(v)) throw root.error("seeds", "a list of non-negative integers", io::format_number(v));
      if (std::find(s.seeds.begin(), s.seeds.end(), static_cast<std::uint64_t>(v)) != s.seeds.end())
        throw root.error("seeds", "distinct seeds", io::format_number(v) + " twice");
      s.seeds.push_back(static_cast<std::uint64_t>(v));
    }
  }
  read_search(root, s);
  Fnv1a h;
  h.add(c.repose.resolved_yaml).add(c.slip.resolved_yaml);
  for (const auto& f : s.fixed) h.add(f.name + "=" + io::format_number(f.value));
  s.experiment_hash = h.hex();
  return c;
}

CalibrateConfig load_calibrate_config(const std::string& path, const std::vector<io::Assignment>& settings) {
  io::YamlDocument doc = io::load_yaml_file(path);
  io::apply_overrides(doc, settings);
  return parse_calibrate_config(doc);
}

void set_material_parameter(powder::PowderSpec& spec, const std::string& wall_material, const std::string& name,
                            double value) {
  const bool wall = wall_material == spec.powder.name;
  const io::MaterialParameter* parameter = io::find_material_parameter(name);
  if (!parameter) throw std::invalid_argument("unknown material parameter " + name);
  spec.powder.*parameter->member = value;
  if (wall) spec.wall.*parameter->member = value;
}

std::string describe_point(const CalibrateSettings& s, const std::vector<double>& x) {
  std::string out;
  for (std::size_t j = 0; j < x.size() && j < s.parameters.size(); ++j)
    out += (j ? ", " : "") + s.parameters[j].name + " " + io::format_number(x[j]);
  return out;
}

AnglesFn make_experiment_angles(const CalibrateConfig& c) {
  return [c](const std::vector<double>& x, std::uint64_t seed) -> std::array<double, 2> {
    powder::PowderSpec rp = c.repose.powder, sp = c.slip.powder;
    for (const auto& f : c.settings.fixed) {
      set_material_parameter(rp, c.repose.wall_material_name, f.name, f.value);
      set_material_parameter(sp, c.slip.wall_material_name, f.name, f.value);
    }
    for (std::size_t j = 0; j < x.size(); ++j) {
      set_material_parameter(rp, c.repose.wall_material_name, c.settings.parameters[j].name, x[j]);
      set_material_parameter(sp, c.slip.wall_material_name, c.settings.parameters[j].name, x[j]);
    }
    const ReposeResult r = run_repose(rp, c.repose.setup, seed);
    // A pile the reading cannot measure is an unmeasurable angle (NaN), a poor point for the search.
    if (!r.angle_valid)
      std::fprintf(stderr, "powderbed: calibrate: the angle of repose is not measurable at %s, seed %llu: %s\n",
                   describe_point(c.settings, x).c_str(), static_cast<unsigned long long>(seed),
                   r.extraction.problem.c_str());
    const SlipResult s = run_slip(sp, c.slip.setup, seed);
    return {r.angle_valid ? r.angle_deg : std::numeric_limits<double>::quiet_NaN(), s.angle_deg};
  };
}

}  // namespace pb::calibration
