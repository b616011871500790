#include "tmls/report/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <thread>

extern char** environ;

namespace tmls::report {
namespace {

std::string or_dev_null(const std::filesystem::path& p) { return p.empty() ? std::string("/dev/null") : p.string(); }

// Waits for `pid` at most `timeout_s`, then kills its process group. A pidfd (Linux
// 5.3) wakes the wait the moment the child ends; without one, waitpid is polled at
// 1 ms (a coarser poll added up to its step to every plot batch).
bool wait_child(pid_t pid, double timeout_s, int* status, ChildResult* result) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  for (;;) {
    const pid_t w = ::waitpid(pid, status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) {
      if (pidfd >= 0) ::close(pidfd);
      return false;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now > deadline) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, status, 0);
      result->timed_out = true;
      if (pidfd >= 0) ::close(pidfd);
      return false;
    }
    if (pidfd >= 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count() + 1;
      pollfd p{pidfd, POLLIN, 0};
      ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  if (pidfd >= 0) ::close(pidfd);
  return true;
}

// posix_spawn of `program` in a process group of its own (so that a timeout also ends
// what it started), stdin from `in` or, when stdin_fd >= 0, that descriptor.
// `reply_fd` >= 0: the child's descriptor 3.
pid_t spawn(const std::filesystem::path& program, const std::vector<std::string>& argv, const std::string& in,
            int stdin_fd, const std::string& out, const std::string& err, int reply_fd = -1) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdin_fd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdin_fd, 0);
  } else {
    posix_spawn_file_actions_addopen(&actions, 0, in.c_str(), O_RDONLY, 0);
  }
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (reply_fd >= 0) posix_spawn_file_actions_adddup2(&actions, reply_fd, 3);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, program.c_str(), &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  return rc == 0 ? pid : -1;
}

// All of `data` into the pipe `fd`; false when the reader has gone. SIGPIPE is
// blocked in this thread meanwhile, and one it raised is taken, so a child that
// ended early does not end this process.
bool write_to_pipe(int fd, std::string_view data) {
  sigset_t pipe_signal, old;
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_signal, &old);
  bool ok = true;
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  if (!ok) {
    const timespec now{0, 0};
    while (sigtimedwait(&pipe_signal, nullptr, &now) == SIGPIPE) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

}  // namespace

std::filesystem::path find_program(const std::string& program) {
  if (program.find('/') != std::string::npos) {
    return ::access(program.c_str(), X_OK) == 0 ? std::filesystem::path(program) : std::filesystem::path();
  }
  const char* path_env = std::getenv("PATH");
  const std::string path = path_env ? path_env : "/usr/local/bin:/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= path.size()) {
    std::size_t stop = path.find(':', start);
    if (stop == std::string::npos) stop = path.size();
    const std::string dir = path.substr(start, stop - start);
    if (!dir.empty()) {
      const std::filesystem::path candidate = std::filesystem::path(dir) / program;
      std::error_code ec;
      if (std::filesystem::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    start = stop + 1;
  }
  return {};
}

ChildResult run_child(const std::vector<std::string>& argv, const std::filesystem::path& stdin_file,
                      const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file,
                      double timeout_s) {
  ChildResult result;
  if (argv.empty()) return result;
  const std::filesystem::path program = find_program(argv[0]);
  if (program.empty()) return result;

  const pid_t pid = spawn(program, argv, or_dev_null(stdin_file), -1, or_dev_null(stdout_file), or_dev_null(stderr_file));
  if (pid <= 0) return result;
  result.started = true;

  int status = 0;
  if (!wait_child(pid, timeout_s, &status, &result)) return result;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  return result;
}

PendingChild::PendingChild(const std::vector<std::string>& argv, const std::filesystem::path& stdout_file,
                           const std::filesystem::path& stderr_file, bool reply_pipe) {
  if (argv.empty()) return;
  const std::filesystem::path program = find_program(argv[0]);
  if (program.empty()) return;
  // Both pipes close-on-exec: the child gets only the ends dup2 gives it.
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return;
  int reply[2] = {-1, -1};
  if (reply_pipe && ::pipe2(reply, O_CLOEXEC) != 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (reply[1] == 3) {  // dup2 onto itself would keep close-on-exec: move it up first
    const int moved = ::fcntl(reply[1], F_DUPFD_CLOEXEC, 4);
    ::close(reply[1]);
    reply[1] = moved;
    if (moved < 0) {
      for (const int fd : {fds[0], fds[1], reply[0]}) ::close(fd);
      return;
    }
  }
  const pid_t pid = spawn(program, argv, {}, fds[0], or_dev_null(stdout_file), or_dev_null(stderr_file), reply[1]);
  ::close(fds[0]);
  if (reply[1] >= 0) ::close(reply[1]);
  if (pid <= 0) {
    ::close(fds[1]);
    if (reply[0] >= 0) ::close(reply[0]);
    return;
  }
  pid_ = pid;
  stdin_fd_ = fds[1];
  reply_fd_ = reply[0];
}

bool PendingChild::send(std::string_view input) { return stdin_fd_ >= 0 && write_to_pipe(stdin_fd_, input); }

bool PendingChild::read_reply(std::string& line, double timeout_s) {
  line.clear();
  if (reply_fd_ < 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool complete = false;
  char buffer[256];
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left < 0) break;
    pollfd p{reply_fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left + 1, 1000)));
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t n = ::read(reply_fd_, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // closed: the child ended or closed it
    line.append(buffer, static_cast<std::size_t>(n));
    if (const std::size_t end = line.find('\n'); end != std::string::npos) {
      line.resize(end);
      complete = true;
      break;
    }
  }
  ::close(reply_fd_);
  reply_fd_ = -1;
  if (!complete) line.clear();
  return complete;
}

PendingChild::~PendingChild() {
  if (reply_fd_ >= 0) ::close(reply_fd_);
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  if (pid_ > 0) {
    ::kill(-pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
}

ChildResult PendingChild::finish(std::string_view input, double timeout_s) {
  ChildResult result;
  if (pid_ <= 0) return result;
  result.started = true;
  write_to_pipe(stdin_fd_, input);  // a child that has gone is seen by the wait
  ::close(stdin_fd_);
  stdin_fd_ = -1;
  const pid_t pid = pid_;
  pid_ = -1;
  int status = 0;
  if (!wait_child(pid, timeout_s, &status, &result)) return result;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  return result;
}

}  // namespace tmls::report
