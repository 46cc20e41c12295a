#pragma once
// Progress of a long run on stderr: simulated time, percent done, particle-steps/s and an ETA.
// On a terminal the line is rewritten in place (\r) a few times a second; otherwise (a log file,
// a pipe) a plain line is written every `line_interval_s` wall seconds, so logs stay readable.
// Results never go here: they go to stdout and to files.
#include <chrono>
#include <cstdio>
#include <string>
#include <utility>

namespace pb::io {

// "1 h 02 min", "3 min 07 s", "12 s": the ETA as a person reads it.
std::string format_duration(double seconds);

// One progress line (no newline): "LABEL: t = 1.2e-3 s of 5e-3 s (24 %), 3.1e6 particle-steps/s,
// ETA 1 min 05 s". `eta_s` < 0 prints "ETA --" (not yet known). `upper_bound`: the run may end
// earlier (a settling stage that stops at rest), so "of at most" and "ETA at most".
std::string progress_line(const std::string& label, double simulated, double total, double rate,
                          double eta_s, bool upper_bound = false);

class Progress {
 public:
  // `total` is the simulated time the run will reach (s); `done` is where it starts (a resumed run
  // starts part-way, and its rate and ETA count only this session's work).
  Progress(std::string label, double total, double done, bool quiet, double line_interval_s = 10.0,
           std::FILE* stream = stderr);
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // After a chunk of steps: the simulated time reached and the particle-steps of the chunk;
  // `extra` is appended to the line (e.g. ", KE 3e-13 J/particle").
  void update(double simulated, double particle_steps, const std::string& extra = "");
  // The total is only a limit: the run may stop earlier.
  void set_upper_bound() { upper_bound_ = true; }
  // Ends an in-place line with a newline (called by the destructor too).
  void finish();

 private:
  void print(double simulated, const std::string& extra);
  using Clock = std::chrono::steady_clock;
  std::string label_;
  double total_, start_done_;
  bool quiet_, in_place_;
  double interval_s_;
  std::FILE* stream_;
  Clock::time_point start_;
  double next_print_s_;
  double particle_steps_ = 0.0;
  std::size_t last_length_ = 0;
  bool open_line_ = false;
  bool upper_bound_ = false;
};

}  // namespace pb::io
