// The command-line conventions of docs/cli.md on the real executables: unknown
// subcommands named as git does, usage errors exit 2 with the program's prefix and a
// pointer to --help, negative numbers refused for unsigned options, --help exits 0.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using testing::run;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

TEST(CliConventions, UnknownSubcommandIsNamedAsGitDoes) {
  auto r = run({GEOPOSED_BINARY, "foo"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "geoposed: 'foo' is not a geoposed command. See 'geoposed --help'.\n");
  EXPECT_EQ(r.out, "");

  r = run({GEOPOSED_BINARY, "session", "inf"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            "geoposed: 'inf' is not a geoposed session command. See 'geoposed session --help'.\n");

  r = run({GEOPOSECTL_BINARY, "--socket", "/nonexistent", "wach"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "geoposectl: 'wach' is not a geoposectl command. See 'geoposectl --help'.\n");
}

TEST(CliConventions, EveryUsageErrorExitsTwoWithThePrefix) {
  testing::TempDir dir;
  const std::string out = (dir / "s").string();
  struct Case {
    std::vector<std::string> argv;
    std::string prefix, names;  // the message starts with prefix and names the fault
  };
  const std::vector<Case> cases = {
      {{GEOPOSED_BINARY}, "geoposed: ", "subcommand"},
      {{GEOPOSED_BINARY, "gnss"}, "geoposed gnss: ", "subcommand"},
      {{GEOPOSED_BINARY, "replay"}, "geoposed replay: ", "SESSION"},
      {{GEOPOSED_BINARY, "replay", out, "--no-such-option"},
       "geoposed replay: ",
       "--no-such-option"},
      {{GEOPOSED_BINARY, "replay", out, "--pose-rate", "fast"}, "geoposed replay: ", "--pose-rate"},
      {{GEOPOSED_BINARY, "replay", out, "--speed", "fast"}, "geoposed replay: ", "--speed"},
      {{GEOPOSED_BINARY, "simulate", "--out", out, "--seed", "-1"},
       "geoposed simulate: ",
       "--seed"},
      {{GEOPOSED_BINARY, "simulate", "--out", out, "--seed", "x"}, "geoposed simulate: ", "--seed"},
      {{GEOPOSED_BINARY, "simulate", "--scenario", "smoke"}, "geoposed simulate: ", "--out"},
      {{GEOPOSED_BINARY, "bench", "--scenarios", "smoke", "--duration", "-3"},
       "geoposed bench: ",
       "--duration"},
      {{GEOPOSED_BINARY, "bench", out, out, "--rpe-distances", "x"},
       "geoposed bench: ",
       "--rpe-distances"},
      {{GEOPOSED_BINARY, "run"}, "geoposed run: ", "--config"},
      {{GEOPOSED_BINARY, "gnss", "decode", "--end-of-epoch", "XXX"},
       "geoposed gnss decode: ",
       "--end-of-epoch"},
      {{GEOPOSECTL_BINARY, "watch", "--count", "-1"}, "geoposectl watch: ", "--count"},
      {{GEOPOSECTL_BINARY, "watch", "--bogus"}, "geoposectl watch: ", "--bogus"},
  };
  for (const Case& c : cases) {
    std::string line;
    for (const auto& a : c.argv) line += a + " ";
    SCOPED_TRACE(line);
    const auto r = run(c.argv);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(starts_with(r.err, c.prefix)) << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << r.err;
  }
  // Nothing was written for the refused --seed.
  EXPECT_FALSE(std::filesystem::exists(dir / "s"));
}

TEST(CliConventions, ParseErrorsPointAtTheSubcommandsHelp) {
  const auto r = run({GEOPOSED_BINARY, "replay"});
  EXPECT_NE(r.err.find("See 'geoposed replay --help'."), std::string::npos) << r.err;
}

TEST(CliConventions, FailedWorkExitsOneWithThePrefix) {
  testing::TempDir dir;
  auto r = run({GEOPOSED_BINARY, "replay", (dir / "missing").string(), "--no-slam"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(starts_with(r.err, "geoposed replay: ")) << r.err;
  r = run({GEOPOSED_BINARY, "gnss", "decode", (dir / "missing.nmea").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(starts_with(r.err, "geoposed gnss decode: ")) << r.err;
  EXPECT_NE(r.err.find("missing.nmea"), std::string::npos) << r.err;
  r = run({GEOPOSECTL_BINARY, "--socket", (dir / "none.sock").string(), "status"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(starts_with(r.err, "geoposectl: ")) << r.err;
}

TEST(CliConventions, HelpAndVersionExitZero) {
  for (const std::vector<std::string>& argv :
       std::vector<std::vector<std::string>>{{GEOPOSED_BINARY, "--help"},
                                             {GEOPOSED_BINARY, "replay", "--help"},
                                             {GEOPOSED_BINARY, "session", "info", "--help"},
                                             {GEOPOSECTL_BINARY, "watch", "--help"}}) {
    const auto r = run(argv);
    EXPECT_EQ(r.exit_code, 0) << argv[1];
    EXPECT_NE(r.out.find("Usage: "), std::string::npos) << r.out;
  }
  // The usage line names the program, not the path it was started by.
  EXPECT_NE(run({GEOPOSED_BINARY, "replay", "--help"}).out.find("Usage: geoposed replay"),
            std::string::npos);
  EXPECT_NE(run({GEOPOSED_BINARY, "--help"}).out.find("Exit status:"), std::string::npos);
  const auto v = run({GEOPOSED_BINARY, "--version"});
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_TRUE(starts_with(v.out, "geoposed ")) << v.out;
}

}  // namespace
}  // namespace geoposed
