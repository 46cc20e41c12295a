#pragma once
// The spreading study's config file (YAML, SI units; schema in data/paper/spreading.yaml) and
// the list of cases it defines. The sweep has points (the study file itself, or its named
// variants and every combination of the values of sweep.keys), and every (point, blade speed,
// layer gap, seed) is one case, one simulation.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "powder/repose_extractor.hpp"
#include "core/material.hpp"
#include "core/timestep.hpp"
#include "io/yaml_reader.hpp"
#include "studies/bed_analysis.hpp"
#include "studies/spreading_geometry.hpp"

namespace pb::studies {

// "At rest": mean kinetic energy per particle below the threshold for the window (studies::settle).
struct RestCriterion {
  double energy_per_particle = 1e-16;  // J
  double window = 1e-3;                // s
  double max_time = 0.05;              // s; the stage stops there even if not at rest
};

struct SpreadAnalysisSettings {
  int sub_regions = 15;
  double surface_cell = 0.0;                      // m; <= 0: a quarter of the smallest diameter
  double heap_window = 800e-6;                    // m ahead of the blade searched for the heap's surface
  double heap_sample_distance = 25e-6;            // m of blade travel between heap samples
  double heap_min_displacement = 0.0;             // m; <= 0: one mean diameter of the distribution
  HeapChecks heap_checks;                         // what a heap sample must pass for its angles to count
  PlateauSettings plateau;                        // where the series is steady
  powder::ReposeExtractorOptions extractor;  // points, bands, resolution, point window
};

// Particles wedged between the moving blade and a table corner: with mu_s 0.7 the frictional
// wedge locks and the rigid blade would crush them (the engine stops at max_overlap_fraction).
// When `remove` is set, such a particle (its overlap with a wall reaching the limit while the
// blade moves) is taken out of the run and logged; more than max_particles fails the case.
struct CrushSettings {
  bool remove = true;
  std::size_t max_particles = 100;
};

// One swept setting: a dotted key of the study file and the value it takes (YAML scalar text).
struct SweptSetting {
  std::string key;
  std::string value;
};

struct SpreadConfig;

// A point of the sweep besides speed, gap and seed: a variant (sweep.variants) and/or one value
// of every key of sweep.keys. The study file alone is the one point with no label.
struct SpreadPoint {
  std::string label;    // names its cases ("" for the study file itself)
  std::string variant;  // the variant's name, or ""
  std::vector<SweptSetting> settings;           // the variant's settings, then the keys' values
  std::vector<std::string> keys;                // the keys of sweep.keys among them
  std::shared_ptr<const SpreadConfig> config;  // the study with the settings applied (null: the study)
};

struct SpreadCase {
  double blade_speed = 0.0;  // m/s
  double layer_gap = 0.0;    // m
  std::uint64_t seed = 0;
  std::string name;   // directory name under DIR/cases
  std::string group;  // the (point, speed, gap) it belongs to
  std::size_t point = 0;  // index into SpreadConfig::points
};

struct SpreadConfig {
  std::string file;
  std::string calibration_source;             // DIR/summary.json whose parameters were applied, or ""
  std::vector<std::string> calibration_keys;  // the parameters taken from it
  std::vector<std::string> calibration_warnings;  // its notes, and whether it did not converge
  std::string resolved_yaml;                  // the config after --set and --calibration (rerun it)
  std::string case_yaml;                      // resolved_yaml without `sweep` and `description`: what a
                                              // case's result depends on besides (speed, gap, seed)
  std::string fill_yaml;                      // case_yaml without what only the spread reads (analysis,
                                              // relax, crush): what the fill depends on besides (gap, seed)
  std::string description;

  Material powder;
  Material wall;                         // the blade, the tables and the floor
  bool wall_is_powder = true;            // no `materials.wall`: the walls use the powder's material
  std::vector<double> diameters;         // m
  std::vector<double> number_fractions;  // sum to 1
  SpreadingGeometry geometry;            // layer_gap is set per case

  TimestepChoice timestep;
  double skin = 0.0;  // m; <= 0: the engine's default (0.2 x smallest diameter)
  double max_overlap_fraction = 0.3;
  CrushSettings crush;

  std::size_t particles = 4500;   // fill.particles, or from fill.height_m
  double fill_height = 0.0;       // m, fill.height_m (0: the count was given)
  double settled_packing = 0.56;  // solid fraction assumed to turn fill.height_m into a count
  double cloud_packing = 0.30;
  bool remove_spill = true;  // after the fill: delete the particles outside the reservoir's x range
  RestCriterion fill_rest;
  RestCriterion relax_rest;
  SpreadAnalysisSettings analysis;
  double snapshot_interval = 0.0;  // s of simulated time; 0: only the final state

  std::vector<double> blade_speeds;  // m/s
  std::vector<double> layer_gaps;    // m
  std::vector<std::uint64_t> seeds;
  std::vector<SpreadPoint> points;  // at least one

  double mean_diameter() const;           // number mean of the distribution
  std::vector<SpreadCase> cases() const;  // points x speeds x gaps x seeds, in that nesting order
  // The config a case runs with: its point's (the study's own for the unlabelled point).
  const SpreadConfig& config_for(const SpreadCase& c) const;
  SpreadingGeometry geometry_for(const SpreadCase& c) const;
};

// "speed20mm_s-gap100um-seed1" (mm/s and um, up to 4 significant digits), after the point's
// label if it has one ("heaped-speed20mm_s-gap100um-seed1").
std::string case_name(double blade_speed, double layer_gap, std::uint64_t seed, const std::string& label = "");
std::string group_name(double blade_speed, double layer_gap, const std::string& label = "");

// Reads the file, applies --set overrides, then the calibration (if calibration_dir is not empty:
// its summary.json's `parameters` object, keys = material parameter names, set on
// materials.powder and, when the walls share the powder's material, on the walls too).
// Every mistake is a one-line pb::io::InputError.
SpreadConfig load_spread_config(const std::string& path, const std::vector<io::Assignment>& settings = {},
                                const std::string& calibration_dir = "");
// The same from a parsed document (overrides and calibration already applied).
SpreadConfig parse_spread_config(const io::YamlDocument& doc);

// Applies DIR/summary.json's parameters to materials.powder of `doc`; returns the keys applied.
// `warnings` (optional) receives the calibration's notes and whether it failed to converge.
std::vector<std::string> apply_calibration(io::YamlDocument& doc, const std::string& calibration_dir,
                                           std::vector<std::string>* warnings = nullptr);

}  // namespace pb::studies
