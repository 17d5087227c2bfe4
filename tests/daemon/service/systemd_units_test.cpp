// systemd/geoposed.service and geoposed.socket, as configured for the install prefix:
// `systemd-analyze verify` is clean and `systemd-analyze security --offline=yes` rates
// the service 1.5 or lower; ExecStart names the installed executable.

#include <gtest/gtest.h>

#include <regex>

#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

const std::string kUnits = GEOPOSED_SYSTEMD_DIR;

TEST(SystemdUnits, VerifyIsClean) {
  // verify wants ExecStart's binary to exist: check a copy pointing at the built one.
  testing::TempDir dir;
  std::string service = testing::read_file(kUnits + "/geoposed.service");
  const std::string installed = GEOPOSED_INSTALLED_BINARY;
  const auto at = service.find(installed);
  ASSERT_NE(at, std::string::npos);
  service.replace(at, installed.size(), GEOPOSED_BINARY);
  testing::write_file(dir / "geoposed.service", service);
  testing::write_file(dir / "geoposed.socket", testing::read_file(kUnits + "/geoposed.socket"));
  const auto r =
      testing::run({"/usr/bin/systemd-analyze", "verify", (dir / "geoposed.service").string(),
                    (dir / "geoposed.socket").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out, "");
}

TEST(SystemdUnits, SecurityExposureAtMostOnePointFive) {
  const auto r = testing::run(
      {"/usr/bin/systemd-analyze", "security", "--offline=yes", kUnits + "/geoposed.service"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  const std::regex overall("Overall exposure level for geoposed\\.service: ([0-9]+\\.[0-9])");
  ASSERT_TRUE(std::regex_search(r.out, m, overall)) << r.out;
  EXPECT_LE(std::stod(m[1]), 1.5) << r.out;
}

}  // namespace
}  // namespace geoposed
