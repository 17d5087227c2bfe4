// systemd/60-geoposed-iio.rules, run by udev's own rule engine (`udevadm test`, in a
// private mount namespace, on a fake IIO device in a fake /sys: udev_rule_run.sh): it
// parses without a complaint, prepares a listed IMU the way the driver expects to find
// it (elements, clock, rate, length, buffer enabled; in the kernel's order), and the
// driver then uses that buffer without writing to sysfs; unlisted devices are left
// alone, a local rule adds one or opts one out; the group it gives the device node is
// the unit's SupplementaryGroups= and a geoposed.sysusers group. `udevadm verify`
// where udevadm has it (systemd >= 254).

#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "fake_iio.hpp"
#include "geoposed/drivers/iio_imu_driver.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

namespace fs = std::filesystem;
using testing::age_files;
using testing::read_attr_file;
using testing::snapshot;
using testing::write_attr_file;

const std::string kRule = GEOPOSED_UDEV_RULE;
const std::string kRuleName = fs::path(kRule).filename().string();
const std::string kDevice = "/sys/devices/platform/fake/iio:device0";

std::string udevadm() {
  for (const char* p : {"/usr/bin/udevadm", "/bin/udevadm", "/usr/sbin/udevadm", "/sbin/udevadm"})
    if (::access(p, X_OK) == 0) return p;
  return {};
}

/// The groups geoposed.sysusers creates (`g NAME ...`) and those it puts user geoposed in.
struct Sysusers {
  std::vector<std::string> groups, memberships;
};
Sysusers sysusers() {
  Sysusers s;
  std::istringstream in(testing::read_file(GEOPOSED_SYSUSERS));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string kind, name, group;
    words >> kind >> name >> group;
    if (kind == "g") s.groups.push_back(name);
    if (kind == "m" && name == "geoposed") s.memberships.push_back(group);
  }
  return s;
}

/// A private mount namespace to run udev_rule_run.sh in: how to start it, or why not.
std::vector<std::string> namespace_prefix(std::string& why) {
  std::vector<std::string> prefix = {"/usr/bin/unshare", "--mount"};
  if (::geteuid() != 0) prefix.insert(prefix.begin() + 1, "--map-root-user");
  auto probe = prefix;
  probe.push_back("true");
  const auto r = testing::run(probe);
  if (r.exit_code != 0) why = "cannot make a private mount namespace (unshare): " + r.err;
  return prefix;
}

/// One fake IIO device below root/sys, its groups file, and udevadm test run on it.
class UdevRule : public ::testing::Test {
 protected:
  void SetUp() override {
    udevadm_ = udevadm();
    // scripts/setup installs udev: without udevadm the set-up is broken, not the machine.
    ASSERT_FALSE(udevadm_.empty()) << "udevadm not found: run scripts/setup (Debian package udev)";
    std::string why;
    prefix_ = namespace_prefix(why);
    if (!why.empty()) GTEST_SKIP() << why;
    // /etc/group as on a system with the package installed: sysusers' groups added.
    std::string groups = testing::read_file("/etc/group");
    int gid = 64100;
    for (const std::string& g : sysusers().groups) {
      std::smatch m;
      if (std::regex_search(groups, m, std::regex("(^|\\n)" + g + ":[^:]*:([0-9]+):"))) {
        gid_[g] = m[2];
        continue;
      }
      groups += g + ":x:" + std::to_string(gid) + ":\n";
      gid_[g] = std::to_string(gid++);
    }
    testing::write_file(dir_ / "group", groups);
  }

  fs::path sysfs() const { return dir_ / ("sys" + kDevice.substr(4)); }

  /// A device as the kernel registers it: every scan element off, kfifo length 2.
  void make_device(const std::string& name, const std::vector<testing::FakeIioChannel>& channels,
                   const std::map<std::string, std::string>& scales) {
    // udev writes an attribute as sysfs takes it, without truncating: the fake starts with
    // values no longer than those written (a real attribute is replaced whole).
    testing::make_fake_iio(sysfs(), {}, name, channels, scales, true, "10");
    write_attr_file(sysfs() / "buffer/length", "2");
    write_attr_file(sysfs() / "uevent", "MAJOR=250\nMINOR=0\nDEVNAME=iio:device0");
    write_attr_file(sysfs() / "dev", "250:0");
    fs::create_directories(dir_ / "sys/bus/iio/devices");
    fs::create_symlink("../../../../bus/iio", sysfs() / "subsystem");
  }

  /// udevadm test --action=add on the device with `rules` (files) loaded, nothing else.
  testing::RunResult run_udev(const std::vector<std::string>& rules) {
    auto argv = prefix_;
    for (const std::string& a : {std::string("/bin/sh"), std::string(GEOPOSED_UDEV_RUN_SCRIPT),
                                 udevadm_, (dir_ / "sys").string(), (dir_ / "group").string(),
                                 kDevice, std::string("add")})
      argv.push_back(a);
    for (const std::string& r : rules) argv.push_back(r);
    auto r = testing::run(argv);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return r;
  }

  std::string udevadm_;
  std::vector<std::string> prefix_;
  std::map<std::string, std::string> gid_;  // group name -> gid in the namespace's /etc/group
  testing::TempDir dir_;
};

/// Lines of udevadm's output about `rule_name` that are not its trace of what it did to
/// the device (parse errors, unknown groups, failed writes); fails the test when udevadm
/// did not read the file at all.
std::vector<std::string> complaints(const std::string& out, const std::string& rule_name) {
  EXPECT_NE(out.find("Reading rules file: /run/udev/rules.d/" + rule_name + "\n"), std::string::npos)
      << out;
  std::vector<std::string> found;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(rule_name) == std::string::npos) continue;
    if (line.rfind("Reading rules file: ", 0) == 0) continue;
    const bool trace = line.rfind("iio:device0: ", 0) == 0;
    if (!trace || std::regex_search(line, std::regex("Failed|ignoring|Unknown|Invalid|rror")))
      found.push_back(line);
  }
  return found;
}

/// The ATTR writes udev traced, in order: (attribute relative to the device, value).
std::vector<std::pair<std::string, std::string>> writes(const std::string& out) {
  std::vector<std::pair<std::string, std::string>> w;
  const std::regex attr("ATTR '" + kDevice + "/([^']+)' writing '([^']*)'");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), attr); it != std::sregex_iterator();
       ++it)
    w.emplace_back((*it)[1], (*it)[2]);
  return w;
}

TEST_F(UdevRule, PreparesAListedImuAsTheDriverExpectsItAndTheDriverUsesItAsItIs) {
  auto channels = testing::imu_channels();
  channels.push_back({"temp", 7, "le:s16/16>>0", false});
  make_device("bmi160", channels, testing::imu_scales());
  const auto r = run_udev({kRule});
  EXPECT_EQ(complaints(r.out, kRuleName), std::vector<std::string>{}) << r.out;

  // What the driver reads, on; what it does not, left off; the clock, rate and length.
  const fs::path se = sysfs() / "scan_elements";
  for (const char* el : {"accel_x", "accel_y", "accel_z", "anglvel_x", "anglvel_y", "anglvel_z",
                         "timestamp"})
    EXPECT_EQ(read_attr_file(se / (std::string("in_") + el + "_en")), "1") << el << "\n" << r.out;
  EXPECT_EQ(read_attr_file(se / "in_temp_en"), "0");
  EXPECT_EQ(read_attr_file(sysfs() / "current_timestamp_clock"), "monotonic");
  EXPECT_EQ(read_attr_file(sysfs() / "sampling_frequency"), "200");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/length"), "256");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
  // In the kernel's order: the buffer off first, on last, everything else between.
  const auto w = writes(r.out);
  ASSERT_GE(w.size(), 3u) << r.out;
  EXPECT_EQ(w.front(), std::make_pair(std::string("buffer/enable"), std::string("0")));
  EXPECT_EQ(w.back(), std::make_pair(std::string("buffer/enable"), std::string("1")));
  EXPECT_EQ(w.size(), 7u + 3u + 2u) << r.out;  // 7 elements, clock, rate, length, 2 enables
  // The device node: group iio (resolved from /etc/group when the rules were read), 0640.
  EXPECT_TRUE(std::regex_search(r.out, std::regex("GROUP " + gid_.at("iio") + "\\b"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("MODE 0640\\b"))) << r.out;
  if (r.out.find("\nnode ") != std::string::npos) {  // where mknod may (root)
    EXPECT_NE(r.out.find("\nnode iio 640"), std::string::npos) << r.out;
  }

  // The driver finds the buffer prepared: uses it, writes nothing.
  age_files(sysfs());
  const auto before = snapshot(sysfs());
  drivers::IioDriverConfig config;
  config.paths = {sysfs(), dir_ / "dev/iio:device0"};
  config.sampling_frequency_hz = 200;
  std::string error;
  const auto s = drivers::setup_iio_scan(config, true, error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(s->prepared);
  EXPECT_TRUE(s->has_imu);
  EXPECT_TRUE(s->has_timestamp);
  EXPECT_TRUE(s->timestamp_clock_monotonic);
  EXPECT_EQ(s->sampling_frequency_hz, 200);
  EXPECT_EQ(s->scan_bytes, 24u);
  EXPECT_EQ(snapshot(sysfs()), before);
}

// The check above would see a broken rule: a line udev cannot parse is reported.
TEST_F(UdevRule, AnErrorInTheRuleIsSeen) {
  make_device("bmi160", testing::imu_channels(), testing::imu_scales());
  const fs::path broken = dir_ / kRuleName;
  testing::write_file(broken, testing::read_file(kRule) + "ENV{GEOPOSED_IIO}==\"1\", GRUOP=\"iio\"\n");
  const auto r = run_udev({broken.string()});
  const auto found = complaints(r.out, kRuleName);
  ASSERT_EQ(found.size(), 1u) << r.out;
  EXPECT_NE(found[0].find("GRUOP"), std::string::npos) << found[0];
}

TEST_F(UdevRule, LeavesADeviceItDoesNotListAlone) {
  make_device("lis3mdl", testing::mag_channels(), {{"magn", "0.0015"}});
  const auto r = run_udev({kRule});
  EXPECT_EQ(complaints(r.out, kRuleName), std::vector<std::string>{}) << r.out;
  EXPECT_TRUE(writes(r.out).empty()) << r.out;
  EXPECT_EQ(r.out.find("GROUP "), std::string::npos) << r.out;
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "0");
}

// docs/service.md's local rule: a device added, with its rate and a trigger.
TEST_F(UdevRule, ALocalRuleAddsADeviceWithItsRateAndTrigger) {
  make_device("lis3mdl", testing::mag_channels(), {{"magn", "0.0015"}});
  write_attr_file(sysfs() / "trigger/current_trigger", "");
  const fs::path local = dir_ / "59-geoposed-iio-local.rules";
  testing::write_file(local,
                      "SUBSYSTEM==\"iio\", ATTR{name}==\"lis3mdl\", ENV{GEOPOSED_IIO}=\"1\", "
                      "ENV{GEOPOSED_IIO_SAMPLING_FREQUENCY}=\"80\", "
                      "ENV{GEOPOSED_IIO_TRIGGER}=\"lis3mdl-dev0\"\n");
  const auto r = run_udev({local.string(), kRule});
  EXPECT_EQ(complaints(r.out, kRuleName), std::vector<std::string>{}) << r.out;
  EXPECT_EQ(complaints(r.out, local.filename().string()), std::vector<std::string>{}) << r.out;
  for (const char* el : {"magn_x", "magn_y", "magn_z", "timestamp"})
    EXPECT_EQ(read_attr_file(sysfs() / "scan_elements" / (std::string("in_") + el + "_en")), "1")
        << el;
  EXPECT_EQ(read_attr_file(sysfs() / "trigger/current_trigger"), "lis3mdl-dev0");
  EXPECT_EQ(read_attr_file(sysfs() / "sampling_frequency"), "80");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
  drivers::IioDriverConfig config;
  config.paths = {sysfs(), dir_ / "dev/iio:device0"};
  std::string error;
  const auto s = drivers::setup_iio_scan(config, true, error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(s->prepared);
  EXPECT_TRUE(s->has_mag);
}

// A listed magnetometer keeps its rate (no default: the IMUs' 200 Hz may not exist for
// it); a local GEOPOSED_IIO="0" opts a listed device out.
TEST_F(UdevRule, AListedMagnetometerKeepsItsRateAndALocalRuleOptsADeviceOut) {
  make_device("ak8975", testing::mag_channels(), {{"magn", "0.0015"}});
  auto r = run_udev({kRule});
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1") << r.out;
  EXPECT_EQ(read_attr_file(sysfs() / "sampling_frequency"), "10");

  write_attr_file(sysfs() / "buffer/enable", "0");
  const fs::path local = dir_ / "59-geoposed-iio-local.rules";
  testing::write_file(local, "SUBSYSTEM==\"iio\", ATTR{name}==\"ak8975\", ENV{GEOPOSED_IIO}=\"0\"\n");
  r = run_udev({local.string(), kRule});
  EXPECT_TRUE(writes(r.out).empty()) << r.out;
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "0");
}

// The group the rule gives the device node is one geoposed.sysusers creates, puts the
// service user in, and the unit grants; the mode lets that group read and no one else.
TEST(UdevRuleFile, ItsGroupIsTheUnitsAndASysusersGroup) {
  const std::string rule = testing::read_file(kRule);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(rule, m, std::regex("\\nGROUP=\"([a-z_-]+)\", MODE=\"(0[0-7]{3})\"")))
      << rule;
  const std::string group = m[1], mode = m[2];
  EXPECT_EQ(mode, "0640");
  const std::string unit = testing::read_file(std::string(GEOPOSED_SYSTEMD_DIR) + "/geoposed.service");
  EXPECT_TRUE(std::regex_search(unit, std::regex("\\nSupplementaryGroups=[^\\n]*\\b" + group + "\\b")))
      << group;
  const Sysusers s = sysusers();
  EXPECT_NE(std::find(s.groups.begin(), s.groups.end(), group), s.groups.end()) << group;
  EXPECT_NE(std::find(s.memberships.begin(), s.memberships.end(), group), s.memberships.end())
      << group;
  // ... and the unit lets the service open IIO character devices at all.
  EXPECT_TRUE(std::regex_search(unit, std::regex("\\nDeviceAllow=char-iio r")));
}

}  // namespace
}  // namespace geoposed
