#pragma once
// Signal handling shared by `geoposed run` and `geoposed replay`: no work in a signal
// handler. The signals are blocked in every thread (construct these objects before any
// thread is started: threads inherit the mask) and read from a signalfd.
//
//   SignalFd    the main loop waits on it (run: SIGTERM/SIGINT stop, SIGHUP reload).
//   StopSignals a watcher thread that sets a flag on the first SIGTERM/SIGINT (replay:
//               the reader stops, the results are written); after it, the signals are
//               unblocked in the watcher, so a second one kills the process as usual.

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <atomic>
#include <initializer_list>
#include <stdexcept>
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

class StopSignals {
 public:
  StopSignals() : fd_({SIGTERM, SIGINT}) {
    watcher_ = std::thread([this] {
      bool seen = false;
      while (!done_.load()) {
        if (seen) {
          ::poll(nullptr, 0, 50);
          continue;
        }
        const int sig = fd_.wait(50);
        if (sig == 0) continue;
        signal_.store(sig);
        stop_.store(true);
        seen = true;
        // From now on this thread takes SIGTERM/SIGINT with their default action.
        pthread_sigmask(SIG_UNBLOCK, &fd_.set(), nullptr);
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
  std::atomic<bool> stop_{false}, done_{false};
  std::atomic<int> signal_{0};
  std::thread watcher_;
};

}  // namespace geoposed
