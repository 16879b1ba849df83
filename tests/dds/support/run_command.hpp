#pragma once
// The tests' one way to run a command line and read what it prints (header only).

#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <utility>

namespace vantage::test {

/// Runs `command` in a shell: its exit status (-1 when it did not exit) and its stdout.
inline std::pair<int, std::string> run_command(const std::string& command) {
  std::string output;
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) return {-1, ""};
  char buffer[4096];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, p)) output.append(buffer, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

}  // namespace vantage::test
