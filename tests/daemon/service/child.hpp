#pragma once
// A child process running in the background while a test talks to it: its stdout is
// read line by line, its stderr collected, and it is stopped with a signal.

#include <sys/types.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace geoposed::testing {

class Child {
 public:
  /// Starts argv[0] (a path) with extra environment variables "NAME=VALUE".
  explicit Child(const std::vector<std::string>& argv, const std::vector<std::string>& env = {});
  ~Child();  ///< kills (SIGKILL) and reaps the child if it is still running
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// The next line of stdout (without '\n'), waiting up to timeout_ms; empty at EOF or timeout.
  std::optional<std::string> read_line(int timeout_ms);
  /// Reads stdout lines until one starts with `prefix`; returns the rest of that line.
  std::optional<std::string> wait_for(const std::string& prefix, int timeout_ms);
  /// Sends `sig`, waits for exit; returns the exit status (128 + signal if killed).
  int stop(int sig, int timeout_ms = 10000);
  /// Waits for the child to exit by itself (reading its stdout meanwhile); returns the
  /// exit status as stop() does, or -1 when it is still running after timeout_ms.
  int wait_exit(int timeout_ms);
  /// Everything the child wrote to stderr so far (drains the pipe).
  const std::string& err();
  pid_t pid() const { return pid_; }

 private:
  void drain_err(int timeout_ms);
  pid_t pid_ = -1;
  int out_ = -1, err_fd_ = -1;
  std::string out_buf_, err_buf_;
  bool reaped_ = false;
  int status_ = -1;
};

}  // namespace geoposed::testing
