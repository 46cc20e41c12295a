// Malformed input, table-driven: every command of the real binary fed broken files, overrides,
// flags, output folders, calibration summaries and checkpoints. Each row must be refused up front:
// the expected exit code (2: bad input), one `powderbed: error: ...` line on stderr naming the
// key, flag or file at fault (no raw library text), nothing on stdout, nothing written into the
// row's folder, and within a few seconds (the child is killed at row_timeout_s).
//
// POWDERBED_FUZZ_VERBOSE=1 prints every row's stderr.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "io/checkpoint_file.hpp"
#include "io/hdf5_handle.hpp"
#include "io/hdf5_writer.hpp"
#include "io/scene.hpp"
#include "support/files.hpp"
#include "support/scenes.hpp"

namespace fs = std::filesystem;
using pbtest::read_text;

namespace {

constexpr double row_timeout_s = 10.0;   // a row's child is killed after this (a refusal takes 0.1 s)
constexpr double table_budget_s = 90.0;  // the whole of FuzzTable (about 0.1-0.5 s a row)

using pbtest::tiny_scene;

std::string source_dir() { return POWDERBED_SOURCE_DIR; }

// A preset of data/quick (read at run time, so the rows follow the presets' schema).
std::string quick(const std::string& name) {
  const std::string text = read_text(fs::path(source_dir()) / "data" / "quick" / name);
  if (text.empty()) throw std::logic_error("cannot read data/quick/" + name);
  return text;
}

// `text` with its first `from` replaced by `to`; `from` must occur (a preset that changed shape
// fails loudly here instead of silently testing something else).
std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("fixture edit: '" + from + "' not found");
  return text.replace(at, from.size(), to);
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// {dir}: the row's folder; {out}: {dir}/out; {src}: the source tree.
std::string expand(const std::string& s, const fs::path& dir) {
  return replace_all(replace_all(replace_all(s, "{out}", (dir / "out").string()), "{dir}", dir.string()), "{src}",
                     source_dir());
}

// ---- Fixtures: files written into the row's fresh folder before it runs ----

struct Fixture {
  std::string name;                                 // relative to the row's folder
  std::function<void(const fs::path& path, const fs::path& dir)> write;
};

void write_file(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// A text file; {dir}, {out} and {src} in it are expanded.
Fixture text(const std::string& name, const std::string& content) {
  return {name, [content](const fs::path& p, const fs::path& dir) { write_file(p, expand(content, dir)); }};
}

Fixture scene(const std::string& content, const std::string& name = "scene.yaml") { return text(name, content); }

Fixture folder(const std::string& name) {
  return {name, [](const fs::path& p, const fs::path&) { fs::create_directories(p); }};
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::string out(n, '\0');
  for (char& c : out) c = static_cast<char>(gen() & 0xff);
  return out;
}

Fixture bytes(const std::string& name, const std::string& content) {
  return {name, [content](const fs::path& p, const fs::path&) { write_file(p, content); }};
}

// The HDF5 superblock signature followed by garbage: looks like HDF5 to a quick check.
std::string fake_hdf5(std::size_t n) { return std::string("\x89HDF\r\n\x1a\n", 8) + random_bytes(n, 7); }

// A real checkpoint of the tiny scene ({dir}/scene.yaml, which the row must write first), as
// `powderbed run` writes it after the first step, then changed by `damage`.
enum class Damage { none, truncate_half, truncate_header, flip_middle, format_version, short_arrays, nan_positions };

pb::io::Checkpoint tiny_checkpoint(const fs::path& dir, Damage damage) {
  const pb::io::SceneConfig scene = pb::io::load_scene((dir / "scene.yaml").string());
  std::unique_ptr<pb::Simulation> sim = pb::io::build_simulation(scene);
  sim->prepare();
  sim->run(10);
  pb::io::Checkpoint c;
  c.state = sim->save_state();
  c.scene = scene.resolved_yaml;
  c.counters = {{"particle_steps", 200.0}, {"wall_time_s", 0.01}, {"setup_wall_time_s", 0.01},
                {"initial_particles", 20.0}};
  if (damage == Damage::short_arrays) c.state.particles.velocity.pop_back();
  if (damage == Damage::nan_positions)
    for (auto& x : c.state.particles.position) x = pb::Vec3::Constant(std::nan(""));
  return c;
}

Fixture checkpoint(Damage damage, const std::string& name = "out/checkpoint.h5") {
  return {name, [damage](const fs::path& p, const fs::path& dir) {
            fs::create_directories(p.parent_path());
            pb::io::write_checkpoint(p.string(), tiny_checkpoint(dir, damage));
            const auto size = fs::file_size(p);
            if (damage == Damage::truncate_half) fs::resize_file(p, size / 2);
            if (damage == Damage::truncate_header) fs::resize_file(p, 100);
            if (damage == Damage::flip_middle) {
              std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
              f.seekp(static_cast<std::streamoff>(size / 3));
              const std::string garbage = random_bytes(size / 3, 11);
              f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
            }
            if (damage == Damage::format_version) {
              using pb::io::detail::H5Handle;
              pb::io::detail::h5_silence_errors();
              const H5Handle file(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "open checkpoint");
              const H5Handle attr(H5Aopen(file, "format_version", H5P_DEFAULT), H5Aclose, "open format_version");
              const int version = 99;
              pb::io::detail::h5_check(H5Awrite(attr, H5T_NATIVE_INT32, &version), "write format_version");
            }
          }};
}

// An HDF5 file of another kind in the checkpoint's place: a particle state (final.h5's format).
Fixture foreign_hdf5(const std::string& name = "out/checkpoint.h5") {
  return {name, [](const fs::path& p, const fs::path& dir) {
            fs::create_directories(p.parent_path());
            const pb::io::SceneConfig scene = pb::io::load_scene((dir / "scene.yaml").string());
            std::unique_ptr<pb::Simulation> sim = pb::io::build_simulation(scene);
            pb::io::write_particle_state(p.string(), pb::io::capture_state(*sim, scene.resolved_yaml, scene.seeds()));
          }};
}

// ---- Rows ----

struct Row {
  std::string name;
  std::string category;
  std::string args;  // after `powderbed`; {dir}, {out}, {src} expanded
  std::vector<Fixture> files;
  int code = 2;
  std::string says;    // must appear in the error line; {dir}, {out}, {src} expanded
};

// A calibrate file of the quick preset whose experiments are the quick presets (absolute paths).
std::string quick_calibrate() {
  std::string c = quick("calibrate.yaml");
  c = edit(c, "file: repose.yaml", "file: {src}/data/quick/repose.yaml");
  c = edit(c, "file: slip.yaml", "file: {src}/data/quick/slip.yaml");
  return c;
}

std::string tiny_with(const std::string& from, const std::string& to) { return edit(tiny_scene, from, to); }

// The tiny scene with its insertion replaced by explicit particles.
std::string tiny_particles(const std::string& particles) {
  std::string s = tiny_scene;
  return s.replace(s.find("insert:"), std::string::npos, "particles:\n" + particles);
}

const char* const run_tiny = "run {dir}/scene.yaml --out {out} --quiet";

std::vector<Row> scene_rows() {
  const std::string run = run_tiny;
  return {
      {"missing-file", "scene", "run {dir}/nope.yaml --out {out}", {}, 2, "{dir}/nope.yaml"},
      {"directory-as-file", "scene", run, {folder("scene.yaml")}, 2, "scene.yaml: expected a YAML file, got a directory"},
      {"empty-file", "scene", run, {scene("")}, 2, "{dir}/scene.yaml"},
      {"only-a-comment", "scene", run, {scene("# nothing here\n")}, 2, "{dir}/scene.yaml"},
      {"a-list-not-a-map", "scene", run, {scene("- materials\n- domain\n")}, 2, "scene.yaml:1: expected a map of settings"},
      {"a-bare-scalar", "scene", run, {scene("hello\n")}, 2, "scene.yaml:1: expected a map of settings"},
      {"random-bytes", "scene", run, {bytes("scene.yaml", random_bytes(4096, 1))}, 2, "{dir}/scene.yaml"},
      {"unclosed-quote-in-a-value", "scene", run,
       {scene(tiny_with("cohesion_energy_density: 9.0e4", "cohesion_energy_density: \"9.0e4"))}, 2,
       "scene.yaml:10: materials.powder.cohesion_energy_density"},
      {"unclosed-flow-list", "scene", run, {scene(tiny_with("gravity: [0, 0, -9.81]", "gravity: [0, 0, -9.81"))}, 2,
       "YAML syntax error"},
      {"tab-indentation", "scene", run, {scene(tiny_with("  powder:\n    density: 9187", "  powder:\n\tdensity: 9187"))},
       2, "YAML syntax error"},
      {"duplicate-top-key", "scene", run, {scene(std::string(tiny_scene) + "duration: 1.0e-4\n")}, 2,
       "duration: expected each key once in a map"},
      {"duplicate-material", "scene", run,
       {scene(tiny_with("materials:\n  powder:\n", "materials:\n  powder: {density: 1}\n  powder:\n"))}, 2,
       "materials.powder: expected each key once"},
      {"duplicate-nested-key", "scene", run, {scene(tiny_with("    density: 9187\n", "    density: 9187\n    density: 8000\n"))},
       2, "materials.powder.density: expected each key once"},
      {"unknown-top-key", "scene", run, {scene(std::string(tiny_scene) + "duraton: 1\n")}, 2,
       "duraton: expected one of description, materials"},
      {"key-typo-suggests", "scene", run, {scene(std::string(tiny_scene) + "duraton: 1\n")}, 2,
       "(did you mean 'duration'?)"},
      {"a-list-as-key", "scene", run, {scene(std::string(tiny_scene) + "? [a, b]\n: 1\n")}, 2,
       "unknown key '[a, b]'"},
      {"nested-too-deep", "scene", run,
       {scene(std::string(tiny_scene) + "extra: " + std::string(2000, '[') + std::string(2000, ']') + "\n")}, 2,
       "scene.yaml:24: YAML syntax error"},
      {"materials-empty", "scene", run, {scene(tiny_with("materials:\n  powder:\n", "materials: {}\nunused:\n  powder:\n"))},
       2, "unused"},
      {"materials-empty-map", "scene", run,
       {scene(std::string(tiny_scene).replace(0, std::string(tiny_scene).find("domain:"), "materials: {}\n"))}, 2,
       "materials"},
      {"poisson-ratio-0.5", "scene", run, {scene(tiny_with("poisson_ratio: 0.3", "poisson_ratio: 0.5"))}, 2,
       "materials.powder.poisson_ratio: expected a number in [0, 0.5)"},
      {"density-negative", "scene", run, {scene(tiny_with("density: 9187", "density: -9187"))}, 2,
       "materials.powder.density: expected a number > 0"},
      {"density-a-word", "scene", run, {scene(tiny_with("density: 9187", "density: heavy"))}, 2,
       "materials.powder.density"},
      {"restitution-zero", "scene", run, {scene(tiny_with("restitution: 0.7", "restitution: 0"))}, 2,
       "materials.powder.restitution"},
      {"material-key-typo", "scene", run, {scene(tiny_with("sliding_friction:", "sliding_fricton:"))}, 2,
       "did you mean 'sliding_friction'?"},
      {"cohesion-model-unknown", "scene", run,
       {scene(tiny_with("cohesion_energy_density: 9.0e4", "cohesion_energy_density: 9.0e4\n    cohesion_model: jkr"))}, 2,
       "materials.powder.cohesion_model: expected one of sjkr, sjkr2"},
      {"only-rigid-materials", "scene", run,
       {scene(tiny_with("cohesion_energy_density: 9.0e4", "cohesion_energy_density: 9.0e4\n    rigid: true"))}, 2,
       "non-rigid"},
      {"domain-missing", "scene", run, {scene(tiny_with("domain: {min: [0, 0, 0], max: [3.0e-4, 3.0e-4, 3.0e-4]}\n", ""))},
       2, "domain"},
      {"domain-max-below-min", "scene", run, {scene(tiny_with("max: [3.0e-4, 3.0e-4, 3.0e-4]", "max: [3.0e-4, -3.0e-4, 3.0e-4]"))},
       2, "domain.max"},
      {"domain-min-two-numbers", "scene", run, {scene(tiny_with("domain: {min: [0, 0, 0]", "domain: {min: [0, 0]"))}, 2,
       "domain.min: expected a list of 3 numbers"},
      {"domain-periodic-maybe", "scene", run,
       {scene(tiny_with("3.0e-4, 3.0e-4, 3.0e-4]}", "3.0e-4, 3.0e-4, 3.0e-4], periodic: [true, maybe, false]}"))}, 2,
       "domain.periodic"},
      {"gravity-two-numbers", "scene", run, {scene(tiny_with("gravity: [0, 0, -9.81]", "gravity: [0, -9.81]"))}, 2,
       "gravity"},
      {"wall-type-sphere", "scene", run, {scene(tiny_with("{type: plane,", "{type: sphere,"))}, 2, "walls[0].type"},
      {"wall-normal-zero", "scene", run, {scene(tiny_with("normal: [0, 0, 1]", "normal: [0, 0, 0]"))}, 2,
       "walls[0].normal: expected a non-zero direction"},
      {"wall-material-unknown", "scene", run, {scene(tiny_with("normal: [0, 0, 1]}", "normal: [0, 0, 1], material: steel}"))},
       2, "walls[0].material"},
      {"wall-stops-before-start", "scene", run,
       {scene(tiny_with("normal: [0, 0, 1]}", "normal: [0, 0, 1], move_start_s: 1.0e-4, move_stop_s: 1.0e-5}"))}, 2,
       "walls[0].move_stop_s"},
      {"walls-a-map", "scene", run,
       {scene(tiny_with("  - {type: plane, point: [0, 0, 0], normal: [0, 0, 1]}", "  floor: {type: plane}"))}, 2,
       "walls: expected a list of maps"},
      {"particle-outside-domain", "scene", run,
       {scene(tiny_particles("  - {diameter: 3.0e-5, position: [1.0e-4, 1.0e-4, 9.0e-4], material: powder}\n"))}, 2,
       "particles[0].position"},
      {"particle-diameter-negative", "scene", run,
       {scene(tiny_particles("  - {diameter: -3.0e-5, position: [1.0e-4, 1.0e-4, 1.0e-4], material: powder}\n"))}, 2,
       "particles[0].diameter"},
      {"particles-overlapping", "scene", run,
       {scene(tiny_particles("  - {diameter: 3.0e-5, position: [1.0e-4, 1.0e-4, 1.0e-4], material: powder}\n"
                             "  - {diameter: 3.0e-5, position: [1.1e-4, 1.0e-4, 1.0e-4], material: powder}\n"))},
       2, "particles[1].position"},
      {"particle-larger-than-domain", "scene", run,
       {scene(tiny_particles("  - {diameter: 1.0e-3, position: [1.0e-4, 1.0e-4, 1.0e-4], material: powder}\n"))}, 2,
       "domain.max"},
      {"no-particles-at-all", "scene", run, {scene(std::string(tiny_scene).substr(0, std::string(tiny_scene).find("insert:")))},
       2, "particles: expected at least one entry in particles or insert"},
      {"insert-count-zero", "scene", run, {scene(tiny_with("count: 20", "count: 0"))}, 2, "insert[0].count"},
      {"insert-count-fraction", "scene", run, {scene(tiny_with("count: 20", "count: 2.5"))}, 2, "insert[0].count"},
      {"insert-fractions-sum", "scene", run, {scene(tiny_with("number_fractions: [0.5, 0.5]", "number_fractions: [0.5, 0.4]"))},
       2, "insert[0].number_fractions: expected fractions summing to 1"},
      {"insert-fractions-count", "scene", run, {scene(tiny_with("number_fractions: [0.5, 0.5]", "number_fractions: [1.0]"))}, 2,
       "insert[0].number_fractions: expected one fraction per diameter"},
      {"insert-region-outside", "scene", run, {scene(tiny_with("max: [3.0e-4, 3.0e-4, 2.0e-4]", "max: [3.0e-4, 3.0e-4, 5.0e-4]"))},
       2, "insert[0].region.max"},
      {"insert-region-too-thin", "scene", run, {scene(tiny_with("max: [3.0e-4, 3.0e-4, 2.0e-4]", "max: [3.0e-4, 3.0e-4, 1.0e-5]"))},
       2, "insert[0].region"},
      {"insert-material-unknown", "scene", run, {scene(tiny_with("    material: powder", "    material: steel"))}, 2,
       "insert[0].material: expected a material defined under materials"},
      {"insert-seed-negative", "scene", run, {scene(tiny_with("seed: 3", "seed: -3"))}, 2,
       "insert[0].seed: expected a non-negative integer"},
      {"timestep-and-fraction", "scene", run,
       {scene(tiny_with("timestep_rayleigh_fraction: 0.15", "timestep_rayleigh_fraction: 0.15\ntimestep: 1.0e-8"))}, 2,
       "expected exactly one of timestep, timestep_rayleigh_fraction"},
      {"timestep-missing", "scene", run, {scene(tiny_with("timestep_rayleigh_fraction: 0.15\n", ""))}, 2,
       "timestep: expected timestep or timestep_rayleigh_fraction"},
      {"timestep-negative", "scene", run, {scene(tiny_with("timestep_rayleigh_fraction: 0.15", "timestep: -4.0e-8"))}, 2,
       "timestep: expected a number > 0"},
      {"timestep-unstable", "scene", run, {scene(tiny_with("timestep_rayleigh_fraction: 0.15", "timestep: 1.0e-3"))}, 2,
       "timestep"},
      {"duration-zero", "scene", run, {scene(tiny_with("duration: 2.0e-4", "duration: 0"))}, 2,
       "duration: expected a number > 0"},
      {"duration-nan", "scene", run, {scene(tiny_with("duration: 2.0e-4", "duration: .nan"))}, 2, "duration"},
      {"duration-overflows", "scene", run, {scene(tiny_with("duration: 2.0e-4", "duration: 1e400"))}, 2, "duration"},
  };
}

std::vector<Row> set_rows() {
  const std::string run = run_tiny;
  const std::string q = "{src}/data/quick/";
  const std::vector<Fixture> tiny = {scene(tiny_scene)};
  return {
      {"run-unknown-key", "set", run + " --set durashun=1", tiny, 2, "durashun (from --set)"},
      {"run-no-equals", "set", run + " --set duration", tiny, 2, "expected --set KEY=VALUE"},
      {"run-no-key", "set", run + " --set =1", tiny, 2, "expected --set KEY=VALUE"},
      {"run-empty-value", "set", run + " --set duration=", tiny, 2, "duration (from --set): expected a value after '='"},
      {"run-bad-yaml-value", "set", run + " --set 'duration=[1,'", tiny, 2, "duration (from --set): expected a YAML value"},
      {"run-bad-index", "set", run + " --set 'walls[x].velocity=[1,0,0]'", tiny, 2, "expected a key path"},
      {"run-index-beyond", "set", run + " --set 'walls[5].velocity=[1,0,0]'", tiny, 2, "walls[5]"},
      {"run-into-a-scalar", "set", run + " --set duration.x=1", tiny, 2, "duration"},
      {"run-unknown-material", "set", run + " --set materials.steel.density=1", tiny, 2, "materials.steel"},
      {"run-bad-value", "set", run + " --set gravity=down", tiny, 2, "gravity (from --set)"},
      {"run-empty-key-part", "set", run + " --set materials..density=1", tiny, 2, "expected a key path"},
      {"repose-negative-base", "set", "repose " + q + "repose.yaml --out {out} --set base.diameter=-1", {}, 2,
       "base.diameter (from --set)"},
      {"repose-key-typo", "set", "repose " + q + "repose.yaml --out {out} --set cloud.shap=cone", {}, 2,
       "did you mean 'shape'?"},
      {"slip-angle-above-90", "set", "slip " + q + "slip.yaml --out {out} --set onset.uniform_slip.max_deg=120", {}, 2,
       "onset.uniform_slip.max_deg (from --set)"},
      {"slip-periodic-one-bool", "set", "slip " + q + "slip.yaml --out {out} --set 'layer.periodic=[true]'", {}, 2,
       "layer.periodic (from --set)"},
      {"calibrate-negative-evaluations", "set", "calibrate " + q + "calibrate.yaml --out {out} --set search.max_evaluations=-1",
       {}, 2, "search.max_evaluations (from --set)"},
      {"calibrate-unknown-strategy", "set", "calibrate " + q + "calibrate.yaml --out {out} --set strategy=random", {}, 2,
       "strategy (from --set)"},
      {"spread-zero-seeds", "set", "spread " + q + "spreading.yaml --out {out} --set sweep.seeds=0", {}, 2,
       "sweep.seeds (from --set)"},
      {"spread-no-speeds", "set", "spread " + q + "spreading.yaml --out {out} --set 'sweep.blade_speeds_m_s=[]'", {}, 2,
       "sweep.blade_speeds_m_s (from --set)"},
      {"spread-narrow-width", "set", "spread " + q + "spreading.yaml --out {out} --set geometry.width_y=80e-6 --set fill.particles=500",
       {}, 2, "geometry.width_y: expected a periodic width"},
      {"repose-negative-seed", "set", "repose " + q + "repose.yaml --out {out} --set seed=-1", {}, 2,
       "seed (from --set): expected a non-negative integer"},
      {"run-empty-list", "set", run + " --set 'insert[0].diameters=[]'", tiny, 2,
       "insert[0].diameters (from --set): expected a list of numbers (at least 1)"},
      {"run-a-map-for-a-list", "set", run + " --set 'walls={a: 1}'", tiny, 2, "walls (from --set): expected a list of maps"},
      {"pipeline-no-stage", "set", "pipeline " + q + "pipeline.yaml --out {out} --set seeds=[2]", {}, 2,
       "calibration.KEY=VALUE or spreading.KEY=VALUE"},
      {"pipeline-calibration-typo", "set", "pipeline " + q + "pipeline.yaml --out {out} --set calibration.search.max_evaluation=3",
       {}, 2, "did you mean 'max_evaluations'?"},
      {"pipeline-spreading-bad-value", "set", "pipeline " + q + "pipeline.yaml --out {out} --set spreading.sweep.seeds=oops", {},
       2, "spreading.yaml: sweep.seeds (from --set)"},
      {"pipeline-stage-no-equals", "set", "pipeline " + q + "pipeline.yaml --out {out} --set calibration.seeds", {}, 2,
       "KEY=VALUE"},
  };
}

// data/quick/spreading.yaml with `from` replaced by `to`.
Fixture study(const std::string& from, const std::string& to) {
  return text("study.yaml", edit(quick("spreading.yaml"), from, to));
}
// ... with `tail` appended (the preset's last map is `sweep`).
Fixture study_tail(const std::string& tail) { return text("study.yaml", quick("spreading.yaml") + tail); }

std::vector<Row> study_rows() {
  const std::string spread = "spread {dir}/study.yaml --out {out} --quiet";
  const std::string seeds = "  seeds: 2";
  return {
      {"sweep-missing", "study", spread,
       {text("study.yaml", quick("spreading.yaml").substr(0, quick("spreading.yaml").find("sweep:")))}, 2, "sweep"},
      {"seeds-zero", "study", spread, {study(seeds, "  seeds: 0")}, 2, "sweep.seeds: expected an integer in [1, 1000]"},
      {"seeds-repeated", "study", spread, {study(seeds, "  seeds: [1, 1]")}, 2, "sweep.seeds: expected distinct seeds"},
      {"seeds-negative", "study", spread, {study(seeds, "  seeds: [-1]")}, 2, "sweep.seeds[0]"},
      {"first-seed-with-list", "study", spread, {study(seeds, "  seeds: [1, 2]\n  first_seed: 4")}, 2, "sweep.first_seed"},
      {"sweep-key-typo", "study", spread, {study(seeds, "  seed: 2")}, 2, "did you mean 'seeds'?"},
      {"speeds-repeated", "study", spread, {study("blade_speeds_m_s: [0.04, 0.1]", "blade_speeds_m_s: [0.1, 0.1]")}, 2,
       "sweep.blade_speeds_m_s: expected distinct values"},
      {"speed-negative", "study", spread, {study("blade_speeds_m_s: [0.04, 0.1]", "blade_speeds_m_s: [-0.04, 0.1]")}, 2,
       "sweep.blade_speeds_m_s[0]"},
      {"gaps-a-scalar", "study", spread, {study("layer_gaps_m: [100.0e-6]", "layer_gaps_m: 100.0e-6")}, 2,
       "sweep.layer_gaps_m: expected a list of numbers"},
      {"keys-sweep-itself", "study", spread, {study_tail("  keys:\n    sweep.seeds: [1, 2]\n")}, 2,
       "sweep.* and description are not"},
      {"keys-not-a-list", "study", spread, {study_tail("  keys:\n    geometry.blade_clearance: 21.0e-6\n")}, 2,
       "geometry.blade_clearance: expected a list of the values to sweep"},
      {"keys-empty-list", "study", spread, {study_tail("  keys:\n    geometry.blade_clearance: []\n")}, 2,
       "geometry.blade_clearance: expected a list of the values to sweep"},
      {"keys-repeated-values", "study", spread, {study_tail("  keys:\n    geometry.blade_clearance: [21.0e-6, 21.0e-6]\n")}, 2,
       "geometry.blade_clearance: expected distinct values"},
      {"keys-a-map-key", "study", spread, {study_tail("  keys:\n    geometry: [1, 2]\n")}, 2,
       "geometry: expected a key holding a single value"},
      {"keys-a-list-key", "study", spread, {study_tail("  keys:\n    distribution.diameters: [1.0e-5, 2.0e-5]\n")}, 2,
       "distribution.diameters: expected a key holding a single value"},
      {"keys-bad-value", "study", spread, {study_tail("  keys:\n    geometry.blade_clearance: [21.0e-6, -1.0e-6]\n")}, 2,
       "in sweep point 'blade_clearance-1e-06'"},
      {"keys-key-typo", "study", spread, {study_tail("  keys:\n    geometry.blade_clearence: [21.0e-6, 42.0e-6]\n")}, 2,
       "did you mean 'blade_clearance'?"},
      {"keys-value-a-list", "study", spread, {study_tail("  keys:\n    geometry.blade_clearance: [[1, 2], 3]\n")}, 2,
       "geometry.blade_clearance[0]: expected a single value"},
      {"variants-bad-name", "study", spread, {study_tail("  variants:\n    - name: my pocket\n")}, 2,
       "sweep.variants[0].name: expected a name of letters, digits and '_'"},
      {"variants-same-name", "study", spread, {study_tail("  variants:\n    - name: a\n    - name: a\n")}, 2,
       "sweep.variants[1].name: expected a name no other variant has"},
      {"variants-empty-list", "study", spread, {study_tail("  variants: []\n")}, 2, "sweep.variants: expected at least one variant"},
      {"variants-no-name", "study", spread, {study_tail("  variants:\n    - set: {geometry.reservoir: heap}\n")}, 2,
       "sweep.variants[0].name"},
      {"variants-unknown-key", "study", spread, {study_tail("  variants:\n    - name: a\n      sett: {geometry.reservoir: heap}\n")},
       2, "did you mean 'set'?"},
      {"variants-set-a-list", "study", spread,
       {study_tail("  variants:\n    - name: a\n      set: {geometry.blade_clearance: [1, 2]}\n")}, 2,
       "geometry.blade_clearance: expected a single value"},
      {"variants-set-sweep", "study", spread, {study_tail("  variants:\n    - name: a\n      set: {sweep.seeds: 1}\n")}, 2,
       "sweep.* and description are not"},
      {"variants-set-bad-value", "study", spread,
       {study_tail("  variants:\n    - name: heap\n      set: {geometry.reservoir: bucket}\n")}, 2,
       "in sweep point 'heap'"},
      {"variants-and-keys-clash", "study", spread,
       {study_tail("  keys:\n    geometry.blade_clearance: [21.0e-6, 42.0e-6]\n"
                   "  variants:\n    - name: a\n      set: {geometry.blade_clearance: 0.0}\n")},
       2, "a key that sweep.keys does not sweep too (variant 'a')"},
      {"geometry-layer-gap", "study", spread, {study("  blade_clearance: 42.0e-6", "  blade_clearance: 42.0e-6\n  layer_gap: 1e-4")},
       2, "geometry.layer_gap: expected no layer_gap here"},
      {"geometry-reservoir-bucket", "study", spread,
       {study("  blade_clearance: 42.0e-6", "  blade_clearance: 42.0e-6\n  reservoir: bucket")}, 2, "geometry.reservoir"},
      {"geometry-negative-length", "study", spread, {study("deposition_length: 400.0e-6", "deposition_length: -400.0e-6")}, 2,
       "geometry.deposition_length"},
      {"geometry-does-not-fit", "study", spread, {study("length_x: 1150.0e-6", "length_x: 300.0e-6")}, 2, "geometry."},
      {"fill-both-counts", "study", spread, {study("  particles: 730", "  particles: 730\n  height_m: 1.0e-4")}, 2,
       "fill.height_m: expected exactly one of particles, height_m"},
      {"fill-no-count", "study", spread, {study("  particles: 730\n", "")}, 2,
       "fill.particles: expected exactly one of particles, height_m"},
      {"fill-zero-particles", "study", spread, {study("  particles: 730", "  particles: 0")}, 2, "fill.particles"},
      {"fill-window-too-long", "study", spread, {study("  rest_window_s: 0.5e-3\n  max_time_s: 0.04", "  rest_window_s: 0.5e-3\n  max_time_s: 1.0e-4")},
       2, "fill.max_time_s"},
      {"fill-cloud-too-dense", "study", spread, {study("cloud_packing: 0.30", "cloud_packing: 0.5")}, 2, "fill.cloud_packing"},
      {"analysis-zero-regions", "study", spread, {study("sub_regions: 15", "sub_regions: 0")}, 2, "analysis.sub_regions"},
      {"analysis-key-typo", "study", spread, {study("sub_regions: 15", "sub_region: 15")}, 2, "did you mean 'sub_regions'?"},
      {"analysis-plateau-100-deg", "study", spread, {study("plateau_tolerance_deg: 2.0", "plateau_tolerance_deg: 100")}, 2,
       "analysis.plateau_tolerance_deg"},
      {"analysis-band-reversed", "study", spread,
       {study("plateau_travel_m: 100.0e-6", "plateau_travel_m: 100.0e-6\n  heap_extractor: {band_low: 0.8, band_high: 0.2}")}, 2,
       "analysis.heap_extractor.band_high"},
      {"distribution-sum", "study", spread, {study("number_fractions: [0.2, 0.2, 0.5, 0.1]", "number_fractions: [0.2, 0.2, 0.5, 0.2]")},
       2, "distribution.number_fractions: expected fractions summing to 1"},
      {"wall-other-cohesion", "study", spread,
       {study("distribution:", "  wall: {density: 9187, youngs_modulus: 0.2e9, poisson_ratio: 0.3, restitution: 0.7, "
                               "sliding_friction: 0.7, rolling_friction: 0.15, cohesion_energy_density: 9.0e4, "
                               "cohesion_model: sjkr2}\n\ndistribution:")},
       2, "materials.wall.cohesion_model"},
      {"powder-rigid", "study", spread, {study("    cohesion_model: sjkr", "    cohesion_model: sjkr\n    rigid: true")}, 2,
       "materials.powder.rigid"},
  };
}

std::vector<Row> experiment_rows() {
  const std::string repose = "repose {dir}/repose.yaml --out {out} --quiet";
  const std::string slip = "slip {dir}/slip.yaml --out {out} --quiet";
  const std::string calibrate = "calibrate {dir}/calibrate.yaml --out {out} --quiet";
  const auto r = [](const std::string& from, const std::string& to) {
    return text("repose.yaml", edit(quick("repose.yaml"), from, to));
  };
  const auto s = [](const std::string& from, const std::string& to) {
    return text("slip.yaml", edit(quick("slip.yaml"), from, to));
  };
  const auto c = [](const std::string& from, const std::string& to) {
    return text("calibrate.yaml", edit(quick_calibrate(), from, to));
  };
  return {
      {"repose-base-too-small", "experiment", repose, {r("diameter: 0.4e-3", "diameter: 1.0e-5")}, 2,
       "base.diameter: expected a base at least 4 largest diameters wide"},
      {"repose-base-missing", "experiment", repose, {r("base:\n  diameter: 0.4e-3\n  material: powder\n", "")}, 2, "base"},
      {"repose-cloud-pyramid", "experiment", repose, {r("shape: cone", "shape: pyramid")}, 2, "cloud.shape"},
      {"repose-cloud-packing", "experiment", repose, {r("packing: 0.40", "packing: 0.60")}, 2, "cloud.packing"},
      {"repose-reading-unknown", "experiment", repose, {r("  directions: 4", "  directions: 4\n  angle: slope")}, 2,
       "extractor.angle: expected one of five_point, height"},
      {"repose-band-reversed", "experiment", repose, {r("band_high: 0.85", "band_high: 0.1")}, 2, "extractor.band_high"},
      {"repose-settle-window", "experiment", repose, {r("max_time: 0.06", "max_time: 1.0e-4")}, 2, "settle.max_time"},
      {"repose-material-unknown", "experiment", repose, {r("powder:\n  material: powder", "powder:\n  material: steel")}, 2,
       "powder.material"},
      {"slip-surface-rough", "experiment", slip, {s("surface: glued_layer", "surface: rough")}, 2, "plate.surface"},
      {"slip-periodic-one", "experiment", slip, {s("periodic: [true, true]", "periodic: [true]")}, 2, "layer.periodic"},
      {"slip-layer-too-short", "experiment", slip, {s("length_diameters: 10", "length_diameters: 1")}, 2,
       "layer.length_diameters"},
      {"slip-creep-reversed", "experiment", slip, {s("low_deg: 0\n    high_deg: 90", "low_deg: 50\n    high_deg: 40")}, 2,
       "onset.creep_onset.high_deg"},
      {"slip-start-at-90", "experiment", slip, {s("start_deg: 0", "start_deg: 90")}, 2, "onset.uniform_slip.start_deg"},
      {"calibrate-target-zero", "experiment", calibrate,
       {c("repose: {angle_deg: 28.7", "repose: {angle_deg: 0")}, 2, "targets.repose.angle_deg"},
      {"calibrate-target-95", "experiment", calibrate, {c("slip: {angle_deg: 41.6", "slip: {angle_deg: 95")}, 2,
       "targets.slip.angle_deg"},
      {"calibrate-target-key-typo", "experiment", calibrate, {c("slip: {angle_deg: 41.6", "slip: {angle_dg: 41.6")}, 2,
       "did you mean 'angle_deg'?"},
      {"calibrate-bounds-reversed", "experiment", calibrate, {c("{lower: 0.1, upper: 1.0, start: 0.3}", "{lower: 1.0, upper: 0.1}")},
       2, "parameters.sliding_friction.upper"},
      {"calibrate-start-outside", "experiment", calibrate, {c("{lower: 0.1, upper: 1.0, start: 0.3}", "{lower: 0.1, upper: 1.0, start: 3}")},
       2, "parameters.sliding_friction.start"},
      {"calibrate-bound-negative", "experiment", calibrate, {c("{lower: 0.1, upper: 1.0, start: 0.3}", "{lower: -0.1, upper: 1.0}")},
       2, "parameters.sliding_friction.lower"},
      {"calibrate-unknown-parameter", "experiment", calibrate, {c("  rolling_friction: {fixed: 0.15}", "  friction: {fixed: 0.15}")},
       2, "parameters.friction: expected a material parameter"},
      {"calibrate-fixed-and-bounds", "experiment", calibrate,
       {c("rolling_friction: {fixed: 0.15}", "rolling_friction: {fixed: 0.15, lower: 0.1}")}, 2,
       "parameters.rolling_friction.lower"},
      {"calibrate-seed-fraction", "experiment", calibrate, {c("seeds: [1]", "seeds: [1.5]")}, 2, "seeds"},
      {"calibrate-strategy-unknown", "experiment", calibrate, {c("strategy: newton", "strategy: random")}, 2,
       "strategy: expected one of grid, nlopt, surrogate, newton"},
      {"calibrate-grid-count", "experiment", calibrate, {c("strategy: newton", "strategy: grid\ngrid: {points: [3]}")}, 2,
       "grid.points: expected one count per free parameter"},
      {"calibrate-nlopt-unknown", "experiment", calibrate,
       {c("strategy: newton", "strategy: nlopt\nnlopt: {algorithm: LN_MAGIC}")}, 2, "nlopt.algorithm"},
      {"calibrate-parallel-zero", "experiment", calibrate, {c("parallel: {evaluations: 2}", "parallel: {evaluations: 0}")}, 2,
       "parallel.evaluations"},
      {"calibrate-experiment-missing", "experiment", calibrate,
       {c("file: {src}/data/quick/repose.yaml", "file: {dir}/no-such-repose.yaml")}, 2, "experiments.repose.file"},
      {"calibrate-set-not-a-list", "experiment", calibrate,
       {c("set: [onset.creep_onset.enabled=false]", "set: onset.creep_onset.enabled=false")}, 2,
       "experiments.slip.set: expected a list of KEY=VALUE"},
      {"calibrate-set-a-map", "experiment", calibrate, {c("set: [settle.max_time=0.04]", "set: [{settle.max_time: 0.04}]")}, 2,
       "experiments.repose.set[0]: expected a KEY=VALUE string, got a map"},
      {"calibrate-experiment-a-folder", "experiment", calibrate,
       {folder("repose-folder"), c("file: {src}/data/quick/repose.yaml", "file: {dir}/repose-folder")}, 2,
       "{dir}/repose-folder: expected a YAML file, got a directory"},
      {"calibrate-experiments-missing", "experiment", calibrate,
       {text("calibrate.yaml", "targets:\n  repose: {angle_deg: 28.7}\n")}, 2, "experiments"},
  };
}

// A calibration folder {dir}/cal holding `summary` as its summary.json.
Fixture cal_summary(const std::string& summary) { return text("cal/summary.json", summary); }

std::vector<Row> calibration_dir_rows() {
  const std::string spread = "spread {src}/data/quick/spreading.yaml --out {out} --quiet --calibration {dir}/cal";
  return {
      {"folder-missing", "calibration", spread, {}, 2, "{dir}/cal/summary.json"},
      {"no-summary", "calibration", spread, {folder("cal")}, 2, "{dir}/cal/summary.json: --calibration: expected the summary.json of a calibration folder, got no such file"},
      {"a-file-not-a-folder", "calibration", spread, {text("cal", "{}\n")}, 2, "{dir}/cal"},
      {"summary-a-list", "calibration", spread, {cal_summary("[1, 2, 3]\n")}, 2, "summary.json: parameters"},
      {"no-parameters", "calibration", spread, {cal_summary("{\"converged\": true}\n")}, 2,
       "summary.json: parameters: expected an object of material parameters"},
      {"parameters-a-list", "calibration", spread, {cal_summary("{\"parameters\": [0.5, 9e4]}\n")}, 2,
       "summary.json: parameters"},
      {"parameter-unknown", "calibration", spread, {cal_summary("{\"parameters\": {\"friction\": 0.5}}\n")}, 2,
       "parameters.friction"},
      {"parameter-a-string", "calibration", spread,
       {cal_summary("{\"parameters\": {\"sliding_friction\": {\"value\": \"high\"}}}\n")}, 2,
       "parameters.sliding_friction: expected a number"},
      {"parameter-out-of-range", "calibration", spread, {cal_summary("{\"parameters\": {\"poisson_ratio\": 0.7}}\n")}, 2,
       "summary.json: materials.powder.poisson_ratio"},
      {"fixed-not-an-object", "calibration", spread,
       {cal_summary("{\"parameters\": {\"sliding_friction\": 0.5}, \"fixed_parameters\": 3}\n")}, 2, "fixed_parameters"},
  };
}

std::vector<Row> flag_rows() {
  const std::string run = run_tiny;
  const std::vector<Fixture> tiny = {scene(tiny_scene)};
  const std::string spread = "spread {src}/data/quick/spreading.yaml --out {out} --quiet";
  const std::string bench = "bench --cache {dir}/cache --json {dir}/bench.json";
  return {
      {"unknown-command", "flags", "sprad {src}/data/quick/spreading.yaml", {}, 2, "unknown command 'sprad'"},
      {"no-command", "flags", "", {}, 2, "a command is required"},
      {"option-before-command", "flags", "--frobnicate run {dir}/scene.yaml --out {out}", {scene(tiny_scene)}, 2,
       "--frobnicate"},
      {"option-alone", "flags", "--frobnicate", {}, 2, "unknown option '--frobnicate' before the command"},
      {"run-threads-0", "flags", run + " --threads 0", tiny, 2, "--threads"},
      {"run-threads-negative", "flags", run + " --threads -1", tiny, 2, "--threads"},
      {"run-threads-huge", "flags", run + " --threads 99999999999999999999", tiny, 2, "--threads"},
      {"run-threads-word", "flags", run + " --threads many", tiny, 2, "--threads"},
      {"run-unknown-flag", "flags", run + " --frobnicate", tiny, 2, "--frobnicate"},
      {"run-out-without-value", "flags", "run {dir}/scene.yaml --out", tiny, 2, "--out"},
      {"run-no-out", "flags", "run {dir}/scene.yaml", tiny, 2, "--out"},
      {"run-no-scene", "flags", "run --out {out}", {}, 2, "scene"},
      {"run-two-scenes", "flags", "run {dir}/scene.yaml {dir}/scene.yaml --out {out}", tiny, 2, "scene.yaml"},
      {"run-set-without-value", "flags", run + " --set", tiny, 2, "--set"},
      {"run-checkpoint-negative", "flags", run + " --checkpoint-every -1", tiny, 2, "--checkpoint-every"},
      {"run-checkpoint-nan", "flags", run + " --checkpoint-every nan", tiny, 2, "--checkpoint-every"},
      {"run-progress-zero", "flags", run + " --progress-interval 0", tiny, 2, "--progress-interval"},
      {"run-progress-infinite", "flags", run + " --progress-interval 1e309", tiny, 2, "--progress-interval"},
      {"run-checkpoint-infinite", "flags", run + " --checkpoint-every 1e309", tiny, 2, "--checkpoint-every"},
      {"bench-replicas-0", "flags", bench + " --replicas 0", {}, 2, "--replicas"},
      {"spread-jobs-0", "flags", spread + " --jobs 0", {}, 2, "--jobs"},
      {"spread-jobs-negative", "flags", spread + " --jobs -2", {}, 2, "--jobs"},
      {"spread-threads-0", "flags", spread + " --threads 0", {}, 2, "--threads"},
      {"calibrate-parallel-0", "flags", "calibrate {src}/data/quick/calibrate.yaml --out {out} --parallel 0", {}, 2,
       "--parallel"},
      {"calibrate-threads-5000", "flags", "calibrate {src}/data/quick/calibrate.yaml --out {out} --threads 5000", {}, 2,
       "--threads"},
      {"pipeline-threads-0", "flags", "pipeline {src}/data/quick/pipeline.yaml --out {out} --threads 0", {}, 2, "--threads"},
      {"bench-particles-negative", "flags", bench + " --particles -5", {}, 2, "--particles: expected a whole number"},
      {"bench-steps-negative", "flags", bench + " --steps -10", {}, 2, "--steps: expected a whole number"},
      {"bench-repeats-0", "flags", bench + " --repeats 0", {}, 2, "--repeats: expected a whole number"},
      {"bench-particles-huge", "flags", bench + " --particles 1000000000000", {}, 2, "--particles"},
      {"bench-particles-1", "flags", bench + " --particles 1 --steps 1 --repeats 1", {}, 2,
       "--particles: expected a whole number from"},
      {"bench-particles-20-million", "flags", bench + " --particles 20000000 --steps 1 --repeats 1", {}, 2,
       "--particles: expected a whole number from"},
      {"bench-steps-huge", "flags", bench + " --steps 100000000000000", {}, 2, "--steps"},
      {"bench-particles-float", "flags", bench + " --particles 1e3", {}, 2, "--particles"},
      {"bench-threads-list-0", "flags", bench + " --threads 1 0", {}, 2, "--threads"},
      {"bench-unknown-flag", "flags", bench + " --frobnicate", {}, 2, "--frobnicate"},
      {"report-no-folder", "report", "report {dir}/nothing-here", {}, 2, "{dir}/nothing-here"},
      {"report-a-file", "report", "report {dir}/scene.yaml", tiny, 2, "{dir}/scene.yaml"},
      {"report-two-folders", "report", "report {dir} {dir}", {}, 2, "{dir}"},
  };
}

std::vector<Row> out_rows() {
  const std::string bad = " --out {dir}/a-file/sub --quiet";
  const Fixture file = text("a-file", "not a folder\n");
  const std::string run = run_tiny;
  const Fixture sc = scene(tiny_scene);
  const std::string q = "{src}/data/quick/";
  const std::string says = "{dir}/a-file/sub: --out: expected a directory that can be created";
  return {
      {"run-under-a-file", "out", "run {dir}/scene.yaml" + bad, {scene(tiny_scene), file}, 2, says},
      {"repose-under-a-file", "out", "repose " + q + "repose.yaml" + bad, {file}, 2, says},
      {"slip-under-a-file", "out", "slip " + q + "slip.yaml" + bad, {file}, 2, says},
      {"calibrate-under-a-file", "out", "calibrate " + q + "calibrate.yaml" + bad, {file}, 2, says},
      {"spread-under-a-file", "out", "spread " + q + "spreading.yaml" + bad, {file}, 2, says},
      {"pipeline-under-a-file", "out", "pipeline " + q + "pipeline.yaml" + bad, {file}, 2, says},
      {"run-out-is-a-file", "out", "run {dir}/scene.yaml --out {dir}/a-file --quiet", {scene(tiny_scene), file}, 2,
       "{dir}/a-file: --out: expected a directory, got an existing file"},
      {"spread-out-is-a-file", "out", "spread " + q + "spreading.yaml --out {dir}/a-file --quiet", {file}, 2,
       "{dir}/a-file: --out: expected a directory"},
      {"run-out-dev-null", "out", "run {dir}/scene.yaml --out /dev/null --quiet", {scene(tiny_scene)}, 2, "/dev/null: --out"},
      {"run-out-in-proc", "out", "run {dir}/scene.yaml --out /proc/self/pb-fuzz --quiet", {scene(tiny_scene)}, 2, "--out"},
      {"run-out-empty", "out", "run {dir}/scene.yaml --out '' --quiet", {scene(tiny_scene)}, 2, "--out"},
      {"bench-out-under-a-file", "out", "bench --cache {dir}/cache --out {dir}/a-file/sub", {file}, 2, says},
      {"bench-json-under-a-file", "out", "bench --cache {dir}/cache --json {dir}/a-file/b.json", {file}, 2,
       "{dir}/a-file/b.json: --json: expected a file in a directory"},
      {"bench-cache-a-file", "out", "bench --cache {dir}/a-file --json {dir}/b.json", {file}, 2,
       "{dir}/a-file: --cache: expected a directory"},
      {"run-final-h5-a-folder", "out", run, {sc, folder("out/final.h5")}, 2, "{out}/final.h5: --out: expected"},
      {"run-final-xmf-a-folder", "out", run, {sc, folder("out/final.xmf")}, 2, "{out}/final.xmf: --out: expected"},
      {"run-summary-json-a-folder", "out", run, {sc, folder("out/summary.json")}, 2, "{out}/summary.json: --out: expected"},
      {"spread-aggregate-no-folder", "out", "spread " + q + "spreading.yaml --out {dir}/none --aggregate-only", {}, 2,
       "{dir}/none: --out: expected an existing study directory"},
      {"spread-aggregate-a-file", "out", "spread " + q + "spreading.yaml --out {dir}/a-file --aggregate-only", {file}, 2,
       "{dir}/a-file: --out: expected a directory"},
  };
}

std::vector<Row> checkpoint_rows() {
  const std::string resume = "run {dir}/scene.yaml --out {out} --quiet --resume --threads 1";
  const Fixture sc = scene(tiny_scene);
  return {
      {"another-scene", "checkpoint", resume + " --set duration=1.0e-4", {sc, checkpoint(Damage::none)}, 2,
       "checkpoint.h5: --resume: expected a checkpoint of this scene"},
      {"inconsistent-arrays", "checkpoint", resume, {sc, checkpoint(Damage::short_arrays)}, 2,
       "checkpoint.h5: --resume: simulation state does not fit"},
      {"format-version-99", "checkpoint", resume, {sc, checkpoint(Damage::format_version)}, 2,
       "{out}/checkpoint.h5: --resume: expected a checkpoint written by powderbed run"},
      {"a-particle-state-file", "checkpoint", resume, {sc, foreign_hdf5()}, 2,
       "{out}/checkpoint.h5: --resume: expected a checkpoint written by powderbed run"},
      {"a-directory", "checkpoint", resume, {sc, folder("out/checkpoint.h5")}, 2, "{out}/checkpoint.h5: --out: expected"},
  };
}

std::vector<Row> job_size_rows() {
  const std::string run = run_tiny;
  const std::string q = "{src}/data/quick/";
  const std::string huge_region = "region: {min: [0, 0, 0], max: [3.0, 3.0, 2.0]}";
  const auto big = [&](const std::string& count) {
    std::string s = tiny_with("count: 20", "count: " + count);
    s = edit(s, "max: [3.0e-4, 3.0e-4, 3.0e-4]", "max: [3.0, 3.0, 3.0]");
    return scene(edit(s, "region: {min: [0, 0, 0], max: [3.0e-4, 3.0e-4, 2.0e-4]}", huge_region));
  };
  return {
      {"insert-50-million", "job-size", run, {big("50000000")}, 2, "insert[0].count"},
      {"insert-1e12", "job-size", run, {big("1e12")}, 2, "insert[0].count"},
      {"insert-beyond-int64", "job-size", run, {big("100000000000000000000000")}, 2, "insert[0].count"},
      {"insert-overfull-region", "job-size", run, {scene(tiny_with("count: 20", "count: 1500"))}, 2,
       "insert[0].count: expected at most"},
      {"spread-fill-50-million", "job-size", "spread " + q + "spreading.yaml --out {out} --set fill.particles=50000000", {}, 2,
       "fill.particles (from --set)"},
      {"spread-fill-height-10m", "job-size", "spread {dir}/study.yaml --out {out} --quiet",
       {text("study.yaml", edit(quick("spreading.yaml"), "  particles: 730", "  height_m: 10.0"))}, 2,
       "fill.height_m: expected a height holding 1 to 10 million particles"},
      {"repose-base-2cm", "job-size", "repose " + q + "repose.yaml --out {out} --set base.diameter=0.02", {}, 2,
       "expected a job this machine can hold"},
      {"repose-cloud-50-million", "job-size", "repose " + q + "repose.yaml --out {out} --set cloud.particle_count=50000000",
       {}, 2, "cloud.particle_count"},
      {"bench-replicas-100000", "job-size", "bench --cache {dir}/cache --json {dir}/bench.json --replicas 100000", {}, 2,
       "--replicas: expected a job this machine can hold"},
      {"slip-layer-1e10", "job-size",
       "slip " + q + "slip.yaml --out {out} --set layer.length_diameters=100000 --set layer.width_diameters=100000", {}, 2,
       "layer: expected a job this machine can hold"},
  };
}

std::vector<Row> pipeline_rows() {
  const std::string pipeline = "pipeline {dir}/pipeline.yaml --out {out} --quiet";
  const auto p = [](const std::string& body) { return text("pipeline.yaml", body); };
  const std::string stages = "calibration: {file: {src}/data/quick/calibrate.yaml}\nspreading: {file: {src}/data/quick/spreading.yaml}\n";
  return {
      {"no-calibration", "pipeline", pipeline, {p("spreading: {file: {src}/data/quick/spreading.yaml}\n")}, 2, "calibration"},
      {"calibration-file-missing", "pipeline", pipeline,
       {p("calibration: {file: nowhere.yaml}\nspreading: {file: {src}/data/quick/spreading.yaml}\n")}, 2, "calibration.file"},
      {"spreading-set-not-a-list", "pipeline", pipeline,
       {p("calibration: {file: {src}/data/quick/calibrate.yaml}\nspreading: {file: {src}/data/quick/spreading.yaml, set: sweep.seeds=1}\n")},
       2, "spreading.set: expected a list of KEY=VALUE"},
      {"unknown-key", "pipeline", pipeline, {p(stages + "report: yes\n")}, 2, "unknown key 'report'"},
      {"report-no-results", "report", "report {dir}/results", {folder("results")}, 2,
       "{dir}/results: no results to report"},
      {"report-summary-without-cases", "report", "report {dir}/results", {text("results/summary.json", "garbage{\n")}, 2,
       "{dir}/results: no results to report"},
      {"report-calibration-summary-garbage", "report", "report {dir}/results",
       {text("results/summary.json", "garbage{\n"), text("results/evaluations/0001.json", "{}\n")}, 2,
       "{dir}/results/summary.json: expected a calibration's summary (a JSON object), got text that is not JSON"},
      {"report-spreading-summary-garbage", "report", "report {dir}/results",
       {text("results/summary.json", "[1, 2\n"), folder("results/cases")}, 2,
       "{dir}/results/summary.json: expected a spreading study's summary"},
      {"report-evaluation-garbage", "report", "report {dir}/results",
       {text("results/summary.json", "{\"parameters\": {}, \"targets\": {}}\n"), text("results/evaluations/0001.json", "zz\n")},
       2, "{dir}/results/evaluations/0001.json: expected an evaluation"},
      {"stage-file-a-folder", "pipeline", pipeline,
       {folder("cal.yaml"), p("calibration: {file: cal.yaml}\nspreading: {file: {src}/data/quick/spreading.yaml}\n")}, 2,
       "calibration.file"},
  };
}

std::vector<Row> all_rows() {
  std::vector<Row> rows;
  for (auto part : {scene_rows(), set_rows(), study_rows(), experiment_rows(), calibration_dir_rows(), flag_rows(),
                    out_rows(), checkpoint_rows(), job_size_rows(), pipeline_rows()})
    rows.insert(rows.end(), part.begin(), part.end());
  return rows;
}

// ---- Running a row ----

struct Outcome {
  bool exited = false;
  int code = -1;
  int signal = 0;
  bool timed_out = false;
  double seconds = 0.0;
  std::string out, err;
};

// `powderbed ARGS` through /bin/sh (for the quoting), in its own process group, killed with the
// group after `timeout_s`. stdin is /dev/null; OpenMP gets one thread (the machine is shared) and the
// job-size checks see an 8 GiB machine (POWDERBED_MAX_MEMORY_BYTES), so that every machine refuses alike.
Outcome run_powderbed(const std::string& args, const fs::path& capture, double timeout_s) {
  const std::string out_file = (capture / "stdout.txt").string(), err_file = (capture / "stderr.txt").string();
  const std::string command = std::string("exec '") + POWDERBED_BINARY + "' " + args;
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) _exit(126);
    dup2(in, 0);
    dup2(out, 1);
    dup2(err, 2);
    setenv("OMP_NUM_THREADS", "1", 1);
    setenv("POWDERBED_MAX_MEMORY_BYTES", "8589934592", 1);  // 8 GiB: the job-size rows alike on every machine
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  Outcome o;
  if (pid < 0) return o;
  setpgid(pid, pid);
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s) {
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      o.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  o.exited = WIFEXITED(status);
  o.code = o.exited ? WEXITSTATUS(status) : -1;
  o.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  o.out = read_text(out_file);
  o.err = read_text(err_file);
  return o;
}

// The command log (apps/command_log.hpp: DIR/log.txt, log.rankN.txt under MPI) records every
// invocation, a refused one too once its folder is in use; it is not a result.
bool is_command_log(const fs::path& p) {
  const std::string name = p.filename().string();
  return name == "log.txt" || (name.rfind("log.rank", 0) == 0 && p.extension() == ".txt");
}

// Every file and folder under `dir` with its size and time: what a row wrote shows as a difference.
// Command logs are left out, and so is a folder made only to hold one.
using Listing = std::map<std::string, std::string>;

Listing list_files(const fs::path& dir) {
  Listing out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string rel = fs::relative(p, dir, ec).string();
    if (it->is_directory(ec)) {
      out[rel + "/"] = fs::exists(p / "log.txt") ? "dir with a command log" : "dir";
    } else if (is_command_log(p)) {
      continue;
    } else {
      std::error_code e2;
      const auto size = fs::file_size(p, e2);
      const auto time = fs::last_write_time(p, e2).time_since_epoch().count();
      out[rel] = std::to_string(size) + "@" + std::to_string(time);
    }
  }
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Text that only a library, the runtime or a crash would print.
const char* const raw_library_text[] = {"yaml-cpp", "HDF5", "filesystem error", "bad_alloc", "terminate called",
                                        "what():", "json.exception", "Traceback", "std::", "basic_string",
                                        "Segmentation", "Aborted", "core dumped", "basic_filebuf",
                                        "JSONDecodeError"};

// What is wrong with the row's outcome ("" entries never: an empty list is a pass).
std::vector<std::string> problems(const Row& row, const Outcome& o, const fs::path& dir, const Listing& before,
                                  const Listing& after) {
  std::vector<std::string> p;
  if (o.timed_out) p.push_back("did not finish within " + std::to_string(static_cast<int>(row_timeout_s)) + " s (killed)");
  else if (!o.exited) p.push_back("killed by signal " + std::to_string(o.signal));
  else if (o.code != row.code)
    p.push_back("exit code " + std::to_string(o.code) + ", expected " + std::to_string(row.code));
  const auto lines = lines_of(o.err);
  if (lines.empty()) {
    p.push_back("nothing on stderr");
  } else {
    const std::string& last = lines.back();
    if (last.rfind("powderbed: error: ", 0) != 0) p.push_back("the last stderr line is not 'powderbed: error: ...'");
    const std::string says = expand(row.says, dir);
    if (last.find(says) == std::string::npos) p.push_back("the error line does not name '" + says + "'");
    if (o.err.back() != '\n') p.push_back("stderr does not end with a newline");
    for (std::size_t k = 0; k + 1 < lines.size(); ++k)
      if (lines[k].rfind("powderbed: warning: ", 0) != 0 && lines[k].rfind("powderbed: calibrate: note: ", 0) != 0) {
        p.push_back("stderr has more than the error line: '" + lines[k] + "'");
        break;
      }
  }
  for (const char* raw : raw_library_text)
    if (o.err.find(raw) != std::string::npos) p.push_back(std::string("raw library text '") + raw + "' on stderr");
  if (!o.out.empty()) p.push_back("stdout is not empty: '" + o.out.substr(0, 200) + "'");
  std::vector<std::string> written;
  for (const auto& [name, stamp] : after) {
    const auto was = before.find(name);
    if (was == before.end() && stamp == "dir with a command log") continue;
    if (was == before.end()) written.push_back(name + " (new)");
    else if (stamp == "dir with a command log" && was->second == "dir") continue;
    else if (was->second != stamp) written.push_back(name + " (changed)");
  }
  for (const auto& [name, stamp] : before)
    if (!after.count(name)) written.push_back(name + " (removed)");
  if (!written.empty()) {
    std::string list;
    for (const auto& w : written) list += (list.empty() ? "" : ", ") + w;
    p.push_back("the row's folder changed: " + list);
  }
  return p;
}

class cli_fuzz : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("pb_test_fuzz_" + std::to_string(getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_ / "capture");
  }
  void TearDown() override { fs::remove_all(base_); }

  // Runs every row; returns the table's wall time. Each failing row gives one EXPECT failure
  // naming the row, its command line, what was wrong and its stderr.
  double run_table(const std::vector<Row>& rows) {
    std::set<std::string> names;
    std::map<std::string, int> per_category, passed_per_category;
    double total = 0.0;
    int passed = 0;
    for (const Row& row : rows) {
      EXPECT_TRUE(names.insert(row.category + "/" + row.name).second) << "two rows named " << row.category << "/" << row.name;
      const fs::path dir = base_ / "rows" / row.category / row.name;
      fs::create_directories(dir);
      for (const Fixture& f : row.files) f.write(dir / f.name, dir);
      const Listing before = list_files(dir);
      const std::string args = expand(row.args, dir);
      const Outcome o = run_powderbed(args, base_ / "capture", row_timeout_s);
      const Listing after = list_files(dir);
      const std::vector<std::string> wrong = problems(row, o, dir, before, after);
      total += o.seconds;
      ++per_category[row.category];
      std::printf("[%-11s] %-34s exit %3d  %6.2f s  %s\n", row.category.c_str(), row.name.c_str(), o.code, o.seconds,
                  wrong.empty() ? "ok" : "FAILS");
      if (std::getenv("POWDERBED_FUZZ_VERBOSE")) std::printf("    %s", o.err.empty() ? "(no stderr)\n" : o.err.c_str());
      if (wrong.empty()) {
        ++passed;
        ++passed_per_category[row.category];
      } else {
        std::string list;
        for (const auto& w : wrong) list += "\n    - " + w;
        ADD_FAILURE() << "row " << row.category << "/" << row.name
                      << "\n  powderbed " << args << list << "\n  stderr: " << o.err.substr(0, 2000);
      }
      fs::remove_all(dir);
    }
    std::printf("%d of %zu rows pass in %.1f s\n", passed, rows.size(), total);
    for (const auto& [category, n] : per_category)
      std::printf("  %-12s %3d rows, %3d pass\n", category.c_str(), n, passed_per_category[category]);
    return total;
  }

  fs::path base_;
};

// ---- Inputs that once crashed, hung or misled ----

std::size_t line_count(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

// The 1-based line of the first occurrence of needle in text.
std::size_t line_of(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) throw std::runtime_error("line_of: '" + needle + "' is not in the text");
  return line_count(text.substr(0, at)) + 1;
}

// A YAML list of n numbers first, first + step, ... printed with `format`.
std::string number_list(int n, double first, double step, const char* format) {
  std::string out = "[";
  char buffer[32];
  for (int k = 0; k < n; ++k) {
    std::snprintf(buffer, sizeof buffer, format, first + step * k);
    out += (k ? ", " : "") + std::string(buffer);
  }
  return out + "]";
}

// Nine levels of ten aliases each: 10^9 nodes for anything that walks the tree.
std::string billion_laughs() {
  std::string out = "extra:\n  l0: &l0 [a, a, a, a, a, a, a, a, a, a]\n";
  for (int level = 1; level <= 8; ++level) {
    out += "  l" + std::to_string(level) + ": &l" + std::to_string(level) + " [";
    for (int k = 0; k < 10; ++k) out += (k ? ", *l" : "*l") + std::to_string(level - 1);
    out += "]\n";
  }
  return out;
}

// Eight swept keys of ten values each: 10^8 sweep points, every one a valid config.
std::string sweep_of_1e8_points() {
  return "  keys:\n"
         "    materials.powder.sliding_friction: " + number_list(10, 0.1, 0.1, "%.1f") + "\n"
         "    materials.powder.rolling_friction: " + number_list(10, 0.01, 0.01, "%.2f") + "\n"
         "    materials.powder.restitution: " + number_list(10, 0.1, 0.1, "%.1f") + "\n"
         "    analysis.heap_max_residual_diameters: " + number_list(10, 0.5, 0.1, "%.1f") + "\n"
         "    relax.rest_energy_per_particle: " + number_list(10, 1e-15, 1e-15, "%.1e") + "\n"
         "    analysis.plateau_tolerance_deg: " + number_list(10, 1.0, 1.0, "%.1f") + "\n"
         "    analysis.heap_min_mass_kg: " + number_list(10, 0.0, 1.0, "%.1f") + "\n"
         "    crush.max_particles: " + number_list(10, 0.0, 1.0, "%.0f") + "\n";
}

// Rows of inputs that once crashed, hung or misled (aliases, job sizes, calibration summaries,
// calibration bounds, damaged checkpoints): they behave now and stay in the table.
std::vector<Row> formerly_failing_rows() {
  const std::string run = run_tiny;
  const std::string q = "{src}/data/quick/";
  const Fixture sc = scene(tiny_scene);
  const std::string resume = "run {dir}/scene.yaml --out {out} --quiet --resume --threads 1";
  const std::string with_calibration = "spread " + q + "spreading.yaml --out {out} --quiet --calibration {dir}/cal";
  const std::string calibrate = "calibrate {dir}/calibrate.yaml --out {out} --quiet";
  const auto c = [](const std::string& from, const std::string& to) {
    return text("calibrate.yaml", edit(quick_calibrate(), from, to));
  };
  const std::string set_line = std::to_string(line_of(quick_calibrate(), "set: [settle.max_time=0.04]"));
  const std::string pipeline = "pipeline {dir}/pipeline.yaml --out {out} --quiet";
  const auto stage_set = [](const std::string& set) {
    return text("pipeline.yaml", "calibration: {file: {src}/data/quick/calibrate.yaml}\n"
                                 "spreading: {file: {src}/data/quick/spreading.yaml, set: [" + set + "]}\n");
  };
  std::string many_cases = edit(quick("spreading.yaml"), "blade_speeds_m_s: [0.04, 0.1]",
                                "blade_speeds_m_s: " + number_list(300, 0.01, 0.0001, "%.5f"));
  many_cases = edit(many_cases, "layer_gaps_m: [100.0e-6]", "layer_gaps_m: " + number_list(300, 100e-6, 0.01e-6, "%.4e"));
  many_cases = edit(many_cases, "  seeds: 2", "  seeds: 1000");
  return {
      {"alias-cycle", "scene", run, {scene(std::string(tiny_scene) + "extra: &a [*a]\n")}, 2, "extra"},
      {"alias-cycle-in-a-study", "study", "spread {dir}/study.yaml --out {out} --quiet",
       {text("study.yaml", quick("spreading.yaml") + "extra: &a [*a]\n")}, 2, "extra"},
      {"billion-laughs", "scene", run, {scene(std::string(tiny_scene) + billion_laughs())}, 2, "extra"},
      {"keys-key-typo-line", "study", "spread {dir}/study.yaml --out {out} --quiet",
       {text("study.yaml", quick("spreading.yaml") + "  keys:\n    geometry.blade_clearence: [21.0e-6, 42.0e-6]\n")}, 2,
       "study.yaml:" + std::to_string(line_count(quick("spreading.yaml")) + 2) + ": geometry.blade_clearence"},
      {"run-duration-1e300", "job-size", run, {scene(tiny_with("duration: 2.0e-4", "duration: 1.0e300"))}, 2, "duration"},
      {"sweep-of-1e8-points", "job-size", "spread {dir}/study.yaml --out {out} --quiet",
       {text("study.yaml", quick("spreading.yaml") + sweep_of_1e8_points())}, 2, "sweep.keys"},
      {"spread-9e7-cases", "job-size", "spread {dir}/study.yaml --out {out} --quiet", {text("study.yaml", many_cases)}, 2,
       "sweep"},
      {"summary-empty", "calibration", with_calibration, {cal_summary("")}, 2, "{dir}/cal/summary.json"},
      {"summary-not-json", "calibration", with_calibration,
       {cal_summary("{\"parameters\": {\"sliding_friction\": 0.5,\n")}, 2, "{dir}/cal/summary.json"},
      {"summary-random-bytes", "calibration", with_calibration, {bytes("cal/summary.json", random_bytes(512, 3))}, 2,
       "{dir}/cal/summary.json"},
      {"summary-a-folder", "calibration", with_calibration, {folder("cal/summary.json")}, 2, "{dir}/cal/summary.json"},
      {"calibration-empty-argument", "calibration", "spread " + q + "spreading.yaml --out {out} --quiet --calibration ''",
       {}, 2, "--calibration"},
      {"calibrate-duplicate-seeds", "experiment", calibrate, {c("seeds: [1]", "seeds: [1, 1]")}, 2, "seeds"},
      {"calibrate-poisson-bounds", "experiment", calibrate,
       {c("  rolling_friction: {fixed: 0.15}", "  rolling_friction: {fixed: 0.15}\n  poisson_ratio: {lower: 0.6, upper: 0.9}")},
       2, "parameters.poisson_ratio"},
      {"random-bytes", "checkpoint", resume, {sc, bytes("out/checkpoint.h5", random_bytes(65536, 5))}, 2,
       "{out}/checkpoint.h5: --resume"},
      {"hdf5-signature-then-garbage", "checkpoint", resume, {sc, bytes("out/checkpoint.h5", fake_hdf5(65536))}, 2,
       "{out}/checkpoint.h5: --resume"},
      {"empty-file", "checkpoint", resume, {sc, bytes("out/checkpoint.h5", "")}, 2, "{out}/checkpoint.h5: --resume"},
      {"truncated-half", "checkpoint", resume, {sc, checkpoint(Damage::truncate_half)}, 2, "{out}/checkpoint.h5: --resume"},
      {"truncated-header", "checkpoint", resume, {sc, checkpoint(Damage::truncate_header)}, 2,
       "{out}/checkpoint.h5: --resume"},
      {"overwritten-middle", "checkpoint", resume, {sc, checkpoint(Damage::flip_middle)}, 2,
       "{out}/checkpoint.h5: --resume"},
      {"nan-positions", "checkpoint", resume, {sc, checkpoint(Damage::nan_positions)}, 2, "{out}/checkpoint.h5"},
      // A value of an experiment's or a stage's `set:` list is blamed at its line there, not as a --set.
      {"calibrate-set-no-equals", "experiment", calibrate, {c("set: [settle.max_time=0.04]", "set: [settle.max_time]")}, 2,
       "{dir}/calibrate.yaml:" + set_line + ": experiments.repose.set[0]: expected a KEY=VALUE string"},
      {"calibrate-set-unknown-key", "experiment", calibrate,
       {c("set: [settle.max_time=0.04]", "set: [settle.max_tim=0.04]")}, 2, "{dir}/calibrate.yaml:" + set_line + ": settle.max_tim"},
      {"calibrate-set-bad-value", "experiment", calibrate, {c("set: [settle.max_time=0.04]", "set: [base.diameter=-1]")}, 2,
       "{dir}/calibrate.yaml:" + set_line + ": base.diameter"},
      {"stage-set-unknown-key", "pipeline", pipeline, {stage_set("sweep.seed=1")}, 2, "{dir}/pipeline.yaml:2: sweep.seed"},
      {"stage-set-bad-value", "pipeline", pipeline, {stage_set("sweep.seeds=0")}, 2, "{dir}/pipeline.yaml:2: sweep.seeds"},
      {"unclosed-quote", "scene", run, {scene(std::string("description: \"never closed\n") + tiny_scene)}, 2,
       "scene.yaml:1: description: YAML syntax error: the quoted value opened here"},
      {"stage-set-flag-still-a-flag", "pipeline", pipeline + " --set spreading.sweep.seeds=0", {stage_set("sweep.seeds=1")}, 2,
       "sweep.seeds (from --set)"},
  };
}

TEST_F(cli_fuzz, FuzzTable) {
  std::vector<Row> rows = all_rows();
  for (Row& row : formerly_failing_rows()) rows.push_back(std::move(row));
  ASSERT_GE(rows.size(), 100u);
  const double total = run_table(rows);
  EXPECT_LT(total, table_budget_s) << "every row must be refused before any simulation";
}

}  // namespace
