#pragma once
// Running a helper program (gnuplot, and chromium in the tests) without a shell:
// the arguments go to posix_spawnp as they are, so nothing in them is interpreted.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tmls::report {

struct ChildResult {
  bool started = false;     // false: the program was not found or could not run
  bool timed_out = false;   // killed after the time limit
  int exit_code = -1;       // exit status; -1 when killed by a signal or not started
};

// Runs argv[0] (looked up in PATH) with stdin from /dev/null or `stdin_file`, stdout
// and stderr into the given files (empty path = /dev/null). Waits at most
// `timeout_s` seconds, then kills it.
ChildResult run_child(const std::vector<std::string>& argv, const std::filesystem::path& stdin_file,
                      const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file,
                      double timeout_s);

// A child started ahead of its work, its standard input a pipe: it starts up (loads
// its libraries) at once and then waits at its first read; finish() gives it its
// input, closes the pipe and waits for it as run_child does. Destroyed unfinished, it
// is killed with what it started.
class PendingChild {
 public:
  // argv as for run_child; stdout and stderr into the given files (empty = /dev/null).
  // With `reply_pipe` the child's descriptor 3 is a pipe that read_reply() reads.
  PendingChild(const std::vector<std::string>& argv, const std::filesystem::path& stdout_file,
               const std::filesystem::path& stderr_file, bool reply_pipe = false);
  ~PendingChild();
  PendingChild(const PendingChild&) = delete;
  PendingChild& operator=(const PendingChild&) = delete;
  bool started() const { return pid_ > 0; }
  // Part of the input, now, the pipe left open; false when the child has gone.
  bool send(std::string_view input);
  // The first line the child writes to its descriptor 3, without its '\n'; false
  // when the child closes it (or ends) before a whole line, or after timeout_s.
  // Once only (the pipe is closed after it).
  bool read_reply(std::string& line, double timeout_s);
  // Once only. A child that ended before reading its input gives its exit status.
  ChildResult finish(std::string_view input, double timeout_s);

 private:
  int pid_ = -1;
  int stdin_fd_ = -1;
  int reply_fd_ = -1;
};

// Is `program` an executable file in PATH (or a path to one)?
std::filesystem::path find_program(const std::string& program);

}  // namespace tmls::report
