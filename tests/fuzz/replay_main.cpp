// The driver of a fuzz harness when it is not built with libFuzzer (the test suite's
// short run): runs every seed file, then a bounded, seeded set of mutations of them.
//
//   fuzz_X [--mutations N] [--seed S] [--max-len L] FILE_OR_DIR...
//
// The mutations are those a fuzzer starts with (bit flips, interesting bytes, inserted
// and deleted runs, duplicated runs, splices of two seeds, truncation), drawn from a
// std::mt19937_64 seeded with S, so a run is reproducible: a failure prints the seed and
// the mutation number, and the input is written to fuzz-crash-<name>-<seed>-<n>.
// This is not coverage-guided; scripts/fuzz runs the real fuzzer.

#include <algorithm>
#include <array>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "fuzz_target.hpp"

namespace {
namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

Bytes read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The input being run, so that an abort can save it.
const Bytes* g_current = nullptr;
std::string g_crash_name;

void save_crash(int sig) {
  if (g_current) {
    std::ofstream out(g_crash_name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(g_current->data()),
              static_cast<std::streamsize>(g_current->size()));
    std::fprintf(stderr, "input written to %s\n", g_crash_name.c_str());
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void run_one(const Bytes& input, const std::string& crash_name) {
  g_current = &input;
  g_crash_name = crash_name;
  LLVMFuzzerTestOneInput(input.data(), input.size());
  g_current = nullptr;
}

class Mutator {
 public:
  Mutator(std::uint64_t seed, std::size_t max_len) : rng_(seed), max_len_(max_len) {}

  Bytes mutate(const std::vector<Bytes>& seeds) {
    Bytes b = seeds[pick(seeds.size())];
    const int rounds = 1 + static_cast<int>(pick(4));
    for (int r = 0; r < rounds; ++r) step(b, seeds);
    if (b.size() > max_len_) b.resize(max_len_);
    return b;
  }

 private:
  std::size_t pick(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }
  std::uint8_t interesting() {
    static constexpr std::array<std::uint8_t, 20> k = {
        0, 0xff, 0x7f, 0x80, '\n', '\r', ',', ';', ':', '$', '*', '-', '.', '0', '9',
        'e', '{', '[', 0xc3, 0xe2};
    return k[pick(k.size())];
  }
  void step(Bytes& b, const std::vector<Bytes>& seeds) {
    const std::size_t n = b.size();
    switch (pick(8)) {
      case 0:  // flip a bit
        if (n) b[pick(n)] ^= static_cast<std::uint8_t>(1u << pick(8));
        break;
      case 1:  // an interesting byte
        if (n) b[pick(n)] = interesting();
        break;
      case 2:  // insert random bytes
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(n + 1)), 1 + pick(8),
                 static_cast<std::uint8_t>(pick(256)));
        break;
      case 3: {  // delete a run
        if (!n) break;
        const std::size_t at = pick(n), len = 1 + pick(std::min<std::size_t>(n - at, 16));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
                b.begin() + static_cast<std::ptrdiff_t>(at + len));
        break;
      }
      case 4: {  // duplicate a run
        if (!n) break;
        const std::size_t at = pick(n), len = 1 + pick(std::min<std::size_t>(n - at, 32));
        const Bytes run(b.begin() + static_cast<std::ptrdiff_t>(at),
                        b.begin() + static_cast<std::ptrdiff_t>(at + len));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(n + 1)), run.begin(), run.end());
        break;
      }
      case 5: {  // splice: our head, another seed's tail
        const Bytes& o = seeds[pick(seeds.size())];
        const std::size_t cut = pick(n + 1), from = pick(o.size() + 1);
        b.resize(cut);
        b.insert(b.end(), o.begin() + static_cast<std::ptrdiff_t>(from), o.end());
        break;
      }
      case 6:  // truncate
        b.resize(pick(n + 1));
        break;
      default: {  // a random digit run (numbers are what parsers trip on)
        const std::size_t at = pick(n + 1);
        Bytes digits(1 + pick(24));
        for (auto& d : digits) d = static_cast<std::uint8_t>('0' + pick(10));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), digits.begin(), digits.end());
        break;
      }
    }
  }

  std::mt19937_64 rng_;
  std::size_t max_len_;
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t mutations = 0, max_len = 4096;
  std::uint64_t seed = 1;
  std::vector<fs::path> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << name << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--mutations") mutations = std::stoull(value("--mutations"));
    else if (a == "--seed") seed = std::stoull(value("--seed"));
    else if (a == "--max-len") max_len = std::stoull(value("--max-len"));
    else if (a.rfind("-", 0) == 0) {  // libFuzzer flags (e.g. -runs=) are not ours
      std::cerr << "unknown option " << a << "\n";
      return 2;
    } else paths.emplace_back(a);
  }
  std::vector<fs::path> files;
  for (const fs::path& p : paths) {
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::cerr << p << ": no such file or directory\n";
      return 2;
    }
  }
  std::sort(files.begin(), files.end());  // a reproducible order
  std::signal(SIGABRT, save_crash);
  std::signal(SIGSEGV, save_crash);
  const std::string name = fs::path(argv[0]).filename().string();

  std::vector<Bytes> seeds;
  for (const fs::path& f : files) {
    seeds.push_back(read_file(f));
    run_one(seeds.back(), "fuzz-crash-" + name + "-seed-" + f.filename().string());
  }
  if (seeds.empty()) seeds.emplace_back();
  Mutator m(seed, max_len);
  for (std::size_t k = 0; k < mutations; ++k) {
    const Bytes input = m.mutate(seeds);
    run_one(input, "fuzz-crash-" + name + "-" + std::to_string(seed) + "-" + std::to_string(k));
  }
  // The closing line CTest logs: what ran.
  std::cout << name << ": " << files.size() << " seeds, " << mutations
            << " mutations (seed " << seed << "), no crash\n";
  return 0;
}
