#include "io/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace pb::io {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "--";
  const long s = std::lround(seconds);
  char b[64];
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%ld h %02ld min", s / 3600, (s % 3600) / 60);
  else if (s >= 60)
    std::snprintf(b, sizeof b, "%ld min %02ld s", s / 60, s % 60);
  else
    std::snprintf(b, sizeof b, "%ld s", s);
  return b;
}

std::string progress_line(const std::string& label, double simulated, double total, double rate,
                          double eta_s, bool upper_bound) {
  const double percent = total > 0.0 ? 100.0 * std::clamp(simulated / total, 0.0, 1.0) : 100.0;
  const char* bound = upper_bound ? "at most " : "";
  char b[256];
  std::snprintf(b, sizeof b, "%s: t = %.4g s of %s%.4g s (%.0f %%), %.3g particle-steps/s, ETA %s%s",
                label.c_str(), simulated, bound, total, percent, rate, bound, format_duration(eta_s).c_str());
  return b;
}

Progress::Progress(std::string label, double total, double done, bool quiet, double line_interval_s,
                   std::FILE* stream)
    : label_(std::move(label)),
      total_(total),
      start_done_(done),
      quiet_(quiet),
      in_place_(isatty(fileno(stream)) != 0),
      // In place a few refreshes a second look live; a log file gets a line every interval.
      interval_s_(in_place_ ? 0.5 : line_interval_s),
      stream_(stream),
      start_(Clock::now()),
      next_print_s_(interval_s_) {}

void Progress::update(double simulated, double particle_steps, const std::string& extra) {
  particle_steps_ += particle_steps;
  if (quiet_) return;
  const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
  if (wall < next_print_s_) return;
  next_print_s_ = wall + interval_s_;
  print(simulated, extra);
}

void Progress::print(double simulated, const std::string& extra) {
  const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = wall > 0.0 ? particle_steps_ / wall : 0.0;
  const double session = simulated - start_done_;
  const double eta = session > 0.0 ? wall * (total_ - simulated) / session : -1.0;
  std::string line = progress_line(label_, simulated, total_, rate, eta, upper_bound_) + extra;
  if (in_place_) {
    const std::size_t length = line.size();
    if (line.size() < last_length_) line.append(last_length_ - line.size(), ' ');  // erase the rest
    last_length_ = length;
    std::fprintf(stream_, "\r%s", line.c_str());
    open_line_ = true;
  } else {
    std::fprintf(stream_, "%s\n", line.c_str());
  }
  std::fflush(stream_);
}

void Progress::finish() {
  if (open_line_) {
    std::fputc('\n', stream_);
    std::fflush(stream_);
    open_line_ = false;
  }
}

}  // namespace pb::io
