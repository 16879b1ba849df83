#pragma once
// A child process for multi-process DDS tests: started with fork/exec, its stdout and stderr
// captured through one pipe (read on a thread so a chatty child never blocks), waited for with a
// bound and killed when the bound passes.

#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace vantage::dds::testing {

class ChildProcess {
 public:
  /// Starts `program` with `args`. Throws std::runtime_error when fork/exec fails.
  ChildProcess(const std::string& program, const std::vector<std::string>& args);
  /// Kills the child if it still runs.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Sends `signal` (e.g. SIGTERM).
  void signal(int signal);
  int pid() const { return pid_; }
  /// Waits at most `timeout` for the child to end. Returns its exit code, 128 + signal when
  /// killed by one, or -1 on timeout (the child is then killed).
  int wait(std::chrono::milliseconds timeout);
  /// Everything the child wrote so far (stdout and stderr interleaved).
  std::string output() const;
  /// Waits at most `timeout` until `text` appears in output().
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout) const;

 private:
  int pid_ = -1;
  int fd_ = -1;
  bool reaped_ = false;
  mutable std::mutex mutex_;
  std::string output_;
  std::thread reader_;
};

}  // namespace vantage::dds::testing
