#pragma once
// The tests' one way to start a program as a child process and wait for it to end (header
// only): argv from strings, stdout optionally into a file.

#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "support/wait.hpp"

namespace vantage::test {

/// Forks and execs `args[0]` with `args`; its stdout into `stdout_file` when given. The child
/// exits 127 when the program cannot be executed. Returns the child's pid (-1 if fork failed).
inline pid_t spawn(std::vector<std::string> args, const std::filesystem::path& stdout_file = {}) {
  const std::string out = stdout_file.string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!out.empty()) {
      const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) ::dup2(fd, STDOUT_FILENO);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits for `pid`, calling `tick` every 50 ms: its exit code (128 + the signal when a signal ended
/// it), or nothing after `limit`, when it is killed.
inline std::optional<int> wait_exit(pid_t pid, std::chrono::seconds limit, const std::function<void()>& tick = [] {}) {
  std::optional<int> code;
  const auto exited = [&] {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) != pid) {
      tick();
      return false;
    }
    code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return true;
  };
  if (wait_until(exited, limit, std::chrono::milliseconds(50))) return code;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return std::nullopt;
}

}  // namespace vantage::test
