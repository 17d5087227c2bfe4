#pragma once
// Listening sockets for the transport: created (a Unix socket at a path, a TCP socket
// on HOST:PORT) or taken over from systemd socket activation. Protocol-agnostic.
//
// Every socket returned is non-blocking and close-on-exec. Failures throw
// std::runtime_error naming the path or address.

#include <string>
#include <vector>

namespace geoposed::service {

/// A Unix listening socket at `path`, its directory created if missing, chmod `mode`,
/// chown to `group` (empty: unchanged). A stale socket file there is replaced; a live
/// one (another server answers) or a file that is not a socket is an error.
int listen_unix(const std::string& path, unsigned mode, const std::string& group);

/// A TCP listening socket on "HOST:PORT" or "[V6ADDR]:PORT" (port 0: any free one);
/// `bound` receives the address actually bound. `what` starts the error messages
/// ("gpsd address").
int listen_tcp(const std::string& address, std::string& bound, const std::string& what);

/// The path of a Unix socket, empty for other sockets.
std::string unix_path_of(int fd);

/// One listening socket passed in by systemd.
struct ActivatedSocket {
  int fd = -1;
  std::string name;  ///< its FileDescriptorName= (LISTEN_FDNAMES), may be empty
};

/// The listening stream sockets passed in by systemd (sd_listen_fds_with_names; the
/// environment variables are unset), others logged and skipped. Empty without them.
std::vector<ActivatedSocket> take_activated_sockets();

}  // namespace geoposed::service
