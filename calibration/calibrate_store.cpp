// The evaluation store of calibrate(): cache by (parameter values, seeds, experiment hash),
// OUT/evaluations/NNNN.json written atomically as each evaluation completes, and a small pool of
// threads over the (point, seed) tasks of a batch. Results do not depend on the pool size: every
// task is deterministic per seed and the batch is assembled in order.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "calibration/search.hpp"
#include "io/json_writer.hpp"

namespace fs = std::filesystem;

namespace pb::calibration::detail {

EvaluationStore::EvaluationStore(const CalibrateSettings& s, AnglesFn fn, std::string out_dir)
    : s_(s), fn_(std::move(fn)), out_(std::move(out_dir)) {
  load();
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
    for (const auto& a : j["angles_per_seed_deg"]) e.per_seed.push_back({a[0].get<double>(), a[1].get<double>()});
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

void EvaluationStore::finish(Evaluation& e) const {
  const std::size_t n = e.per_seed.size();
  for (int a = 0; a < 2; ++a) {
    double sum = 0.0, sq = 0.0;
    for (const auto& v : e.per_seed) sum += v[a];
    e.mean[a] = sum / static_cast<double>(n);
    for (const auto& v : e.per_seed) sq += (v[a] - e.mean[a]) * (v[a] - e.mean[a]);
    e.std[a] = n > 1 ? std::sqrt(sq / static_cast<double>(n - 1)) : 0.0;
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
  j["repose_angle_deg"] = e.mean[0];
  j["slip_angle_deg"] = e.mean[1];
  j["angles_std_deg"] = {e.std[0], e.std[1]};
  j["objective"] = e.objective;
  j["wall_time_s"] = e.wall_time;
  j["experiment_hash"] = s_.experiment_hash;
  char name[32];
  std::snprintf(name, sizeof name, "%04d.json", e.index);
  fs::create_directories(fs::path(out_) / "evaluations");
  io::write_json_file((fs::path(out_) / "evaluations" / name).string(), j);
}

std::vector<Evaluation> EvaluationStore::evaluate(const std::vector<std::vector<double>>& points,
                                                  const std::string& phase) {
  std::vector<Evaluation> out(points.size());
  std::vector<int> remaining(points.size(), 0);
  struct Task { std::size_t point, seed; };
  std::vector<Task> tasks;
  for (std::size_t i = 0; i < points.size(); ++i) {
    out[i].x = to_x(points[i]);
    out[i].seeds = s_.seeds;
    out[i].phase = phase;
    const auto hit = stored_.find(key(out[i].x));
    if (hit != stored_.end()) {
      out[i] = hit->second;
      out[i].reused = true;
      out[i].phase = phase;
      continue;
    }
    out[i].per_seed.assign(s_.seeds.size(), {0.0, 0.0});
    remaining[i] = static_cast<int>(s_.seeds.size());
    for (std::size_t k = 0; k < s_.seeds.size(); ++k) tasks.push_back({i, k});
  }
  const int workers = std::max(1, std::min<int>(s_.parallel_evaluations, static_cast<int>(tasks.size())));
  const int total = s_.threads > 0 ? s_.threads : omp_get_max_threads();
  const int per_task = std::max(1, total / std::max(1, s_.parallel_evaluations));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  auto work = [&] {
    omp_set_num_threads(per_task);
    for (std::size_t t; (t = next++) < tasks.size();) {
      const Task task = tasks[t];
      try {
        const auto start = std::chrono::steady_clock::now();
        const auto angles = fn_(out[task.point].x, s_.seeds[task.seed]);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::lock_guard<std::mutex> lock(mutex_);
        Evaluation& e = out[task.point];
        e.per_seed[task.seed] = angles;
        e.wall_time += wall;
        if (--remaining[task.point] == 0) {
          e.index = next_index_++;
          finish(e);
          store(e);
          stored_[key(e.x)] = e;
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure) failure = std::current_exception();
        next = tasks.size();
      }
    }
  };
  if (workers == 1) {
    const int saved = omp_get_max_threads();
    work();
    omp_set_num_threads(saved);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work);
    for (auto& th : pool) th.join();
  }
  if (failure) std::rethrow_exception(failure);
  for (auto& e : out) {
    (e.reused ? reused_ : computed_)++;
    history_.push_back(e);
  }
  return out;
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
