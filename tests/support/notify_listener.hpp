#pragma once
// NotifyListener: the service manager's side of sd_notify for process tests. Binds a
// datagram socket at `path` (pass it to the child as NOTIFY_SOCKET) and collects the
// messages on its own thread, as systemd would (a full datagram queue would block the
// sender).

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace geoposed::testing {

class NotifyListener {
 public:
  explicit NotifyListener(const std::filesystem::path& path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    if (fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
    if (fd_ >= 0) thread_ = std::thread([this] { run(); });
  }
  ~NotifyListener() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
  }
  NotifyListener(const NotifyListener&) = delete;
  NotifyListener& operator=(const NotifyListener&) = delete;

  bool ok() const { return fd_ >= 0; }
  std::vector<std::string> messages() {
    std::lock_guard lock(mu_);
    return messages_;
  }
  /// Index of the first message at or after `from` that starts with `prefix`, or -1.
  int find(const std::string& prefix, int from = 0) {
    std::lock_guard lock(mu_);
    for (std::size_t i = static_cast<std::size_t>(std::max(from, 0)); i < messages_.size(); ++i)
      if (messages_[i].rfind(prefix, 0) == 0) return static_cast<int>(i);
    return -1;
  }
  /// Every message so far, one per line (for failure messages).
  std::string all() {
    std::lock_guard lock(mu_);
    std::string s;
    for (const auto& m : messages_) s += m + "\n";
    return s;
  }
  /// True when some message so far contains `text`.
  bool seen(const std::string& text) {
    std::lock_guard lock(mu_);
    for (const auto& m : messages_)
      if (m.find(text) != std::string::npos) return true;
    return false;
  }

 private:
  void run() {
    timeval tv{0, 50000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[4096];
    while (!stop_) {
      const ssize_t n = recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) continue;
      std::lock_guard lock(mu_);
      messages_.emplace_back(buf, static_cast<std::size_t>(n));
    }
  }
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::vector<std::string> messages_;
  std::thread thread_;
};

}  // namespace geoposed::testing
