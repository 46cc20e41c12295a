// The progress line (io/progress.hpp): its text, in-place updates on a terminal (a pseudo
// terminal here), plain lines elsewhere, and silence with --quiet.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/progress.hpp"

namespace {

TEST(progress, DurationsReadAsAPersonReadsThem) {
  EXPECT_EQ(pb::io::format_duration(0.4), "0 s");
  EXPECT_EQ(pb::io::format_duration(12.4), "12 s");
  EXPECT_EQ(pb::io::format_duration(187.0), "3 min 07 s");
  EXPECT_EQ(pb::io::format_duration(3720.0), "1 h 02 min");
  EXPECT_EQ(pb::io::format_duration(-1.0), "--");
}

TEST(progress, LineHasTimePercentRateAndEta) {
  EXPECT_EQ(pb::io::progress_line("powderbed run", 1.25e-3, 5e-3, 3.1e6, 65.0),
            "powderbed run: t = 0.00125 s of 0.005 s (25 %), 3.1e+06 particle-steps/s, ETA 1 min 05 s");
  EXPECT_EQ(pb::io::progress_line("repose", 0.1, 0.4, 2e5, -1.0, true),
            "repose: t = 0.1 s of at most 0.4 s (25 %), 2e+05 particle-steps/s, ETA at most --");
}

// Everything readable from a file descriptor right now.
std::string drain(int fd) {
  std::string out;
  char buffer[4096];
  pollfd p{fd, POLLIN, 0};
  while (poll(&p, 1, 100) > 0 && (p.revents & POLLIN)) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

TEST(progress, OnATerminalTheLineIsRewrittenInPlace) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  std::FILE* terminal = std::fopen(ptsname(master), "w");
  ASSERT_NE(terminal, nullptr);
  {
    pb::io::Progress p("run", 1.0, 0.0, false, 10.0, terminal);
    for (int k = 1; k <= 3; ++k) {
      usleep(600000);  // past the in-place refresh of 0.5 s: every update prints
      p.update(0.25 * k, 1000.0);
    }
  }  // the destructor ends the line
  std::fclose(terminal);
  std::string text = drain(master);
  close(master);
  std::size_t rewrites = 0;
  for (auto at = text.find("\rrun: "); at != std::string::npos; at = text.find("\rrun: ", at + 1)) ++rewrites;
  EXPECT_EQ(rewrites, 3u) << text;
  std::erase(text, '\r');  // the terminal turns the final \n into \r\n
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_NE(text.find("(75 %)"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

TEST(progress, ElsewherePlainLinesAndQuietSilences) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  {
    pb::io::Progress p("run", 1.0, 0.0, false, 1e-9, log);  // a line at every update
    p.update(0.5, 10.0);
    p.update(1.0, 10.0, ", 3 particles");
    pb::io::Progress q("quiet", 1.0, 0.0, true, 1e-9, log);
    q.update(0.5, 10.0);
  }
  std::rewind(log);
  std::string text;
  for (int c; (c = std::fgetc(log)) != EOF;) text.push_back(static_cast<char>(c));
  std::fclose(log);
  EXPECT_EQ(text.find('\r'), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2) << text;
  EXPECT_EQ(text.rfind("run: t = 0.5 s of 1 s (50 %)", 0), 0u) << text;
  EXPECT_NE(text.find("(100 %), "), std::string::npos) << text;
  EXPECT_NE(text.find("ETA 0 s, 3 particles\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("quiet"), std::string::npos) << text;
}

}  // namespace
