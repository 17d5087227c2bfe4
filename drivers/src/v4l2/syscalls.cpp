#include "geoposed/drivers/v4l2/syscalls.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace geoposed::drivers {
namespace {

int result(int r) { return r < 0 ? -errno : r; }

class SystemV4l2Syscalls final : public V4l2Syscalls {
 public:
  int open(const char* path, int flags) override { return result(::open(path, flags)); }
  int close(int fd) override { return result(::close(fd)); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do {
      r = ::ioctl(fd, request, arg);
    } while (r < 0 && errno == EINTR);
    return result(r);
  }
  int mmap(std::size_t length, int fd, off_t offset, void** addr) override {
    void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
    if (p == MAP_FAILED) return -errno;
    *addr = p;
    return 0;
  }
  int munmap(void* addr, std::size_t length) override { return result(::munmap(addr, length)); }
  int poll(pollfd* fds, nfds_t n, int timeout_ms) override {
    return result(::poll(fds, n, timeout_ms));
  }
};

}  // namespace

V4l2Syscalls& system_v4l2_syscalls() {
  static SystemV4l2Syscalls s;
  return s;
}

}  // namespace geoposed::drivers
