#pragma once
// The tests' one way to start a program as a child process (header only): argv from strings,
// stdout optionally into a file. The caller waits for it (waitpid).

#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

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

}  // namespace vantage::test
