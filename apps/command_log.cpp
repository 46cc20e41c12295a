#include "apps/command_log.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "apps/cli_options.hpp"
#include "io/version.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace pb::app {
namespace {

// The rank of this process under an MPI launcher, -1 in a plain start: the variables Open MPI,
// PMIx and PMI launchers set (parallel/mpi_world.cpp recognises a launch by them too).
int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* value = std::getenv(name)) return std::atoi(value);
  return -1;
}

std::string header_line(int rank) {
  std::string h = "powderbed log: " + local_time_now() + ", powderbed " + version() + " (git " + git_revision() + ")";
  if (rank >= 0) h += ", MPI rank " + std::to_string(rank);
  return h + ": " + command_line() + "\n";
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Writes all of `text` to fd; false on an error (the copy then goes on without that file).
bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}
bool write_all(int fd, const std::string& text) { return write_all(fd, text.data(), text.size()); }

// The log file. Lines come from the reader thread only, and the file is closed after that thread
// has ended, so it needs no lock. Each line is written at once (no buffer): a killed command's
// log ends with its last line.
class LogFile {
 public:
  LogFile(fs::path path, std::string header, bool kept_when_silent)
      : path_(std::move(path)), header_(std::move(header)), kept_when_silent_(kept_when_silent) {}
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  ~LogFile() {
    if (fd_ >= 0) ::close(fd_);
  }

  void set_warning_fd(int fd) { warning_fd_ = fd; }

  void add(const std::string& line) {
    has_lines_ = true;
    if (fd_ >= 0 || open()) {
      write_all(fd_, line);
    } else if (!failed_) {
      if (held_.size() + line.size() <= max_held_bytes) held_ += line;
      else ++lines_left_out_;
    }
  }

  // Opens the file if DIR has appeared meanwhile (while the command prints nothing).
  void retry() {
    if (waiting()) open();
  }
  bool waiting() const { return fd_ < 0 && !failed_; }

  // The closing line; a rank's log that never got a line is not created at all.
  void close(const std::string& footer) {
    if (has_lines_ || kept_when_silent_) add(footer);
  }

 private:
  static constexpr std::size_t max_held_bytes = 4u << 20;

  bool open() {
    std::error_code ec;
    if (failed_ || !(has_lines_ || kept_when_silent_) || !fs::is_directory(path_.parent_path(), ec)) return false;
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      failed_ = true;
      write_all(warning_fd_, "powderbed: warning: cannot write " + path_.string() + ": " + std::strerror(errno) +
                                 "; the command goes on without its log\n");
      return false;
    }
    write_all(fd_, header_ + held_);
    if (lines_left_out_ > 0)
      write_all(fd_, "powderbed log: " + std::to_string(lines_left_out_) +
                         " more line(s) were printed before the folder existed and are left out here\n");
    held_.clear();
    return true;
  }

  fs::path path_;
  std::string header_, held_;
  bool kept_when_silent_;
  bool has_lines_ = false, failed_ = false;
  std::size_t lines_left_out_ = 0;
  int fd_ = -1, warning_fd_ = STDERR_FILENO;
};

// One output stream of the process: the fds in `fds` (1, 2, or both when they were the same file
// or terminal, so that their order is kept) now write into `read_end`; what arrives goes on to
// `original` and, line by line, to the log.
struct Channel {
  std::vector<int> fds;
  int original = -1;  // a duplicate of the stream as it was
  int read_end = -1;
  bool open = true;
  std::string line;        // the line being printed
  bool in_place = false;   // the line came after a \r: it rewrites a progress line on a terminal
  Clock::time_point last_sample = Clock::now();
};

bool same_file(int a, int b) {
  struct stat x{}, y{};
  return fstat(a, &x) == 0 && fstat(b, &y) == 0 && x.st_dev == y.st_dev && x.st_ino == y.st_ino;
}

// A pseudo-terminal for a stream that was a terminal: with the terminal's size, and raw, since the
// real terminal does its own output processing (\n to \r\n). Returns the end the program writes
// to, or -1 (then a pipe stands in).
int open_pseudo_terminal(int terminal, int& master) {
  master = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master < 0) return -1;
  char name[128];
  int slave = -1;
  if (grantpt(master) == 0 && unlockpt(master) == 0 && ptsname_r(master, name, sizeof name) == 0)
    slave = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave < 0) {
    ::close(master);
    master = -1;
    return -1;
  }
  termios mode{};
  if (tcgetattr(slave, &mode) == 0) {
    cfmakeraw(&mode);
    tcsetattr(slave, TCSANOW, &mode);
  }
  winsize size{};
  if (ioctl(terminal, TIOCGWINSZ, &size) == 0) ioctl(slave, TIOCSWINSZ, &size);
  return slave;
}

// Points the channel's fds at a new pipe (or pseudo-terminal) and keeps the original stream.
bool redirect(Channel& c) {
  const int first = c.fds.front();
  c.original = fcntl(first, F_DUPFD_CLOEXEC, 3);
  if (c.original < 0) return false;  // the stream is closed: nothing to copy
  int write_end = isatty(first) ? open_pseudo_terminal(first, c.read_end) : -1;
  int ends[2];
  if (write_end < 0 && pipe2(ends, O_CLOEXEC) == 0) {
    c.read_end = ends[0];
    write_end = ends[1];
  }
  if (write_end < 0) {
    ::close(c.original);
    return false;
  }
  for (int fd : c.fds) dup2(write_end, fd);
  ::close(write_end);
  return true;
}

class Tee {
 public:
  Tee(const fs::path& path, std::string header, bool kept_when_silent, double sample_interval_s)
      : log_(path, std::move(header), kept_when_silent), sample_interval_s_(sample_interval_s) {}

  bool start();
  // Puts the streams back, copies what is still on its way and writes the closing line.
  void finish(const std::string& footer);

 private:
  void loop();
  void read_from(Channel& c);
  void take(Channel& c, const char* data, std::size_t size);
  void end_line(Channel& c);
  void rewind_line(Channel& c);
  void restore_streams();

  LogFile log_;
  double sample_interval_s_;
  std::vector<Channel> channels_;
  int wake_[2] = {-1, -1};
  std::thread reader_;
};

bool Tee::start() {
  std::fflush(stdout);  // what was printed before goes where it went, not into this log
  std::fflush(stderr);
  std::vector<Channel> wanted;
  const auto add = [&wanted](std::vector<int> fds) { wanted.emplace_back().fds = std::move(fds); };
  if (same_file(STDOUT_FILENO, STDERR_FILENO)) {
    add({STDOUT_FILENO, STDERR_FILENO});
  } else {
    add({STDOUT_FILENO});
    add({STDERR_FILENO});
  }
  if (pipe2(wake_, O_CLOEXEC) != 0) return false;
  for (Channel& c : wanted)
    if (redirect(c)) channels_.push_back(std::move(c));
  for (const Channel& c : channels_)
    if (c.fds.back() == STDERR_FILENO) log_.set_warning_fd(c.original);
  reader_ = std::thread([this] { loop(); });
  return true;
}

void Tee::restore_streams() {
  for (const Channel& c : channels_)
    for (int fd : c.fds) dup2(c.original, fd);
}

void Tee::finish(const std::string& footer) {
  std::fflush(stdout);  // a fully buffered stdout (a file) still holds the results
  std::fflush(stderr);
  restore_streams();  // closes the write ends: the reader sees each stream end
  write_all(wake_[1], "x", 1);
  reader_.join();
  log_.set_warning_fd(STDERR_FILENO);
  log_.close(footer);
  for (const Channel& c : channels_) {
    ::close(c.original);
    ::close(c.read_end);
  }
  ::close(wake_[0]);
  ::close(wake_[1]);
}

void Tee::loop() {
  bool stopping = false;
  Clock::time_point stopped_at;
  // After the stop, a stream still written to after a while is fed by someone else (a child
  // process left running): the command's own lines are all in by then.
  while (!stopping || seconds_since(stopped_at) < 2.0) {
    std::vector<pollfd> polled;
    std::vector<Channel*> of;
    for (Channel& c : channels_)
      if (c.open) {
        polled.push_back({c.read_end, POLLIN, 0});
        of.push_back(&c);
      }
    if (polled.empty()) break;
    if (!stopping) polled.push_back({wake_[0], POLLIN, 0});
    // While DIR does not exist yet, look for it every second. After the stop, a stream silent for
    // half a second is held open by someone else too.
    const int timeout_ms = stopping ? 500 : log_.waiting() ? 1000 : -1;
    const int ready = poll(polled.data(), polled.size(), timeout_ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0 || (ready == 0 && stopping)) break;
    log_.retry();
    for (std::size_t k = 0; k < of.size(); ++k)
      if (polled[k].revents != 0) read_from(*of[k]);
    if (!stopping && polled.back().revents != 0) {
      stopping = true;
      stopped_at = Clock::now();
    }
  }
  for (Channel& c : channels_)
    if (!c.line.empty()) end_line(c);  // a last line without its newline
}

void Tee::read_from(Channel& c) {
  char buffer[1 << 16];
  const ssize_t n = ::read(c.read_end, buffer, sizeof buffer);
  if (n > 0) {
    write_all(c.original, buffer, static_cast<std::size_t>(n));
    take(c, buffer, static_cast<std::size_t>(n));
  } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
    c.open = false;  // 0 for a pipe, EIO for a pseudo-terminal: every writer has closed it
  }
}

void Tee::take(Channel& c, const char* data, std::size_t size) {
  for (std::size_t k = 0; k < size; ++k) {
    if (data[k] == '\n')
      end_line(c);
    else if (data[k] == '\r')
      rewind_line(c);
    else
      c.line += data[k];
  }
}

void Tee::end_line(Channel& c) {
  // An in-place line is padded with blanks to erase a longer one before it.
  if (c.in_place) c.line.erase(c.line.find_last_not_of(' ') + 1);
  log_.add(c.line + "\n");
  c.line.clear();
  c.in_place = false;
}

// \r: the line is about to be rewritten in place; the log keeps one such line per interval.
void Tee::rewind_line(Channel& c) {
  if (!c.line.empty() && seconds_since(c.last_sample) >= sample_interval_s_) {
    c.last_sample = Clock::now();
    end_line(c);
  }
  c.line.clear();
  c.in_place = true;
}

Tee* running = nullptr;  // never destroyed at exit: finish_command_log ends it
bool started = false;
Clock::time_point started_at;

}  // namespace

std::string command_log_name() {
  const int rank = launcher_rank();
  return rank > 0 ? "log.rank" + std::to_string(rank) + ".txt" : "log.txt";
}

void start_command_log(const std::string& dir, double progress_interval_s) {
  if (started) return;
  started = true;
  started_at = Clock::now();
  const int rank = launcher_rank();
  const fs::path path = fs::path(dir) / command_log_name();
  running = new Tee(path, header_line(rank), rank <= 0, progress_interval_s);
  if (!running->start()) {
    const int error = errno;
    delete running;
    running = nullptr;
    std::fprintf(stderr, "powderbed: warning: cannot copy the output into %s: %s; the command goes on without its log\n",
                 path.string().c_str(), std::strerror(error));
    return;
  }
  // A command that ends by exit() rather than through main still closes its log.
  std::atexit([] { finish_command_log(-1); });
}

void finish_command_log(int exit_code) {
  if (!running) return;
  char footer[128];
  if (exit_code >= 0)
    std::snprintf(footer, sizeof footer, "powderbed log: exit code %d after %.1f s\n", exit_code,
                  seconds_since(started_at));
  else
    std::snprintf(footer, sizeof footer, "powderbed log: ended by exit() after %.1f s\n", seconds_since(started_at));
  running->finish(footer);
  delete running;
  running = nullptr;
}

}  // namespace pb::app
