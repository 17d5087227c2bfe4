// systemd/geoposed.service and geoposed.socket, as configured for the install prefix:
// `systemd-analyze verify` is clean and `systemd-analyze security --offline=yes` rates
// the service 1.5 or lower, also with the camera and the recorder in use (the camera's
// device ACL and group, the state directory the example configuration records into,
// and docs/service.md's drop-in for recording elsewhere); ExecStart names the installed
// executable.

#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <utility>
#include <vector>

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

/// `systemd-analyze security --offline=yes` of the unit (with `drop_ins`, each a file
/// of geoposed.service.d/, read from an image root): its output and exposure.
struct Security {
  std::string out;
  double exposure = 99;
};
Security security(const std::vector<std::pair<std::string, std::string>>& drop_ins = {}) {
  testing::TempDir root;
  const auto units = root / "etc/systemd/system";
  testing::write_file(units / "geoposed.service", testing::read_file(kUnits + "/geoposed.service"));
  for (const auto& [name, text] : drop_ins)
    testing::write_file(units / "geoposed.service.d" / name, text);
  const auto r = testing::run({"/usr/bin/systemd-analyze", "security", "--offline=yes",
                               "--root=" + root.path().string(), "geoposed.service"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Security s{r.out};
  std::smatch m;
  const std::regex overall("Overall exposure level for geoposed\\.service: ([0-9]+\\.[0-9])");
  EXPECT_TRUE(std::regex_search(r.out, m, overall)) << r.out;
  if (!m.empty()) s.exposure = std::stod(m[1]);
  return s;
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

// The camera (V4L2 devices, group video) and the recorder (the state directory, or
// another directory through the documented drop-in) are what the unit grants, and the
// exposure stays <= 1.5 with them.
TEST(SystemdUnits, SecurityWithTheCameraAndTheRecorderAtMostOnePointFive) {
  const std::string unit = testing::read_file(kUnits + "/geoposed.service");
  EXPECT_TRUE(std::regex_search(unit, std::regex("\\nSupplementaryGroups=[^\\n]*\\bvideo\\b")));
  EXPECT_TRUE(std::regex_search(unit, std::regex("\\nStateDirectory=geoposed\\n")));
  // The example configuration records into the state directory (/var/lib/geoposed).
  const std::string config = testing::read_file(GEOPOSED_EXAMPLE_CONFIG);
  EXPECT_TRUE(std::regex_search(
      config, std::regex("\\nrecord:\\n  directory: /var/lib/geoposed/recordings\\b")));

  // docs/service.md's drop-in for recording elsewhere.
  const Security s = security({{"record.conf", "[Service]\nReadWritePaths=/data\n"}});
  EXPECT_LE(s.exposure, 1.5) << s.out;
  // The device ACL systemd reads from the unit holds the cameras.
  std::smatch acl;
  ASSERT_TRUE(std::regex_search(s.out, acl, std::regex("DeviceAllow=[^\\n]*"))) << s.out;
  EXPECT_NE(acl.str().find("char-video4linux:rw"), std::string::npos) << acl.str();
  // The drop-in directory is read in this mode (else the check above would be vacuous):
  // one that loosens the unit raises the exposure.
  const Security loose =
      security({{"record.conf", "[Service]\nReadWritePaths=/data\n"},
                {"loose.conf", "[Service]\nProtectHome=no\nPrivateNetwork=no\n"}});
  EXPECT_GT(loose.exposure, s.exposure) << loose.out;
}

}  // namespace
}  // namespace geoposed
