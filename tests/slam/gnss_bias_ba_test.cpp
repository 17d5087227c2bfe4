// bundle_adjust() with GNSS biases (gnss_biased_anchor_error.hpp and its chain) on the
// synthetic scene of ba_scene.hpp, keyframes 1 s apart, fixes = antenna + a sampled
// Gauss-Markov bias + white noise: with a known start the chain estimates the wander
// instead of moving the map onto it; the first-bias prior fixes the direction in which
// the map and every bias move together; a window whose boundary bias is held and linked keeps the chain's
// information (its solution is the global one); bad bias input is named.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "ba_scene.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"

namespace geoposed::slam {
namespace {

using testing::make_scene;

const Eigen::Vector3d kLeverC(0.05, -0.25, 0.1);

struct GnssModel {
  double bias_sigma = 1.5;   // stationary, per axis [m]
  double tau_s = 40.0;
  double white_sigma = 0.1;  // per axis [m]
};

/// The true biases at the keyframes (1 s apart), drawn from the stationary process.
std::vector<Eigen::Vector3d> sample_biases(int n, const GnssModel& m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  const auto draw = [&] { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  std::vector<Eigen::Vector3d> b{m.bias_sigma * draw()};
  const double phi = std::exp(-1.0 / m.tau_s);
  for (int i = 1; i < n; ++i)
    b.push_back(phi * b.back() + m.bias_sigma * std::sqrt(1 - phi * phi) * draw());
  return b;
}

/// Anchors (the fix = antenna + bias + white noise); with `biased`, the bias states (at
/// 0), their Gauss-Markov links (model's tau) and the first bias's prior, the anchors'
/// covariance the white part; without, each fix independent with the total covariance.
void add_fixes(BaProblem& problem, const BaProblem& truth, const std::vector<Eigen::Vector3d>& b,
               const GnssModel& m, bool biased, std::uint64_t seed, bool first_prior = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  const double phi = std::exp(-1.0 / m.tau_s);
  const double s2 = m.bias_sigma * m.bias_sigma, w2 = m.white_sigma * m.white_sigma;
  for (std::size_t k = 0; k < truth.keyframes.size(); ++k) {
    const auto& kf = truth.keyframes[k];
    BaGnssAnchor a;
    a.keyframe_id = kf.id;
    a.p_C_antenna = kLeverC;
    a.p_W_antenna = kf.T_W_C * kLeverC + b[k] +
                    m.white_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    a.cov_W = Eigen::Matrix3d::Identity() * (biased ? w2 : s2 + w2);
    if (biased) {
      a.bias_id = kf.id;
      problem.gnss_biases.push_back(BaGnssBias{.id = kf.id, .b_W = Eigen::Vector3d::Zero(), .fixed = false});
      if (k == 0 && first_prior) {
        problem.gnss_bias_priors.push_back(BaGnssBiasPrior{
            .bias_id = kf.id, .b_prior_W = Eigen::Vector3d::Zero(),
            .covariance = Eigen::Matrix3d::Identity() * s2});
      } else if (k > 0) {
        problem.gnss_bias_links.push_back(BaGnssBiasLink{
            .bias_a = truth.keyframes[k - 1].id, .bias_b = kf.id, .phi = phi,
            .covariance = Eigen::Matrix3d::Identity() * (1 - phi * phi) * s2});
      }
    }
    problem.gnss_anchors.push_back(a);
  }
}

/// A chain of keyframes held by relative poses (exact) and biased fixes, no points.
BaProblem chain_problem(const BaProblem& truth, const std::vector<Eigen::Vector3d>& b,
                        const GnssModel& m, bool biased = true, std::uint64_t seed = 4) {
  BaProblem p = truth;
  for (std::size_t k = 0; k + 1 < truth.keyframes.size(); ++k) {
    BaRelativePose r;
    r.keyframe_a = truth.keyframes[k].id;
    r.keyframe_b = truth.keyframes[k + 1].id;
    r.T_Ca_Cb = truth.keyframes[k].T_W_C.inverse() * truth.keyframes[k + 1].T_W_C;
    r.covariance.setZero();
    r.covariance.diagonal() << Eigen::Vector3d::Constant(0.05 * 0.05), Eigen::Vector3d::Constant(0.0017 * 0.0017);
    p.relative_poses.push_back(r);
  }
  add_fixes(p, truth, b, m, biased, seed);
  return p;
}

BaOptions solve_fully() {
  BaOptions o;
  o.max_iterations = 100;
  o.gnss_cauchy = 0;  // no multipath here: plain least squares
  return o;
}

double rms_position_error(const BaProblem& estimate, const BaProblem& truth) {
  double sum = 0;
  for (std::size_t k = 0; k < truth.keyframes.size(); ++k)
    sum += (estimate.keyframes[k].T_W_C.p - truth.keyframes[k].T_W_C.p).squaredNorm();
  return std::sqrt(sum / static_cast<double>(truth.keyframes.size()));
}

TEST(GnssBiasBundleAdjust, WithAKnownStartTheChainEstimatesTheWanderInsteadOfMovingTheMap) {
  // Keyframes held together by relative poses (5 cm, 0.1 deg per step), the first one's
  // position known (a 0.1 m prior, as the first keyframe has the filter's pose), fixes
  // wandering (1.5 m, tau 40 s, 10 cm white). As independent anchors the fixes drag the
  // map onto their mean error; with the bias chain they estimate the bias instead.
  const GnssModel m;
  const BaProblem truth = make_scene(20, 0);
  double err_iid = 0, err_biased = 0, bias_err = 0, bias_rms = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const auto b = sample_biases(20, m, 100 + seed);
    BaProblem iid = chain_problem(truth, b, m, false, seed);
    BaProblem biased = chain_problem(truth, b, m, true, seed);
    for (BaProblem* p : {&iid, &biased}) {
      Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
      cov.diagonal() << Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Constant(1e-4);
      p->pose_priors.push_back(
          BaPosePrior{.keyframe_id = truth.keyframes[0].id, .T_W_C = truth.keyframes[0].T_W_C, .covariance = cov});
      bundle_adjust(*p, solve_fully());
    }
    err_iid += rms_position_error(iid, truth);
    err_biased += rms_position_error(biased, truth);
    for (std::size_t k = 0; k < b.size(); ++k) {
      bias_err += (biased.gnss_biases[k].b_W - b[k]).squaredNorm();
      bias_rms += b[k].squaredNorm();
    }
  }
  bias_err = std::sqrt(bias_err / 120), bias_rms = std::sqrt(bias_rms / 120);
  std::printf("keyframe RMS error: independent fixes %.3f m, bias chain %.3f m; bias RMS %.3f m, "
              "its estimate's error %.3f m\n", err_iid / 6, err_biased / 6, bias_rms, bias_err);
  EXPECT_LT(err_biased, 0.3 * err_iid);
  EXPECT_LT(bias_err, 0.3 * bias_rms);
}

TEST(GnssBiasBundleAdjust, TheFirstBiasPriorFixesTheGaugeOfMapAndBiases) {
  // The fixes see only antenna + bias: moving the map by t and every bias by -t leaves
  // every anchor residual as it was. With phi = 1 (a random walk) nothing else sees
  // that direction without the prior: a start shifted along it stays shifted; with the
  // prior, both starts reach the same solution.
  GnssModel m;
  m.tau_s = 1e12;  // phi == 1 to double precision
  const BaProblem truth = make_scene(10, 300);
  const auto b = sample_biases(10, m, 42);
  const Eigen::Vector3d t(2.0, -1.0, 0.5);
  const auto shifted = [&](BaProblem p) {
    for (auto& kf : p.keyframes) kf.T_W_C.p += t;
    for (auto& pt : p.points) pt.p_W += t;
    for (auto& bias : p.gnss_biases) bias.b_W -= t;
    return p;
  };
  for (const bool prior : {false, true}) {
    BaProblem a = truth;
    add_fixes(a, truth, b, m, true, 9, prior);
    for (std::size_t k = 0; k < a.gnss_biases.size(); ++k) a.gnss_biases[k].b_W = b[k];
    BaProblem c = shifted(a);
    bundle_adjust(a, solve_fully());
    bundle_adjust(c, solve_fully());
    const double gap = (a.keyframes[0].T_W_C.p - c.keyframes[0].T_W_C.p).norm();
    if (prior) {
      EXPECT_LT(gap, 0.01) << "with the prior";
    } else {
      EXPECT_GT(gap, 0.9 * t.norm()) << "without the prior";
    }
  }
}

TEST(GnssBiasBundleAdjust, AWindowWithTheHeldBoundaryBiasKeepsTheChainsInformation) {
  const GnssModel m;
  const BaProblem truth = make_scene(20, 0);
  const auto b = sample_biases(20, m, 77);
  BaProblem global = chain_problem(truth, b, m);
  bundle_adjust(global, solve_fully());

  // The last 8 keyframes: the one before held at its global value with its bias, the
  // relative pose and the Gauss-Markov link to the window kept; older residuals gone.
  const std::size_t first = 12;
  const auto window = [&](bool boundary_link) {
    BaProblem w;
    for (std::size_t k = first - 1; k < 20; ++k) {
      BaKeyframe kf = global.keyframes[k];
      kf.fixed = k < first;
      if (!kf.fixed) kf.T_W_C.p += Eigen::Vector3d(0.3, -0.2, 0.1);  // a start off the solution
      w.keyframes.push_back(kf);
    }
    const std::uint64_t boundary = global.keyframes[first - 1].id;
    for (const auto& r : global.relative_poses)
      if (r.keyframe_b > boundary || (boundary_link && r.keyframe_b == boundary + 1)) w.relative_poses.push_back(r);
    for (const auto& a : global.gnss_anchors)
      if (a.keyframe_id > boundary) w.gnss_anchors.push_back(a);
    for (const auto& bias : global.gnss_biases) {
      if (bias.id < boundary || (bias.id == boundary && !boundary_link)) continue;
      BaGnssBias x = bias;
      x.fixed = bias.id == boundary;
      if (!x.fixed) x.b_W.setZero();
      w.gnss_biases.push_back(x);
    }
    for (const auto& l : global.gnss_bias_links)
      if (l.bias_b > boundary + 1 || (boundary_link && l.bias_b == boundary + 1)) w.gnss_bias_links.push_back(l);
    if (!boundary_link) {  // the chain restarts: the window's first bias gets the prior
      w.gnss_bias_priors.push_back(BaGnssBiasPrior{
          .bias_id = boundary + 1, .b_prior_W = Eigen::Vector3d::Zero(),
          .covariance = Eigen::Matrix3d::Identity() * m.bias_sigma * m.bias_sigma});
    }
    bundle_adjust(w, solve_fully());
    double max_gap = 0;
    for (const auto& bias : w.gnss_biases) {
      const auto it = std::find_if(global.gnss_biases.begin(), global.gnss_biases.end(),
                                   [&](const BaGnssBias& g) { return g.id == bias.id; });
      max_gap = std::max(max_gap, (bias.b_W - it->b_W).norm());
    }
    return max_gap;
  };
  const double kept = window(true), lost = window(false);
  std::printf("window biases vs the global solution: boundary held and linked %.2e m, chain restarted %.3f m\n",
              kept, lost);
  EXPECT_LT(kept, 1e-4);         // the global solution, window by window
  EXPECT_GT(lost, 100 * kept);   // the chain's history lost
}

TEST(GnssBiasBundleAdjust, RejectsBadBiasInputNamingTheItem) {
  const GnssModel m;
  const BaProblem truth = make_scene(3, 20);
  BaProblem good = truth;
  add_fixes(good, truth, sample_biases(3, m, 1), m, true, 2);
  const auto expect_rejected = [](BaProblem p, const std::string& what) {
    try {
      bundle_adjust(p);
      ADD_FAILURE() << "accepted; expected " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  BaProblem p = good;
  p.gnss_anchors[1].bias_id = 5;
  expect_rejected(p, "gnss_anchors[1]: unknown bias 5");
  p = good;
  p.gnss_biases[2].id = p.gnss_biases[0].id;
  expect_rejected(p, "gnss_biases[2]: bias id");
  p = good;
  p.gnss_biases[0].b_W.x() = std::nan("");
  expect_rejected(p, "gnss_biases[0]: b_W");
  p = good;
  p.gnss_bias_links[0].phi = 1.5;
  expect_rejected(p, "gnss_bias_links[0]: phi");
  p = good;
  p.gnss_bias_links[1].bias_b = p.gnss_bias_links[1].bias_a;
  expect_rejected(p, "gnss_bias_links[1]: bias_a == bias_b");
  p = good;
  p.gnss_bias_links[0].covariance(1, 1) = 0;
  expect_rejected(p, "gnss_bias_links[0]: covariance");
  p = good;
  p.gnss_bias_priors[0].bias_id = 999;
  expect_rejected(p, "gnss_bias_priors[0]: unknown bias 999");
  p = good;
  EXPECT_NO_THROW(bundle_adjust(p));
}

}  // namespace
}  // namespace geoposed::slam
