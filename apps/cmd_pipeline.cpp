// powderbed pipeline FILE.yaml --out DIR (apps/pipeline_command.hpp). The stages are the
// commands themselves (run_calibrate, run_spread, run_report), so a pipeline folder holds exactly
// what the separate commands would write and each stage can be rerun by hand.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "apps/calibrate_command.hpp"
#include "apps/cli_options.hpp"
#include "apps/command_log.hpp"
#include "apps/pipeline_command.hpp"
#include "apps/report_command.hpp"
#include "apps/spread_command.hpp"
#include "calibration/calibrate_config.hpp"
#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/version.hpp"
#include "io/yaml_reader.hpp"
#include "studies/spread_config.hpp"

namespace fs = std::filesystem;

namespace pb::app {
namespace {

struct PipelineOptions {
  std::string config, out;
  std::vector<std::string> overrides;  // calibration.KEY=VALUE or spreading.KEY=VALUE
  int threads = 0;
  bool quiet = false;
  double progress_interval = 10.0;
};

// --set calibration.KEY=VALUE goes to the calibration file, --set spreading.KEY=VALUE to the
// study file, after the pipeline file's own `set:` lists.
void route_overrides(const std::vector<std::string>& overrides, PipelineConfig& p) {
  for (const std::string& o : overrides) {
    const std::size_t dot = o.find('.');
    const std::string stage = dot == std::string::npos ? "" : o.substr(0, dot);
    if (stage == "calibration")
      p.calibration_settings.push_back({o.substr(dot + 1), "", 0});
    else if (stage == "spreading")
      p.spreading_settings.push_back({o.substr(dot + 1), "", 0});
    else
      throw io::InputError(io::Location{"--set", o.substr(0, o.find('=')), 0, true},
                           "a key of a stage: calibration.KEY=VALUE or spreading.KEY=VALUE", "'" + o + "'");
  }
}

// `file` relative to the pipeline file's folder (an absolute path is taken as it is).
std::string stage_file(const io::MapReader& m, const std::string& pipeline_file, const char* what) {
  const std::string f = m.string("file");
  const fs::path p = fs::path(f).is_absolute() ? fs::path(f) : fs::path(pipeline_file).parent_path() / f;
  if (!fs::is_regular_file(p))
    throw m.error("file", std::string("an existing ") + what + " file (relative to the pipeline file)",
                  "'" + f + "' (" + p.string() + " does not exist)");
  return p.string();
}

std::vector<io::Assignment> stage_overrides(const io::MapReader& m) {
  if (!m.has("set")) return {};
  return io::set_list(m.value("set"), m.location("set"));
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void run_pipeline(const PipelineOptions& o) {
  PipelineConfig p = load_pipeline_config(o.config, o.overrides);
  check_output_dir(o.out);
  start_command_log(o.out, o.progress_interval);  // the stages and the report log into it too
  const fs::path out(o.out);
  fs::create_directories(out);
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json record = {{"config_file", o.config},
                           {"command_line", command_line()},
                           {"calibration", {{"file", p.calibration_file}, {"set", io::assignment_texts(p.calibration_settings)}}},
                           {"spreading", {{"file", p.spreading_file}, {"set", io::assignment_texts(p.spreading_settings)}}},
                           {"powderbed_version", version()},
                           {"git_revision", git_revision()}};

  std::fflush(stdout);  // the stage lines (stderr) after the previous stage's table (stdout)
  std::fprintf(stderr, "powderbed: pipeline: 1/3 calibrate %s -> %s\n", p.calibration_file.c_str(),
               (out / "calibration").string().c_str());
  CalibrateOptions c;
  c.config = p.calibration_file;
  c.out = (out / "calibration").string();
  c.stage_settings = p.calibration_settings;
  c.threads = o.threads;
  c.quiet = o.quiet;
  c.progress_interval = o.progress_interval;
  run_calibrate(c);
  record["calibration"]["wall_time_s"] = seconds_since(start);

  std::fflush(stdout);
  std::fprintf(stderr, "powderbed: pipeline: 2/3 spread %s -> %s\n", p.spreading_file.c_str(),
               (out / "spreading").string().c_str());
  const auto spread_start = std::chrono::steady_clock::now();
  SpreadOptions s;
  s.config = p.spreading_file;
  s.out = (out / "spreading").string();
  s.stage_settings = p.spreading_settings;
  s.calibration = c.out;
  s.threads = o.threads;
  s.quiet = o.quiet;
  s.progress_interval = o.progress_interval;
  run_spread(s);
  record["spreading"]["wall_time_s"] = seconds_since(spread_start);

  std::fflush(stdout);
  std::fprintf(stderr, "powderbed: pipeline: 3/3 report -> %s\n", (out / "report").string().c_str());
  const auto report_start = std::chrono::steady_clock::now();
  record["written_at"] = utc_time_now();
  io::write_json_file((out / "pipeline.json").string(), record);  // the report reads it
  const int code = run_report(out.string());
  if (code != 0) throw std::runtime_error("the report script failed (exit code " + std::to_string(code) + ")");
  record["report_wall_time_s"] = seconds_since(report_start);
  record["wall_time_s"] = seconds_since(start);
  record["written_at"] = utc_time_now();
  io::write_json_file((out / "pipeline.json").string(), record);
  std::printf("powderbed pipeline: done in %.0f s\n  report     %s\n", seconds_since(start),
              (out / "report" / "index.html").string().c_str());
}

}  // namespace

PipelineConfig load_pipeline_config(const std::string& path, const std::vector<std::string>& overrides) {
  const io::YamlDocument doc = io::load_yaml_file(path);
  const io::MapReader root = io::MapReader::root(doc);
  root.allow_only({"description", "calibration", "spreading"});
  const io::MapReader cal = root.map("calibration");
  const io::MapReader spr = root.map("spreading");
  cal.allow_only({"file", "set"});
  spr.allow_only({"file", "set"});
  PipelineConfig p;
  p.file = path;
  p.calibration_file = stage_file(cal, path, "calibration");
  p.calibration_settings = stage_overrides(cal);
  p.spreading_file = stage_file(spr, path, "spreading study");
  p.spreading_settings = stage_overrides(spr);
  route_overrides(overrides, p);
  // Check both configs now, so that a mistake in the spreading file does not surface after a
  // calibration of hours. The fitted parameters are applied later; here the file's own values stand.
  calibration::load_calibrate_config(p.calibration_file, p.calibration_settings);
  studies::load_spread_config(p.spreading_file, p.spreading_settings);
  return p;
}

void add_pipeline_command(CLI::App& app) {
  auto o = std::make_shared<PipelineOptions>();
  CLI::App* cmd = app.add_subcommand(
      "pipeline", "Calibrate, run the spreading study with the fitted set, write the report (DIR/report)");
  cmd->add_option("config", o->config, "Pipeline file (YAML), e.g. data/quick/pipeline.yaml")->required();
  add_out_option(cmd, o->out, "Output directory (finished evaluations and cases are reused)");
  add_set_option(cmd, o->overrides, "calibration.seeds=[1] or spreading.sweep.seeds=[1]");
  add_threads_option(cmd, o->threads, "OpenMP threads in all (default: all)");
  add_progress_options(cmd, o->quiet, o->progress_interval);
  cmd->callback([o] { run_pipeline(*o); });
}

}  // namespace pb::app
