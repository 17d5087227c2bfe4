// Issue 11, the service side: the magnetometer calibration kept across restarts in the
// state directory (CalibrationStore: versioned JSON, atomic writes, refusals that name the
// file and the field) and its life in the service (CalibrationKeeper: loaded at start as
// the estimator's prior, saved when learned, described in the status).

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "geoposed/app/calibration_keeper.hpp"
#include "geoposed/app/calibration_store.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/pipeline/replay.hpp"
#include "geoposed/pipeline/status.hpp"
#include "geoposed/simulate/scenario.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"

namespace geoposed::app {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr const char* kDevice = "mag0 iio:device1";

fusion::MagCalibration a_calibration() {
  fusion::MagCalibration c;
  c.hard_iron_uT = Eigen::Vector3d(31.25, -17.1, 44.000000000000007);
  c.hard_iron_cov << 0.21, 0.013, -0.002,  //
      0.013, 0.18, 0.004,                  //
      -0.002, 0.004, 290.3;
  c.field_norm_uT = 48.7;
  c.field_inclination_rad = 1.117;
  c.residual_rms_uT = 1.3;
  c.samples = 412;
  c.observable_axes = 2;
  c.field_determined = false;
  c.converged = true;
  return c;
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

void expect_equal(const fusion::MagCalibration& a, const fusion::MagCalibration& b) {
  EXPECT_EQ(a.hard_iron_uT, b.hard_iron_uT);
  EXPECT_EQ(a.hard_iron_cov, b.hard_iron_cov);
  EXPECT_EQ(a.field_norm_uT, b.field_norm_uT);
  EXPECT_EQ(a.field_inclination_rad, b.field_inclination_rad);
  EXPECT_EQ(a.residual_rms_uT, b.residual_rms_uT);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.observable_axes, b.observable_axes);
  EXPECT_EQ(a.field_determined, b.field_determined);
  EXPECT_EQ(a.converged, b.converged);
}

TEST(CalibrationStore, SavesAtomicallyAndReadsBackExactly) {
  testing::TempDir dir;
  const CalibrationStore store(dir / "state" / "geoposed");  // created on save
  EXPECT_FALSE(store.load(kDevice));                         // no file yet: nothing, no error
  const StoredMagCalibration saved{a_calibration(), kDevice, 1766052245123456789};
  store.save(saved);
  EXPECT_EQ(store.file(), dir / "state" / "geoposed" / "mag-calibration.json");
  EXPECT_FALSE(fs::exists(store.file().string() + ".tmp"));  // renamed, not left behind
  const auto loaded = store.load(kDevice);
  ASSERT_TRUE(loaded);
  expect_equal(loaded->calibration, saved.calibration);
  EXPECT_EQ(loaded->device, kDevice);
  EXPECT_EQ(loaded->saved_unix_ns, saved.saved_unix_ns);

  // A second save replaces the first as a whole.
  StoredMagCalibration next = saved;
  next.calibration.hard_iron_uT.x() = 12.5;
  store.save(next);
  EXPECT_EQ(store.load(kDevice)->calibration.hard_iron_uT.x(), 12.5);
  const auto j = nlohmann::json::parse(std::ifstream(store.file()));
  EXPECT_EQ(j["format"], "geoposed.mag_calibration");
  EXPECT_EQ(j["version"], 1);
}

// Each bad file is refused with an InputError naming the file and what is wrong.
TEST(CalibrationStore, RefusesCorruptAndForeignFilesNamingTheFileAndTheField) {
  testing::TempDir dir;
  const CalibrationStore store(dir.path());
  const std::string good = to_json({a_calibration(), kDevice, 1});
  auto edited = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = nlohmann::json::parse(good);
    edit(j);
    return j.dump();
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "not JSON"},
      {good.substr(0, good.size() / 2), "not JSON"},  // a write cut short
      {std::string("\x00\xff\xfe garbage", 11), "not JSON"},
      {"[1, 2, 3]", "not a JSON object"},
      {edited([](auto& j) { j["format"] = "something.else"; }), "format"},
      {edited([](auto& j) { j["version"] = 2; }), "version: 2"},
      {edited([](auto& j) { j.erase("hard_iron_uT"); }), "hard_iron_uT: missing"},
      {edited([](auto& j) {
         j["hard_iron_uT"] = {1, 2};
       }),
       "hard_iron_uT"},
      {edited([](auto& j) { j["hard_iron_uT"][1] = "x"; }), "hard_iron_uT[1]"},
      {edited([](auto& j) { j["hard_iron_cov_uT2"][1] = 5.0; }), "not symmetric"},
      {edited([](auto& j) { j["hard_iron_cov_uT2"][0] = -1.0; }), "not positive definite"},
      {edited([](auto& j) { j["field_norm_uT"] = 0; }), "field_norm_uT"},
      {edited([](auto& j) { j["observable_axes"] = 7; }), "observable_axes"},
      {edited([](auto& j) { j["converged"] = false; }), "converged"},
      {edited([](auto& j) { j["device"] = "mag0 iio:device7"; }),
       "device: saved for 'mag0 iio:device7'"},
  };
  for (const auto& [text, expected] : cases) {
    write(store.file(), text);
    try {
      store.load(kDevice);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), store.file());
      EXPECT_NE(std::string(e.what()).find(store.file().string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << e.what() << " (expected " << expected << ")";
    }
  }
}

TEST(CalibrationStore, StateDirectoryFromSystemdFirstThenTheConfiguration) {
  EXPECT_EQ(state_directory("/var/lib/geoposed", "/srv/x"), fs::path("/var/lib/geoposed"));
  EXPECT_EQ(state_directory("/var/lib/a:/var/lib/b", ""), fs::path("/var/lib/a"));
  EXPECT_EQ(state_directory(nullptr, "/srv/x"), fs::path("/srv/x"));
  EXPECT_EQ(state_directory("", "/srv/x"), fs::path("/srv/x"));
  EXPECT_FALSE(state_directory(nullptr, ""));
  EXPECT_EQ(mag_device_id("mag0", "iio:device1", "", ""), "mag0 iio:device1");
  EXPECT_EQ(mag_device_id("imu0", "", "bmi160", ""), "imu0 name=bmi160");
}

TEST(CalibrationKeeper, ACorruptFileIsIgnoredWithItsErrorAndReplacedByTheNextSave) {
  testing::TempDir dir;
  write(dir / "mag-calibration.json", "{\"format\": \"geoposed.mag_calibration\", \"vers");
  CalibrationKeeper keeper({dir.path(), kDevice, 60.0});
  EXPECT_FALSE(keeper.loaded());
  EXPECT_NE(keeper.load_error().find((dir / "mag-calibration.json").string()), std::string::npos)
      << keeper.load_error();
  fusion::EstimatorConfig ec;
  ec.mag.calibrate = true;
  keeper.seed(ec);
  EXPECT_FALSE(ec.mag.stored_calibration);  // not a prior
  const service::MagCalibrationReport r = keeper.report(a_calibration());
  EXPECT_EQ(r.source, "learned");
  EXPECT_NE(r.load_error.find("not JSON"), std::string::npos) << r.load_error;
  EXPECT_TRUE(keeper.flush(a_calibration(), 5));
  EXPECT_TRUE(CalibrationStore(dir.path()).load(kDevice));
}

// When it saves: converged, learned on this run's samples, changed, at most once a period;
// flush() at stop whatever the period. Nothing to save without a state directory.
TEST(CalibrationKeeper, SavesWhatWasLearnedAtMostOncePerPeriodAndAtStop) {
  testing::TempDir dir;
  CalibrationKeeper keeper({dir.path(), kDevice, 60.0});
  const CalibrationKeeper::Clock::time_point t0{};
  const CalibrationStore store(dir.path());
  fusion::MagCalibration c = a_calibration();

  EXPECT_FALSE(keeper.observe(std::nullopt, t0, 1));  // no estimator yet
  c.converged = false;
  EXPECT_FALSE(keeper.observe(c, t0, 1));  // still learning
  EXPECT_FALSE(fs::exists(store.file()));
  c.converged = true;
  EXPECT_TRUE(keeper.observe(c, t0 + 1s, 2));
  EXPECT_EQ(store.load(kDevice)->saved_unix_ns, 2);
  c.samples += 10;
  c.hard_iron_uT.x() += 0.5;
  EXPECT_FALSE(keeper.observe(c, t0 + 30s, 3));  // within the period
  EXPECT_TRUE(keeper.observe(c, t0 + 61s, 4));
  EXPECT_EQ(store.load(kDevice)->calibration.hard_iron_uT.x(), c.hard_iron_uT.x());
  EXPECT_FALSE(keeper.observe(c, t0 + 200s, 5));  // unchanged: not written again
  c.samples += 1;
  EXPECT_TRUE(keeper.flush(c, 6));  // at stop, within the period
  EXPECT_EQ(store.load(kDevice)->calibration.samples, c.samples);
  EXPECT_EQ(keeper.report(c).saved_unix_ns, 6);

  CalibrationKeeper nowhere({std::nullopt, kDevice, 60.0});
  EXPECT_FALSE(nowhere.flush(c, 7));
  EXPECT_EQ(nowhere.report(c).file, "");
}

// A restart: the first run learns the hard iron of a raw magnetometer (issue 11's
// raw-iio device, held-out seed 23; on seed 21 a yaw reset at 80 s restarts the fit, so
// at the end there is no converged calibration to keep) and the service saves it at
// stop; the next start
// loads it, the status says "stored" and names the file, and the estimator of the second
// run, seeded with it, uses the heading from its first samples instead of waiting for
// its own fit to converge.
TEST(CalibrationKeeper, ARestartUsesTheStoredCalibrationAsTheEstimatorsPrior) {
  testing::TempDir dir;
  simulate::SimulateOptions so;
  so.seed = 23;
  so.duration_s = 90.0;
  so.camera = false;
  so.profile = "raw-iio";
  simulate::Simulator(simulate::find_scenario("square-walk"), so).write(dir / "s");
  const auto replay = [&](const CalibrationKeeper& keeper, pipeline::StatusBoard& board) {
    pipeline::ReplayOptions o;
    o.session = dir / "s";
    o.slam = false;
    o.status = &board;
    o.tune = [&keeper](fusion::EstimatorConfig& ec) {
      ec.mag.calibrate = true;
      keeper.seed(ec);
    };
    return nlohmann::json::parse(pipeline::run_replay(o).summary_json);
  };
  const fs::path state = dir / "state";

  pipeline::StatusBoard first_board;
  nlohmann::json first;
  std::optional<fusion::MagCalibration> learned;
  {
    CalibrationKeeper keeper({state, kDevice, 60.0});
    ASSERT_FALSE(keeper.loaded());
    first = replay(keeper, first_board);
    learned = first_board.snapshot().mag_calibration;
    ASSERT_TRUE(learned);
    ASSERT_TRUE(learned->converged) << first["mag_calibration"].dump();
    EXPECT_EQ(keeper.report(*learned).source, "learned");
    EXPECT_TRUE(keeper.flush(learned, 1766052245000000000));  // the service stops
  }

  CalibrationKeeper keeper({state, kDevice, 60.0});  // the service starts again
  ASSERT_TRUE(keeper.loaded()) << keeper.load_error();
  expect_equal(keeper.loaded()->calibration, *learned);
  fusion::EstimatorConfig probe;
  probe.mag.calibrate = true;
  keeper.seed(probe);
  ASSERT_TRUE(probe.mag.stored_calibration);
  // Before the estimator has a sample of its own, the status shows the stored one.
  fusion::MagCalibrator seeded;
  seeded.set_prior(*probe.mag.stored_calibration);
  const service::MagCalibrationReport at_start = keeper.report(seeded.calibration());
  EXPECT_EQ(at_start.source, "stored");
  EXPECT_EQ(at_start.file, (state / "mag-calibration.json").string());
  EXPECT_EQ(at_start.loaded_saved_unix_ns, 1766052245000000000);
  EXPECT_TRUE(at_start.converged);

  pipeline::StatusBoard second_board;
  const nlohmann::json second = replay(keeper, second_board);
  const auto& c1 = first["filter_counters"];
  const auto& c2 = second["filter_counters"];
  // The figures, in the XML report (--gtest_output=xml): samples that waited for a fit,
  // headings used.
  RecordProperty("first_mag_uncalibrated", c1["mag_uncalibrated"].get<int>());
  RecordProperty("second_mag_uncalibrated", c2["mag_uncalibrated"].get<int>());
  RecordProperty("first_mag_heading_accepted", c1["mag_heading"]["accepted"].get<int>());
  RecordProperty("second_mag_heading_accepted", c2["mag_heading"]["accepted"].get<int>());
  // The first run waited for its fit; the second did not have to.
  EXPECT_GT(c1["mag_uncalibrated"].get<int>(), 0);
  EXPECT_LT(c2["mag_uncalibrated"].get<int>(), c1["mag_uncalibrated"].get<int>() / 4)
      << c1.dump() << "\n"
      << c2.dump();
  EXPECT_GT(c2["mag_heading"]["accepted"].get<int>(), c1["mag_heading"]["accepted"].get<int>());
  ASSERT_TRUE(second_board.snapshot().mag_calibration);
  EXPECT_TRUE(second_board.snapshot().mag_calibration->converged);
}

}  // namespace
}  // namespace geoposed::app
