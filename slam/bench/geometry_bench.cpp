// Google Benchmark of slam/geometry's RANSAC (figures: docs/BENCHMARKS.md): P3P RANSAC on
// 150 points with 20 % outliers, 5-point RANSAC on 150 correspondences (20 % outliers),
// both with 0.5 px noise at 500 px focal length and the default RansacConfig.
#include <benchmark/benchmark.h>

#include <random>

#include "geoposed/slam/geometry.hpp"

namespace {

using geoposed::Pose;
using geoposed::slam::Bearings;

constexpr double kFocalPx = 500.0;

Eigen::Vector3d observe(const Eigen::Vector3d& p_C, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 0.5 / kFocalPx);
  return Eigen::Vector3d(p_C.x() / p_C.z() + n(rng), p_C.y() / p_C.z() + n(rng), 1.0).normalized();
}

Eigen::Vector3d random_bearing(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return Eigen::Vector3d(0.6 * u(rng), 0.4 * u(rng), 1.0).normalized();
}

void BM_P3pRansac150Points20PercentOutliers(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1), depth(3, 15);
  const Pose T_W_C{
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1, 0.1).normalized())),
      Eigen::Vector3d(150, -40, 1.6)};
  Bearings f_C;
  std::vector<Eigen::Vector3d> p_W;
  for (int i = 0; i < 150; ++i) {
    const double d = depth(rng);
    const Eigen::Vector3d p_C(0.6 * u(rng) * d, 0.4 * u(rng) * d, d);
    p_W.push_back(T_W_C * p_C);
    f_C.push_back(i % 5 == 0 ? random_bearing(rng) : observe(p_C, rng));
  }
  std::size_t inliers = 0;
  for (auto _ : state) {
    const auto r = geoposed::slam::absolute_pose_ransac(f_C, p_W);
    inliers = r.inliers.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["inliers"] = static_cast<double>(inliers);
}
BENCHMARK(BM_P3pRansac150Points20PercentOutliers)->Unit(benchmark::kMicrosecond);

// The non-linear refinement alone (OpenGV's Levenberg-Marquardt), 120 inliers, from the
// truth perturbed by 1 cm / 0.5 deg: what tracking pays after its RANSAC.
void BM_RefineAbsolutePose120Points(benchmark::State& state) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1), depth(3, 15);
  const Pose T_W_C{
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1, 0.1).normalized())),
      Eigen::Vector3d(150, -40, 1.6)};
  Bearings f_C;
  std::vector<Eigen::Vector3d> p_W;
  for (int i = 0; i < 120; ++i) {
    const double d = depth(rng);
    const Eigen::Vector3d p_C(0.6 * u(rng) * d, 0.4 * u(rng) * d, d);
    p_W.push_back(T_W_C * p_C);
    f_C.push_back(observe(p_C, rng));
  }
  const Pose start{
      T_W_C.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.0087, Eigen::Vector3d::UnitY())),
      T_W_C.p + Eigen::Vector3d(0.01, 0, 0)};
  for (auto _ : state)
    benchmark::DoNotOptimize(geoposed::slam::refine_absolute_pose(f_C, p_W, start));
}
BENCHMARK(BM_RefineAbsolutePose120Points)->Unit(benchmark::kMicrosecond);

// One checked two-view triangulation (OpenGV's linear method + the checks).
void BM_TriangulateTwoViews(benchmark::State& state) {
  const Pose a{Eigen::Quaterniond::Identity(), Eigen::Vector3d(10, 0, 0)};
  const Pose b{Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())),
               Eigen::Vector3d(10.5, 0, 0)};
  const Eigen::Vector3d p_W(10.3, 0.4, 8.0);
  const std::vector<geoposed::slam::View> views{{a, (a.inverse() * p_W).normalized()},
                                                {b, (b.inverse() * p_W).normalized()}};
  for (auto _ : state) benchmark::DoNotOptimize(geoposed::slam::triangulate_checked(views));
}
BENCHMARK(BM_TriangulateTwoViews)->Unit(benchmark::kMicrosecond);

void BM_FivePointRansac150Correspondences20PercentOutliers(benchmark::State& state) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1), depth(4, 12);
  const Pose T_1_2{
      Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.2, 1, 0.1).normalized())),
      Eigen::Vector3d(0.6, -0.1, 0.2)};
  const Pose T_2_1 = T_1_2.inverse();
  Bearings f1, f2;
  while (f1.size() < 150) {
    const double d = depth(rng);
    const Eigen::Vector3d p_1(0.6 * u(rng) * d, 0.4 * u(rng) * d, d);
    const Eigen::Vector3d p_2 = T_2_1 * p_1;
    if (p_2.z() < 1.0) continue;
    f1.push_back(observe(p_1, rng));
    f2.push_back(f1.size() % 5 == 0 ? random_bearing(rng) : observe(p_2, rng));
  }
  std::size_t inliers = 0;
  for (auto _ : state) {
    const auto r = geoposed::slam::relative_pose_ransac(f1, f2);
    inliers = r.inliers.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["inliers"] = static_cast<double>(inliers);
}
BENCHMARK(BM_FivePointRansac150Correspondences20PercentOutliers)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
