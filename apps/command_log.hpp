#pragma once
// DIR/log.txt, as LIGGGHTS users know log.liggghts: everything a command prints on stdout and
// stderr (its progress lines, warnings, results and the error line), appended per invocation
// between a header line (start time, version, command line) and a closing line (exit code, wall
// time). The process's stdout and stderr file descriptors are redirected into a pipe (a
// pseudo-terminal when they were a terminal, so that progress is still rewritten in place and
// stdout still line-buffered) read by one thread that passes every byte on to where it went
// before and writes whole lines to the log. So the lines the libraries print with fprintf, those
// of OpenMP threads and those of child processes (the report script) are logged without them
// knowing; lines of threads interleave as on the terminal, and a line is never cut by another.
//
// On a terminal a progress line is rewritten in place (\r); the log keeps one of those every
// --progress-interval seconds and the last one, as plain lines, so it reads like the log of a run
// with stderr in a file.
//
// The log is opened once DIR exists: the commands create DIR only after their checks pass, so a
// command that fails before leaves no folder behind; the lines printed before are held and
// written then. Under an MPI launcher rank 0 writes DIR/log.txt and rank N > 0 writes
// DIR/log.rankN.txt (only if it prints anything), so the ranks' lines do not mix in one file.
#include <string>

namespace pb::app {

// Starts copying stdout and stderr into DIR/command_log_name(), after DIR has been checked
// (check_output_dir). Only the first call of a process starts a log: a pipeline's stages and its
// report write into the pipeline's DIR/log.txt. If the log cannot be set up or written, the
// command goes on without it (with a warning).
void start_command_log(const std::string& dir, double progress_interval_s = 10.0);

// Ends the copy after the last line (main calls it after printing the error, if any), writes the
// closing line and puts stdout and stderr back. Does nothing when no log was started.
void finish_command_log(int exit_code);

// "log.txt", or "log.rankN.txt" for rank N > 0 of an MPI launch (read from the launcher's
// environment, so that commands which do not use MPI do not initialise it).
std::string command_log_name();

}  // namespace pb::app
