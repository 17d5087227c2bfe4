// Magnetometer and PPS: the field is the Earth's at the origin (declination, inclination,
// intensity) seen in the body frame, plus hard iron; PPS edges mark whole UTC seconds.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "geoposed/simulate/mag_model.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"
#include "test_scenarios.hpp"

namespace geoposed::simulate {
namespace {

TEST(MagModel, ReadsTheEarthFieldInTheBodyFrame) {
  MagConfig c;
  c.disturbances = false;
  c.noise_uT = 0.0;
  c.hard_iron_uT = Eigen::Vector3d(3, -4, 5);
  const Scene empty;
  MagModel mag(c, empty, 1);
  TrajectoryState s;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.3, 1).normalized()));
  const MagSample m = mag.measure(0, s);
  const Eigen::Vector3d m_W = s.q_WB * (m.m_B - c.hard_iron_uT);
  EXPECT_NEAR(m_W.norm(), 48.5, 1e-9);
  EXPECT_NEAR(std::atan2(-m_W.z(), m_W.head<2>().norm()) * 180 / std::numbers::pi, 64.0, 1e-9);
  // Magnetic north is east of true north by the declination.
  EXPECT_NEAR(std::atan2(m_W.x(), m_W.y()) * 180 / std::numbers::pi, 4.9, 1e-9);
}

TEST(MagModel, SomeFacadesDisturbTheFieldNearby) {
  const Scene scene = build_scene(testing::smoke().scene);
  MagConfig c;
  MagModel mag(c, scene, 1);
  int disturbed = 0;
  double near = 0;
  for (const Plane& p : scene.planes) {
    if (p.mag_disturbance_W.isZero()) continue;
    ++disturbed;
    const Eigen::Vector3d front = p.o_W + p.u_W * (0.5 * p.width_m) + Eigen::Vector3d(0, 0, 1.5);
    near = std::max(near, mag.disturbance_W(front + 0.5 * p.n_W).norm());
    EXPECT_LT(mag.disturbance_W(front + 60.0 * p.n_W).norm(), 0.5);
  }
  EXPECT_GT(disturbed, 3);
  EXPECT_GT(near, 3.0);  // uT, within half a metre of a disturbed facade
}

TEST(Pps, EdgesMarkWholeUtcSecondsOnTheHostClock) {
  SimulateOptions o;
  o.duration_s = 20;
  o.camera = false;
  o.seed = 12;
  Simulator sim(testing::smoke(), o);
  geoposed::testing::TempDir dir;
  const SimulationResult r = sim.write(dir.path());
  std::vector<TimestampNs> edges;
  std::istringstream in(geoposed::testing::read_file(dir / "pps0/data.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "#timestamp [ns]");
  while (std::getline(in, line)) edges.push_back(std::stoll(line));
  EXPECT_EQ(edges.size(), r.pps_edges);
  EXPECT_GE(edges.size(), 19u);
  // Each GNSS epoch on a whole second has its PPS edge 15 us (+- jitter) after it.
  int matched = 0;
  for (const GnssEpochTruth& e : r.gnss_epochs) {
    if (e.utc_ns % 1'000'000'000 != 0) continue;
    bool found = false;
    for (TimestampNs t : edges)
      if (std::abs(t - e.epoch_host_ns - 15'000) < 12'000) found = true;
    EXPECT_TRUE(found) << e.utc_ns;
    ++matched;
  }
  EXPECT_GE(matched, 19);
  // The host clock is offset from UTC: edges are not at whole host seconds.
  EXPECT_NE(edges[0] % 1'000'000'000, 15'000);
}

}  // namespace
}  // namespace geoposed::simulate
