#pragma once
// The contract every fuzz harness in tests/fuzz/ follows.
//
// A harness is one function, LLVMFuzzerTestOneInput, that feeds arbitrary bytes to one
// parser that takes outside input and checks what must hold for ANY input: no crash, no
// exception other than the parser's documented InputError, and the parser's own
// invariants (FUZZ_CHECK). It is built two ways (tests/fuzz/CMakeLists.txt):
//   * with clang and -fsanitize=fuzzer (scripts/fuzz): coverage-guided libFuzzer;
//   * with any compiler, linked to replay_main.cpp: runs the seed corpus plus a bounded,
//     seeded set of mutations of it (the short run in the test suite).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

/// An invariant of the parser under test; aborts (a crash to the fuzzer) when it fails.
#define FUZZ_CHECK(cond)                                                              \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)

/// A new private directory for a harness's scratch files, on tmpfs (/dev/shm) where
/// there is one: a harness rewrites its files for every input, and a disk file system
/// flushes a truncated-and-rewritten file (ext4's auto_da_alloc), which is 10x slower.
inline std::filesystem::path fuzz_scratch_dir(const char* name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path base = fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0
                            ? fs::path("/dev/shm")
                            : fs::temp_directory_path();
  std::string tmpl = (base / (std::string("geoposed-") + name + "-XXXXXX")).string();
  FUZZ_CHECK(::mkdtemp(tmpl.data()) != nullptr);
  return tmpl;
}
