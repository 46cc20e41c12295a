// Aggregation of a spreading study: DIR/summary.json from the finished cases' result.json files
// (mean and sample standard deviation over the seeds), read back from disk.
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "io/json_writer.hpp"
#include "io/version.hpp"
#include "studies/bed_analysis.hpp"
#include "studies/spread_study.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace pb::studies {

// ---------------------------------------------------------------- aggregation

namespace {

json mean_std_json(const std::vector<double>& v) {
  const MeanStd m = mean_std(v);
  return {{"mean", m.count ? json(m.mean) : json(nullptr)}, {"std", m.std}, {"n", m.count}};
}

// Per-sub-region mean and std over the results; `skip_empty` leaves out seeds whose sub-region
// holds no particle (the mean diameter is undefined there; density and thickness are 0).
json per_slice(const std::vector<const json*>& results, const char* key, bool skip_empty, int slices) {
  json mean = json::array(), std = json::array(), n = json::array();
  for (int k = 0; k < slices; ++k) {
    std::vector<double> v;
    for (const json* r : results) {
      const json& bed = (*r)["bed"];
      if (!bed.contains(key) || bed[key].size() <= static_cast<std::size_t>(k)) continue;
      if (skip_empty && bed["particles"][k].get<std::size_t>() == 0) continue;
      v.push_back(bed[key][k].get<double>());
    }
    const MeanStd m = mean_std(v);
    mean.push_back(m.count ? m.mean : 0.0);
    std.push_back(m.std);
    n.push_back(m.count);
  }
  return {{"mean", mean}, {"std", std}, {"n", n}};
}

void add_if_number(const json& object, const char* key, std::vector<double>& values) {
  if (object.contains(key) && object[key].is_number()) values.push_back(object[key].get<double>());
}

// A result is of the group it names; one without a group name (written by hand) is of the
// study's own point by its speed and gap.
bool belongs(const json& r, const std::string& group, const std::string& label, double speed, double gap) {
  if (r.contains("group") && r["group"].is_string()) return r["group"].get<std::string>() == group;
  return label.empty() && r.value("blade_speed_m_s", -1.0) == speed && r.value("layer_gap_m", -1.0) == gap;
}

}  // namespace

json aggregate_spread(const SpreadConfig& study, const std::vector<json>& results) {
  json cases = json::array();
  for (const SpreadPoint& point : study.points)
  for (double u : study.blade_speeds)
    for (double gap : study.layer_gaps) {
      const SpreadConfig& cfg = point.config ? *point.config : study;
      const std::string name = group_name(u, gap, point.label);
      std::vector<const json*> mine;
      json seeds = json::array(), missing = json::array(), walls = json::array();
      for (std::uint64_t s : cfg.seeds) {
        const json* found = nullptr;
        for (const json& r : results)
          if (belongs(r, name, point.label, u, gap) && r.value("seed", std::uint64_t{0}) == s && r.contains("bed"))
            found = &r;
        if (found) {
          mine.push_back(found);
          seeds.push_back(s);
          walls.push_back((*found)["wall_time_s"]);
        } else {
          missing.push_back(s);
        }
      }
      std::vector<double> mass_fraction, d_before, d_after, angle, chord, heap_mass, wall;
      for (const json* r : mine) {
        mass_fraction.push_back((*r)["reservoir"]["mass_fraction"].get<double>());
        d_before.push_back((*r)["reservoir"]["mean_diameter_before_m"].get<double>());
        d_after.push_back((*r)["reservoir"]["mean_diameter_after_m"].get<double>());
        // A case without a plateau has no steady angle: it is left out of the mean.
        add_if_number((*r)["heap"], "steady_angle_deg", angle);
        add_if_number((*r)["heap"], "steady_chord_angle_deg", chord);
        heap_mass.push_back((*r)["heap"]["mass_at_deposition_start_kg"].get<double>());
        wall.push_back((*r)["wall_time_s"].get<double>());
      }
      json centres = json::array();
      const double begin =
          cfg.geometry.accumulation_start + cfg.geometry.accumulation_length + cfg.geometry.zone_gap;
      const double dx = cfg.geometry.deposition_length / cfg.analysis.sub_regions;
      for (int k = 0; k < cfg.analysis.sub_regions; ++k) centres.push_back(begin + (k + 0.5) * dx);
      const MeanStd before = mean_std(d_before), after = mean_std(d_after);
      json entry;
      entry["name"] = name;
      entry["point"] = point.label;
      entry["variant"] = point.variant;
      entry["swept"] = swept_json(point);
      entry["sweep_keys"] = point.keys;
      entry["blade_speed_m_s"] = u;
      entry["layer_gap_m"] = gap;
      entry["seeds"] = seeds;
      entry["missing_seeds"] = missing;
      entry["sub_region_x_centre_m"] = centres;
      entry["relative_density"] = per_slice(mine, "relative_density", false, cfg.analysis.sub_regions);
      entry["layer_thickness_m"] = per_slice(mine, "layer_thickness_m", false, cfg.analysis.sub_regions);
      entry["mean_diameter_m"] = per_slice(mine, "mean_diameter_m", true, cfg.analysis.sub_regions);
      entry["reservoir_mass_fraction"] = mean_std_json(mass_fraction);
      entry["reservoir_mean_diameter_m"] = {{"before", before.count ? json(before.mean) : json(nullptr)},
                                            {"after", after.count ? json(after.mean) : json(nullptr)},
                                            {"before_std", before.std},
                                            {"after_std", after.std}};
      entry["dynamic_repose_deg"] = mean_std_json(angle);
      entry["dynamic_repose_chord_deg"] = mean_std_json(chord);
      entry["heap_mass_at_deposition_start_kg"] = mean_std_json(heap_mass);
      entry["wall_time_s"] = std::accumulate(wall.begin(), wall.end(), 0.0);
      entry["wall_time_s_per_seed"] = walls;
      cases.push_back(entry);
    }
  return cases;
}

json write_spread_summary(const SpreadConfig& cfg, const std::string& out_dir) {
  std::vector<json> results;
  for (const SpreadCase& c : cfg.cases()) {
    const std::string dir = case_directory(out_dir, c);
    if (!case_finished(cfg, c, dir)) continue;
    const std::string path = (fs::path(dir) / "result.json").string();
    json r = io::read_json_file(path);
    // A finished result copied in under another name (a study's case taken into a variant of
    // the same config: the same case key) is renamed to the case it now is, on disk too.
    const SpreadPoint& point = cfg.points.at(c.point);
    if (r.value("case", std::string()) != c.name || r.value("group", std::string()) != c.group ||
        r.value("point", std::string()) != point.label || !r.contains("swept")) {
      r["case"] = c.name;
      r["group"] = c.group;
      r["point"] = point.label;
      r["variant"] = point.variant;
      r["swept"] = swept_json(point);
      r["sweep_keys"] = point.keys;
      io::write_json_file(path, r);
    }
    results.push_back(std::move(r));
  }
  json summary;
  summary["study"] = "spreading";
  summary["config_file"] = cfg.file;
  summary["calibration"] = cfg.calibration_source;
  summary["calibration_parameters"] = cfg.calibration_keys;
  summary["calibration_warnings"] = cfg.calibration_warnings;
  summary["powderbed_version"] = version();
  summary["git_revision"] = git_revision();
  summary["command_line"] = command_line();
  summary["written_at"] = utc_time_now();
  summary["config"] = cfg.resolved_yaml;
  summary["statistics"] = "mean and sample standard deviation (n - 1) over the seeds found";
  summary["cases"] = aggregate_spread(cfg, results);
  io::write_json_file((fs::path(out_dir) / "summary.json").string(), summary);
  return summary;
}

}  // namespace pb::studies
