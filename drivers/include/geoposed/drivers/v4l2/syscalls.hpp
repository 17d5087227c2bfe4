#pragma once
// V4l2Syscalls: the system calls the V4L2 camera driver makes (open, close, ioctl, mmap,
// munmap, poll), behind one interface so that tests can put a fake device (a kernel
// double that delivers frames, errors, EAGAIN, a vanished fd) where the kernel is.
//
// Convention: every call returns a value >= 0 on success and -errno on failure (the live
// implementation, system_v4l2_syscalls(), reads errno right after the call), so no
// caller depends on thread-local errno surviving in between.

#include <poll.h>
#include <sys/types.h>

#include <cstddef>

namespace geoposed::drivers {

class V4l2Syscalls {
 public:
  virtual ~V4l2Syscalls() = default;
  /// open(2): a file descriptor, or -errno.
  virtual int open(const char* path, int flags) = 0;
  virtual int close(int fd) = 0;
  /// ioctl(2) with a pointer argument (every V4L2 request has one): 0, or -errno.
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  /// mmap(2) of `length` bytes at `offset` of `fd`, shared, read/write: 0 and `*addr`
  /// set, or -errno.
  virtual int mmap(std::size_t length, int fd, off_t offset, void** addr) = 0;
  virtual int munmap(void* addr, std::size_t length) = 0;
  /// poll(2): the number of ready descriptors, 0 on timeout, or -errno.
  virtual int poll(pollfd* fds, nfds_t n, int timeout_ms) = 0;
};

/// The kernel's: the real system calls.
V4l2Syscalls& system_v4l2_syscalls();

}  // namespace geoposed::drivers
