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
  const Pose T_W_C{Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1, 0.1).normalized())),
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

void BM_FivePointRansac150Correspondences20PercentOutliers(benchmark::State& state) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1), depth(4, 12);
  const Pose T_1_2{Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.2, 1, 0.1).normalized())),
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
