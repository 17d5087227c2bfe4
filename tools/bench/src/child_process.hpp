#pragma once
// Runs a helper program (`geoposed simulate`/`replay` in a batch, the plot script) as a
// child process of the bench, its output going to a log file.

#include <filesystem>
#include <string>
#include <vector>

namespace geoposed::bench {

/// How run_child opens its log: appended to (a batch's log of many runs) or replaced.
enum class ChildLog { kAppend, kTruncate };

/// Runs argv[0] (a path, not searched in PATH) with argv, stdin from /dev/null and
/// stdout + stderr into `log`, and waits for it. Returns its exit status, or 128 + the
/// signal that ended it. Throws std::runtime_error when it cannot be started (the message
/// names argv[0] and the reason).
int run_child(const std::vector<std::string>& argv, const std::filesystem::path& log,
              ChildLog mode);

}  // namespace geoposed::bench
