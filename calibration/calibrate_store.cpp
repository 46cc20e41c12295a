// The evaluation store of calibrate(): cache by (parameter values, seeds, experiment hash) and
// OUT/evaluations/NNNN.json written atomically as each evaluation completes. The batches
// themselves run in calibrate_batch.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <limits>
#include <stdexcept>

#include "calibration/search.hpp"
#include "core/fnv1a.hpp"
#include "io/json_writer.hpp"

namespace fs = std::filesystem;

namespace pb::calibration::detail {

bool EvaluationStore::evaluated_near(const std::vector<double>& u, double tolerance) const {
  for (const Evaluation& e : history_) {
    const std::vector<double> v = to_u(e.x);
    double d2 = 0.0;
    for (std::size_t j = 0; j < u.size(); ++j) d2 += (v[j] - u[j]) * (v[j] - u[j]);
    if (std::sqrt(d2) < tolerance) return true;
  }
  return false;
}

EvaluationStore::EvaluationStore(const CalibrateSettings& s, AnglesFn fn, std::string out_dir,
                                 EvaluationObserver observer)
    : s_(s), world_(parallel::world()), fn_(std::move(fn)), out_(std::move(out_dir)), observer_(std::move(observer)) {
  load();
  // Ranks that read different stores would split different batches: every rank must see the same
  // OUT (a file system shared by all), and none may write before all have read it.
  std::vector<std::string> keys{std::to_string(next_index_)};
  for (const auto& [k, e] : stored_) keys.push_back(k);
  check_ranks_agree("the stored evaluations in " + out_ + "/evaluations (it must be on a file system all ranks see)",
                    keys);
}

void EvaluationStore::check_ranks_agree(const std::string& what, const std::vector<std::string>& keys) const {
  if (world_.size < 2) return;
  Fnv1a h;
  for (const auto& k : keys) h.add(k + '\n');
  if (!parallel::same_on_all_ranks(h.value())) throw std::runtime_error("calibration: MPI ranks differ in " + what);
}

std::vector<double> EvaluationStore::to_x(const std::vector<double>& u) const {
  std::vector<double> x(u.size());
  for (std::size_t j = 0; j < u.size(); ++j) {
    const auto& p = s_.parameters[j];
    x[j] = p.lower + std::clamp(u[j], 0.0, 1.0) * (p.upper - p.lower);
  }
  return x;
}

std::vector<double> EvaluationStore::to_u(const std::vector<double>& x) const {
  std::vector<double> u(x.size());
  for (std::size_t j = 0; j < x.size(); ++j) {
    const auto& p = s_.parameters[j];
    u[j] = p.upper > p.lower ? (x[j] - p.lower) / (p.upper - p.lower) : 0.0;
  }
  return u;
}

std::string EvaluationStore::key(const std::vector<double>& x) const {
  std::string k = s_.experiment_hash;
  char buf[64];
  for (std::size_t j = 0; j < x.size(); ++j) {
    std::snprintf(buf, sizeof buf, "|%s=%.17g", s_.parameters[j].name.c_str(), x[j]);
    k += buf;
  }
  for (auto seed : s_.seeds) k += "|s" + std::to_string(seed);
  return k;
}

void EvaluationStore::load() {
  if (out_.empty() || !fs::is_directory(fs::path(out_) / "evaluations")) return;
  for (const auto& f : fs::directory_iterator(fs::path(out_) / "evaluations")) {
    if (f.path().extension() != ".json") continue;
    nlohmann::json j;
    try {
      j = io::read_json_file(f.path().string());
    } catch (const std::exception&) {
      continue;  // unreadable: evaluated again
    }
    Evaluation e;
    e.index = j.value("index", 0);
    next_index_ = std::max(next_index_, e.index + 1);
    if (j.value("experiment_hash", "") != s_.experiment_hash) continue;
    if (j["parameter_names"].get<std::vector<std::string>>().size() != s_.parameters.size()) continue;
    e.x = j["parameters"].get<std::vector<double>>();
    e.seeds = j["seeds"].get<std::vector<std::uint64_t>>();
    // An unmeasurable angle is stored as null.
    const auto angle = [](const nlohmann::json& v) {
      return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
    };
    for (const auto& a : j["angles_per_seed_deg"]) e.per_seed.push_back({angle(a[0]), angle(a[1])});
    e.wall_time = j.value("wall_time_s", 0.0);
    e.phase = j.value("phase", "");
    if (e.seeds != s_.seeds || e.per_seed.size() != e.seeds.size()) continue;
    bool names_match = true;
    const auto names = j["parameter_names"].get<std::vector<std::string>>();
    for (std::size_t i = 0; i < names.size(); ++i) names_match = names_match && names[i] == s_.parameters[i].name;
    if (!names_match) continue;
    finish(e);
    stored_[key(e.x)] = e;
  }
}

// Mean and sample std over the seeds that measured the angle (an unmeasurable one is NaN); NaN
// when none did.
void EvaluationStore::finish(Evaluation& e) const {
  for (int a = 0; a < 2; ++a) {
    double sum = 0.0, sq = 0.0;
    std::size_t n = 0;
    for (const auto& v : e.per_seed)
      if (std::isfinite(v[a])) sum += v[a], ++n;
    e.mean[a] = n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
    for (const auto& v : e.per_seed)
      if (std::isfinite(v[a])) sq += (v[a] - e.mean[a]) * (v[a] - e.mean[a]);
    e.std[a] = n > 1 ? std::sqrt(sq / static_cast<double>(n - 1)) : 0.0;
    e.measured[a] = n;
  }
  e.objective = calibration_objective(s_, e.mean);
}

void EvaluationStore::store(const Evaluation& e) const {
  if (out_.empty()) return;
  nlohmann::json j;
  j["index"] = e.index;
  j["phase"] = e.phase;
  std::vector<std::string> names;
  for (const auto& p : s_.parameters) names.push_back(p.name);
  j["parameter_names"] = names;
  j["parameters"] = e.x;
  j["seeds"] = e.seeds;
  nlohmann::json per = nlohmann::json::array();
  for (const auto& v : e.per_seed) per.push_back({v[0], v[1]});
  j["angles_per_seed_deg"] = per;
  j["repose_angle_deg"] = e.mean[0];  // null: no seed could measure it
  j["slip_angle_deg"] = e.mean[1];
  j["seeds_measured"] = {e.measured[0], e.measured[1]};
  j["angles_std_deg"] = {e.std[0], e.std[1]};
  j["objective"] = e.objective;
  j["wall_time_s"] = e.wall_time;
  j["mpi_rank"] = world_.rank;  // that stored it: ran it, or its first seed (0 without mpirun)
  j["experiment_hash"] = s_.experiment_hash;
  char name[32];
  std::snprintf(name, sizeof name, "%04d.json", e.index);
  fs::create_directories(fs::path(out_) / "evaluations");
  io::write_json_file((fs::path(out_) / "evaluations" / name).string(), j);
}

Evaluation EvaluationStore::evaluate_one(const std::vector<double>& u, const std::string& phase) {
  return evaluate({u}, phase).front();
}

const Evaluation& EvaluationStore::best() const {
  std::size_t b = 0;
  for (std::size_t i = 1; i < history_.size(); ++i)
    if (history_[i].objective < history_[b].objective) b = i;
  return history_.at(b);
}

std::vector<double> start_point(const EvaluationStore& store) {
  const auto& s = store.settings();
  std::vector<double> x;
  bool given = true;
  for (const auto& p : s.parameters) {
    given = given && std::isfinite(p.start);
    x.push_back(p.start);
  }
  if (given) return store.to_u(x);
  if (!store.history().empty()) return store.to_u(store.best().x);
  return std::vector<double>(s.parameters.size(), 0.5);
}

}  // namespace pb::calibration::detail
