#pragma once
// Signal handling shared by `geoposed run` and `geoposed replay`: no work in a signal
// handler. The signals are blocked in every thread (construct these objects before any
// thread is started: threads inherit the mask) and read from a signalfd.
//
//   SignalFd    the main loop waits on it (run: SIGTERM/SIGINT/SIGQUIT stop, SIGHUP
//               reload, SIGUSR1/SIGUSR2 ignored with a log line).
//   StopSignals a watcher thread that sets a flag on the first stop signal (replay:
//               SIGTERM, SIGINT, SIGHUP, SIGQUIT; the reader stops, the results are
//               written); after it, those are unblocked in the watcher, so a second one
//               kills the process as usual. SIGUSR1/SIGUSR2 are ignored (reported to a
//               callback), so that no stray signal kills a replay without its results.

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <atomic>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <thread>

namespace geoposed {

class SignalFd {
 public:
  explicit SignalFd(std::initializer_list<int> signals) {
    sigemptyset(&set_);
    for (int s : signals) sigaddset(&set_, s);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);  // threads started later inherit the mask
    fd_ = ::signalfd(-1, &set_, SFD_CLOEXEC | SFD_NONBLOCK);
    if (fd_ < 0) {
      pthread_sigmask(SIG_SETMASK, &old_, nullptr);
      throw std::runtime_error("signalfd failed");
    }
  }
  ~SignalFd() {
    ::close(fd_);
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SignalFd(const SignalFd&) = delete;
  SignalFd& operator=(const SignalFd&) = delete;

  /// Waits up to `timeout_ms` for a signal; 0 when none came.
  int wait(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return 0;
    signalfd_siginfo info{};
    if (::read(fd_, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) return 0;
    return static_cast<int>(info.ssi_signo);
  }
  const sigset_t& set() const { return set_; }

 private:
  sigset_t set_{}, old_{};
  int fd_ = -1;
};

/// "SIGTERM" etc. for the signals handled here; "signal N" for others.
inline std::string signal_name(int sig) {
  switch (sig) {
    case SIGTERM:
      return "SIGTERM";
    case SIGINT:
      return "SIGINT";
    case SIGHUP:
      return "SIGHUP";
    case SIGQUIT:
      return "SIGQUIT";
    case SIGUSR1:
      return "SIGUSR1";
    case SIGUSR2:
      return "SIGUSR2";
    default:
      return "signal " + std::to_string(sig);
  }
}

class StopSignals {
 public:
  /// `on_ignored` is called on the watcher thread with each SIGUSR1/SIGUSR2 (for a log
  /// line); may be empty.
  explicit StopSignals(std::function<void(int)> on_ignored = {})
      : fd_({SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2}),
        on_ignored_(std::move(on_ignored)) {
    sigemptyset(&stop_set_);
    for (int s : {SIGTERM, SIGINT, SIGHUP, SIGQUIT}) sigaddset(&stop_set_, s);
    watcher_ = std::thread([this] {
      while (!done_.load()) {
        const int sig = fd_.wait(50);
        if (sig == 0) continue;
        if (sig == SIGUSR1 || sig == SIGUSR2) {
          if (on_ignored_) on_ignored_(sig);
          continue;
        }
        if (stop_.load()) continue;  // the first one counts (later ones kill, see below)
        signal_.store(sig);
        stop_.store(true);
        // From now on this thread takes the stop signals with their default action.
        pthread_sigmask(SIG_UNBLOCK, &stop_set_, nullptr);
      }
    });
  }
  ~StopSignals() {
    done_.store(true);
    watcher_.join();
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  const std::atomic<bool>& stop() const { return stop_; }
  bool stopped() const { return stop_.load(); }
  int signal() const { return signal_.load(); }

 private:
  SignalFd fd_;
  sigset_t stop_set_{};
  std::function<void(int)> on_ignored_;
  std::atomic<bool> stop_{false}, done_{false};
  std::atomic<int> signal_{0};
  std::thread watcher_;
};

}  // namespace geoposed
