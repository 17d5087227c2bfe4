#include "geoposed/slam/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>
#include <opengv/sac_problems/relative_pose/CentralRelativePoseSacProblem.hpp>
#include <opengv/sac_problems/relative_pose/RotationOnlySacProblem.hpp>
#include <opengv/sac_problems/relative_pose/TranslationOnlySacProblem.hpp>
#include <opengv/triangulation/methods.hpp>
#include <random>
#include <string>

namespace geoposed::slam {
namespace {

using opengv::bearingVectors_t;
using opengv::points_t;
using opengv::rotation_t;
using opengv::transformation_t;
using opengv::translation_t;
using RelativeProblem = opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;
using TranslationProblem = opengv::sac_problems::relative_pose::TranslationOnlySacProblem;
using RotationProblem = opengv::sac_problems::relative_pose::RotationOnlySacProblem;
using AbsoluteProblem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;

// Nister's 5-point solver has up to 10 solutions: one more correspondence picks one.
constexpr int kRelativeMinimal = 6;
constexpr int kRelativeSample = 8;      // OpenGV draws 5 + 3 to pick among the solutions
constexpr int kTranslationMinimal = 2;  // 2-point, known rotation
constexpr int kRotationMinimal = 3;     // Arun
constexpr int kAbsoluteMinimal = 4;     // P3P + 1 to pick among its solutions

// OpenGV's SampleConsensusProblem seeds its std::mt19937 either from the clock
// (randomSeed = true) or with the constant 12345, and draws through a std::function
// that holds a *copy* of the engine (std::bind). The members are public: construct with
// randomSeed = false (no clock), then seed the engine from all 64 bits of `seed` and
// rebind the generator so the copy it draws from is the seeded one.
template <typename Problem>
void seed_problem(Problem& problem, std::uint64_t seed) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed & 0xffffffffu),
                         static_cast<std::uint32_t>(seed >> 32)};
  problem.rng_alg_.seed(sequence);
  problem.rng_gen_ =
      std::make_shared<std::function<int()>>(std::bind(*problem.rng_dist_, problem.rng_alg_));
}

// OpenGV's relative-pose problem with the sample size capped at the correspondence
// count, so that 5 to 7 correspondences (fewer than its 5 + 3) still work: the
// disambiguation among the 5-point solutions then uses the sample's own points.
class CappedRelativeProblem : public RelativeProblem {
 public:
  CappedRelativeProblem(adapter_t& adapter, int sample_size)
      : RelativeProblem(adapter, RelativeProblem::NISTER, /*randomSeed=*/false),
        sample_size_(sample_size) {}
  int getSampleSize() const override { return sample_size_; }

 private:
  int sample_size_;
};

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Copies `in` into OpenGV's container, unit norm. Empty string when all are usable,
// else the message naming the first bad one.
std::string to_bearings(const Bearings& in, const char* name, bearingVectors_t& out) {
  out.clear();
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double n = in[i].norm();
    if (!finite(in[i]) || !(n > 1e-12)) {
      return std::string(name) + "[" + std::to_string(i) + "] is not a finite, non-zero bearing";
    }
    out.push_back(in[i] / n);
  }
  return {};
}

std::string check_sizes(std::size_t a, std::size_t b, const char* name_a, const char* name_b,
                        std::size_t minimum, const char* function) {
  if (a != b) {
    return std::string(function) + ": " + name_a + " and " + name_b + " differ in size (" +
           std::to_string(a) + " vs " + std::to_string(b) + ")";
  }
  if (a < minimum) {
    return std::string(function) + " needs at least " + std::to_string(minimum) +
           " correspondences, got " + std::to_string(a);
  }
  return {};
}

// OpenGV's inlier scores are 1 - cos(angle), summed over both views for two-view
// problems: the RMS of two angles <= threshold is a sum <= 2 (1 - cos threshold).
double absolute_score_threshold(double threshold_rad) { return 1.0 - std::cos(threshold_rad); }
double two_view_score_threshold(double threshold_rad) {
  return 2.0 * (1.0 - std::cos(threshold_rad));
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Pose pose_from(const rotation_t& R, const translation_t& t) {
  return Pose{Eigen::Quaterniond(R).normalized(), t};
}

bool finite_model(const transformation_t& T) { return T.allFinite(); }

double median(std::vector<double> values) {
  if (values.empty()) return 0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Parallax of correspondence i under rotation R_1_2: angle between f1 and R_1_2 f2.
double parallax(const bearingVectors_t& f1, const bearingVectors_t& f2, const rotation_t& R,
                int i) {
  return angle_between(f1[i], R * f2[i]);
}

// Checks that enough inliers see the translation and fills median_parallax_rad.
bool parallax_ok(const bearingVectors_t& f1, const bearingVectors_t& f2, const rotation_t& R,
                 double threshold_rad, int minimum, RelativePoseResult& result) {
  std::vector<double> angles;
  angles.reserve(result.inliers.size());
  int above = 0;
  for (int i : result.inliers) {
    angles.push_back(parallax(f1, f2, R, i));
    if (angles.back() > threshold_rad) ++above;
  }
  result.median_parallax_rad = median(angles);
  if (above < minimum) {
    result.error = "no parallax: only " + std::to_string(above) + " inliers move by more than " +
                   "the threshold (a pure rotation?); the translation is not observable";
    return false;
  }
  return true;
}

// True when the inlier bearings span enough directions: the `rank`-th largest eigenvalue
// of their scatter matrix (sum f f^T) per bearing exceeds threshold^2. rank 3: not all in
// one plane through the centre (one line in the image); rank 2: not all one direction.
bool bearings_spread(const bearingVectors_t& f, const std::vector<int>& indices, int rank,
                     double threshold_rad) {
  if (indices.empty()) return false;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i : indices) S += f[i] * f[i].transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S, Eigen::EigenvaluesOnly);
  const double value = eig.eigenvalues()(3 - rank);  // ascending
  return value / static_cast<double>(indices.size()) > threshold_rad * threshold_rad;
}

// Selects the inliers of `model` in `problem` (ascending, as OpenGV's indices are).
template <typename Problem>
std::vector<int> select_inliers(Problem& problem, const transformation_t& model, double threshold) {
  std::vector<int> inliers;
  problem.selectWithinDistance(model, threshold, inliers);
  std::sort(inliers.begin(), inliers.end());
  return inliers;
}

// Refines `model` on its inliers with `refine` (nullopt: the refinement failed) and
// re-selects the inliers, at most twice (again only when the set changed). A refinement
// that loses inliers is not taken. Both two-view solvers end their RANSAC with this.
template <typename Problem, typename Refine>
void refine_on_inliers(Problem& problem, double threshold, int minimal, const Refine& refine,
                       transformation_t& model, std::vector<int>& inliers) {
  for (int pass = 0; pass < 2 && static_cast<int>(inliers.size()) >= minimal; ++pass) {
    const std::optional<transformation_t> refined = refine(model, inliers);
    if (!refined) break;
    std::vector<int> refined_inliers = select_inliers(problem, *refined, threshold);
    if (refined_inliers.size() < inliers.size()) break;
    const bool changed = refined_inliers != inliers;
    model = *refined;
    inliers = std::move(refined_inliers);
    if (!changed) break;
  }
}

// The direction t (unit) that best satisfies the epipolar constraint
// t . (f1 x R f2) = 0 over `indices`, its sign chosen so that most points triangulate
// in front of both cameras. Returns false when it is not determined.
bool translation_least_squares(const bearingVectors_t& f1, const bearingVectors_t& f2,
                               const rotation_t& R, const std::vector<int>& indices,
                               translation_t& t) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int i : indices) {
    const Eigen::Vector3d n = f1[i].cross(R * f2[i]);
    M += n * n.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
  if (eig.info() != Eigen::Success) return false;
  // Smallest eigenvalue's vector; the next one must be clearly larger (else a line of
  // solutions: no parallax).
  const Eigen::Vector3d values = eig.eigenvalues();
  if (!(values(1) > 1e-9 * std::max(values(2), 1e-300))) return false;
  t = eig.eigenvectors().col(0).normalized();
  // Cheirality: p_1 = l1 f1 = t + l2 R f2 with l1, l2 > 0.
  int front = 0;
  int behind = 0;
  for (int i : indices) {
    const Eigen::Vector3d g = R * f2[i];
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = f1[i];
    A.col(1) = -g;
    const Eigen::Vector2d l = A.colPivHouseholderQr().solve(t);
    if (l(0) > 0 && l(1) > 0) ++front;
    if (l(0) < 0 && l(1) < 0) ++behind;
  }
  if (behind > front) t = -t;
  return t.allFinite();
}

}  // namespace

RelativePoseResult relative_pose_ransac(const Bearings& f1_in, const Bearings& f2_in,
                                        const RansacConfig& config) {
  RelativePoseResult result;
  result.error =
      check_sizes(f1_in.size(), f2_in.size(), "f1", "f2", kRelativeMinimal, "relative_pose_ransac");
  if (!result.error.empty()) return result;
  bearingVectors_t f1, f2;
  result.error = to_bearings(f1_in, "f1", f1);
  if (result.error.empty()) result.error = to_bearings(f2_in, "f2", f2);
  if (!result.error.empty()) return result;

  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2);
  const int n = static_cast<int>(f1.size());
  auto problem = std::make_shared<CappedRelativeProblem>(adapter, std::min(n, kRelativeSample));
  seed_problem(*problem, config.seed);
  opengv::sac::Ransac<RelativeProblem> ransac(
      config.max_iterations, two_view_score_threshold(config.threshold_rad), config.probability);
  ransac.sac_model_ = problem;
  if (!ransac.computeModel() || !finite_model(ransac.model_coefficients_)) {
    result.error = "RANSAC found no relative pose";
    return result;
  }
  const double threshold = two_view_score_threshold(config.threshold_rad);
  transformation_t model = ransac.model_coefficients_;
  std::vector<int> inliers = select_inliers(*problem, model, threshold);

  // Refine on the inliers (OpenGV's Levenberg-Marquardt) and re-select.
  refine_on_inliers(
      *problem, threshold, kRelativeMinimal,
      [&adapter](const transformation_t& m,
                 const std::vector<int>& in) -> std::optional<transformation_t> {
        adapter.setR12(m.block<3, 3>(0, 0));
        adapter.sett12(m.col(3));
        transformation_t refined = opengv::relative_pose::optimize_nonlinear(adapter, in);
        if (!finite_model(refined) || !(refined.col(3).norm() > 0)) return std::nullopt;
        refined.col(3).normalize();
        return refined;
      },
      model, inliers);

  result.inliers = inliers;
  if (static_cast<int>(inliers.size()) < kRelativeMinimal) {
    result.error = "only " + std::to_string(inliers.size()) + " inliers (need " +
                   std::to_string(kRelativeMinimal) + ")";
    return result;
  }
  const rotation_t R = model.block<3, 3>(0, 0);
  translation_t t = model.col(3);
  if (!(t.norm() > 0)) {
    result.error = "relative pose without translation";
    return result;
  }
  t.normalize();
  result.T_1_2 = pose_from(R, t);
  if (!bearings_spread(f1, inliers, 3, config.threshold_rad)) {
    result.error = "degenerate scene: the inlier bearings lie in one plane (one image line)";
    return result;
  }
  if (!parallax_ok(f1, f2, R, config.threshold_rad, kRelativeMinimal, result)) return result;
  result.ok = true;
  return result;
}

RelativePoseResult translation_ransac(const Bearings& f1_in, const Bearings& f2_in,
                                      const Eigen::Matrix3d& R_1_2, const RansacConfig& config) {
  RelativePoseResult result;
  result.error = check_sizes(f1_in.size(), f2_in.size(), "f1", "f2", kTranslationMinimal,
                             "translation_ransac");
  if (!result.error.empty()) return result;
  if (!R_1_2.allFinite() ||
      !((R_1_2.transpose() * R_1_2 - Eigen::Matrix3d::Identity()).norm() < 1e-6) ||
      !(R_1_2.determinant() > 0)) {
    result.error = "translation_ransac: R_1_2 is not a rotation matrix";
    return result;
  }
  bearingVectors_t f1, f2;
  result.error = to_bearings(f1_in, "f1", f1);
  if (result.error.empty()) result.error = to_bearings(f2_in, "f2", f2);
  if (!result.error.empty()) return result;

  // Re-orthonormalise the rotation so that the model is exactly a rotation.
  const Eigen::Quaterniond q_12 = Eigen::Quaterniond(R_1_2).normalized();
  const rotation_t R = q_12.toRotationMatrix();
  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2, R);
  std::vector<int> all(f1.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  auto problem = std::make_shared<TranslationProblem>(adapter, all, /*randomSeed=*/false);
  seed_problem(*problem, config.seed);
  const double threshold = two_view_score_threshold(config.threshold_rad);
  opengv::sac::Ransac<TranslationProblem> ransac(config.max_iterations, threshold,
                                                 config.probability);
  ransac.sac_model_ = problem;
  if (!ransac.computeModel() || !finite_model(ransac.model_coefficients_)) {
    result.error = "RANSAC found no translation";
    return result;
  }
  transformation_t model = ransac.model_coefficients_;
  std::vector<int> inliers = select_inliers(*problem, model, threshold);

  // Refine the translation alone on the inliers (linear least squares), re-select.
  refine_on_inliers(
      *problem, threshold, kTranslationMinimal,
      [&](const transformation_t& m,
          const std::vector<int>& in) -> std::optional<transformation_t> {
        translation_t t;
        if (!translation_least_squares(f1, f2, R, in, t)) return std::nullopt;
        transformation_t refined = m;
        refined.col(3) = t;
        return refined;
      },
      model, inliers);

  result.inliers = inliers;
  if (static_cast<int>(inliers.size()) < kTranslationMinimal) {
    result.error = "only " + std::to_string(inliers.size()) + " inliers (need " +
                   std::to_string(kTranslationMinimal) + ")";
    return result;
  }
  translation_t t = model.col(3);
  if (!(t.norm() > 0)) {
    result.error = "no translation";
    return result;
  }
  result.T_1_2 = Pose{q_12, t.normalized()};
  if (!bearings_spread(f1, inliers, 2, config.threshold_rad)) {
    result.error = "degenerate scene: all inlier bearings have one direction";
    return result;
  }
  if (!parallax_ok(f1, f2, R, config.threshold_rad, kTranslationMinimal, result)) return result;
  result.ok = true;
  return result;
}

namespace {

// True when the points span more than a line (a pose about a line is not determined).
bool spans_more_than_a_line(const points_t& p, const std::vector<int>& indices) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : indices) mean += p[i];
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i : indices) C += (p[i] - mean) * (p[i] - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d values = eig.eigenvalues();
  return values(2) > 0 && values(1) > 1e-10 * values(2);
}

// Levenberg-Marquardt on the chord between each bearing and the direction to its point,
// |u - f| = 2 sin(angle / 2) (3 residuals per point; unlike the tangent-plane error it
// does not vanish for a point behind the camera), with the analytic Jacobian of the
// perturbation R_W_C <- R_W_C Exp(dtheta), p_WC <- p_WC + dp. Replaces OpenGV's
// absolute_pose::optimize_nonlinear (numeric differences on 1 - cos(angle), whose square
// is the fourth power of the angle): same optimum on noise-free data, ~100x faster.
// Returns false (and leaves T_W_C) when no finite improvement is found.
bool refine_pose(const bearingVectors_t& f_C, const points_t& p_W, const std::vector<int>& indices,
                 Pose& T_W_C) {
  Eigen::Matrix3d R = T_W_C.q.normalized().toRotationMatrix();
  Eigen::Vector3d p = T_W_C.p;
  auto cost_of = [&](const Eigen::Matrix3d& R_, const Eigen::Vector3d& p_) {
    double cost = 0;
    for (int i : indices) {
      const Eigen::Vector3d p_C = R_.transpose() * (p_W[i] - p_);
      const double n = p_C.norm();
      if (!(n > 0)) return std::numeric_limits<double>::infinity();
      cost += (p_C / n - f_C[i]).squaredNorm();
    }
    return cost;
  };
  double cost = cost_of(R, p);
  if (!std::isfinite(cost)) return false;
  double lambda = 1e-4;
  bool improved = false;
  bool converged = false;
  for (int iteration = 0; iteration < 20 && !converged; ++iteration) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : indices) {
      const Eigen::Vector3d p_C = R.transpose() * (p_W[i] - p);
      const double n = p_C.norm();
      const Eigen::Vector3d u = p_C / n;
      const Eigen::Matrix3d du = (Eigen::Matrix3d::Identity() - u * u.transpose()) / n;
      Eigen::Matrix3d skew;
      skew << 0, -p_C.z(), p_C.y(), p_C.z(), 0, -p_C.x(), -p_C.y(), p_C.x(), 0;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() = du * skew;             // d p_C / d dtheta = [p_C]x
      J.rightCols<3>() = -du * R.transpose();  // d p_C / d dp = -R^T
      const Eigen::Vector3d r = u - f_C[i];
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    bool stepped = false;
    for (int attempt = 0; attempt < 8 && !stepped; ++attempt) {
      Eigen::Matrix<double, 6, 6> A = H;
      A.diagonal() += lambda * (H.diagonal().array() + 1e-12).matrix();
      const Eigen::Matrix<double, 6, 1> delta = A.ldlt().solve(-g);
      if (!delta.allFinite()) return improved;
      const Eigen::Vector3d dtheta = delta.head<3>();
      const double angle = dtheta.norm();
      const Eigen::Matrix3d dR = angle > 0
                                     ? Eigen::AngleAxisd(angle, dtheta / angle).toRotationMatrix()
                                     : Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d R_new = R * dR;
      const Eigen::Vector3d p_new = p + delta.tail<3>();
      const double cost_new = cost_of(R_new, p_new);
      if (std::isfinite(cost_new) && cost_new <= cost) {
        converged = cost - cost_new <= 1e-15 * cost + 1e-30 || delta.norm() < 1e-12;
        R = R_new;
        p = p_new;
        cost = cost_new;
        lambda = std::max(lambda * 0.1, 1e-9);
        stepped = true;
        improved = true;
      } else {
        lambda *= 10;
      }
    }
    if (!stepped) break;
  }
  if (!improved) return false;
  T_W_C = Pose{Eigen::Quaterniond(R).normalized(), p};
  return true;
}

std::string to_points(const std::vector<Eigen::Vector3d>& in, points_t& out) {
  out.clear();
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (!finite(in[i])) return "p_W[" + std::to_string(i) + "] is not finite";
    out.push_back(in[i]);
  }
  return {};
}

}  // namespace

AbsolutePoseResult absolute_pose_ransac(const Bearings& f_C_in,
                                        const std::vector<Eigen::Vector3d>& p_W_in,
                                        const RansacConfig& config) {
  AbsolutePoseResult result;
  result.error = check_sizes(f_C_in.size(), p_W_in.size(), "f_C", "p_W", kAbsoluteMinimal,
                             "absolute_pose_ransac");
  if (!result.error.empty()) return result;
  bearingVectors_t f_C;
  points_t p_W;
  result.error = to_bearings(f_C_in, "f_C", f_C);
  if (result.error.empty()) result.error = to_points(p_W_in, p_W);
  if (!result.error.empty()) return result;

  // OpenGV's absolute pose: R and t of the camera in the world, p_W = R f d + t: T_W_C.
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(f_C, p_W);
  auto problem =
      std::make_shared<AbsoluteProblem>(adapter, AbsoluteProblem::KNEIP, /*randomSeed=*/false);
  seed_problem(*problem, config.seed);
  const double threshold = absolute_score_threshold(config.threshold_rad);
  opengv::sac::Ransac<AbsoluteProblem> ransac(config.max_iterations, threshold, config.probability);
  ransac.sac_model_ = problem;
  if (!ransac.computeModel() || !finite_model(ransac.model_coefficients_)) {
    result.error = "RANSAC found no absolute pose";
    return result;
  }
  transformation_t model = ransac.model_coefficients_;
  std::vector<int> inliers = select_inliers(*problem, model, threshold);

  for (int pass = 0; pass < 2 && static_cast<int>(inliers.size()) >= kAbsoluteMinimal; ++pass) {
    Pose T = pose_from(model.block<3, 3>(0, 0), model.col(3));
    if (!refine_pose(f_C, p_W, inliers, T)) break;
    transformation_t refined;
    refined.block<3, 3>(0, 0) = T.q.toRotationMatrix();
    refined.col(3) = T.p;
    std::vector<int> refined_inliers = select_inliers(*problem, refined, threshold);
    if (refined_inliers.size() < inliers.size()) break;
    const bool changed = refined_inliers != inliers;
    model = refined;
    inliers = std::move(refined_inliers);
    if (!changed) break;
  }

  result.inliers = inliers;
  if (static_cast<int>(inliers.size()) < kAbsoluteMinimal) {
    result.error = "only " + std::to_string(inliers.size()) + " inliers (need " +
                   std::to_string(kAbsoluteMinimal) + ")";
    return result;
  }
  if (!spans_more_than_a_line(p_W, inliers)) {
    result.error = "the inlier points lie on one line: the pose is not determined";
    return result;
  }
  result.T_W_C = pose_from(model.block<3, 3>(0, 0), model.col(3));
  result.ok = true;
  return result;
}

Pose refine_absolute_pose(const Bearings& f_C_in, const std::vector<Eigen::Vector3d>& p_W_in,
                          const Pose& initial) {
  if (f_C_in.size() != p_W_in.size() || f_C_in.size() < 3 || !initial.p.allFinite() ||
      !initial.q.coeffs().allFinite() || !(initial.q.norm() > 0)) {
    return initial;
  }
  bearingVectors_t f_C;
  points_t p_W;
  if (!to_bearings(f_C_in, "f_C", f_C).empty() || !to_points(p_W_in, p_W).empty()) return initial;
  std::vector<int> all(f_C.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  Pose refined{initial.q.normalized(), initial.p};
  if (!refine_pose(f_C, p_W, all, refined)) return initial;
  return refined;
}

double bearing_error_rad(const Pose& T_W_C, const Eigen::Vector3d& f_C,
                         const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_C = T_W_C.inverse() * p_W;
  if (!p_C.allFinite() || !f_C.allFinite() || !(p_C.norm() > 0) || !(f_C.norm() > 0)) {
    return std::numeric_limits<double>::infinity();
  }
  return angle_between(f_C, p_C);
}

const char* to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kTooFewViews:
      return "too few views";
    case TriangulationStatus::kInvalidInput:
      return "invalid input";
    case TriangulationStatus::kLowParallax:
      return "low parallax";
    case TriangulationStatus::kBehindCamera:
      return "behind a camera";
    case TriangulationStatus::kLargeError:
      return "large bearing error";
    case TriangulationStatus::kTooFar:
      return "too far";
  }
  return "unknown";
}

namespace {

// Two views: OpenGV's linear triangulation in camera 1, carried into W.
Eigen::Vector4d triangulate_two(const View& a, const View& b) {
  const Pose T_1_2 = a.T_W_C.inverse() * b.T_W_C;
  const bearingVectors_t f1{a.f_C.normalized()};
  const bearingVectors_t f2{b.f_C.normalized()};
  const opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2, T_1_2.p,
                                                              T_1_2.q.toRotationMatrix());
  const Eigen::Vector3d p_1 = opengv::triangulation::triangulate(adapter, 0);
  Eigen::Vector4d h;
  h << a.T_W_C * p_1, 1.0;
  return h;
}

// N views: the DLT with the cross-product form [f]x (R_C_W (p - c)) = 0 (3 rows per
// view, fine for any bearing direction), in a frame at the first camera's centre for
// conditioning. Homogeneous result in W (w == 0: at infinity).
Eigen::Vector4d triangulate_many(const std::vector<View>& views) {
  const Eigen::Vector3d c0 = views.front().T_W_C.p;
  Eigen::MatrixXd A(3 * views.size(), 4);
  for (std::size_t k = 0; k < views.size(); ++k) {
    const Eigen::Matrix3d R_C_W = views[k].T_W_C.q.conjugate().toRotationMatrix();
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = R_C_W;
    P.col(3) = -R_C_W * (views[k].T_W_C.p - c0);
    const Eigen::Vector3d f = views[k].f_C.normalized();
    Eigen::Matrix3d fx;
    fx << 0, -f.z(), f.y(), f.z(), 0, -f.x(), -f.y(), f.x(), 0;
    A.block<3, 4>(3 * static_cast<Eigen::Index>(k), 0) = fx * P;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h(3)) < 1e-12 * h.head<3>().norm()) return Eigen::Vector4d::Zero();
  Eigen::Vector4d out;
  out << h.head<3>() / h(3) + c0, 1.0;
  return out;
}

}  // namespace

TriangulationResult triangulate_checked(const std::vector<View>& views,
                                        const TriangulationConfig& config) {
  TriangulationResult result;
  if (views.size() < 2) return result;  // kTooFewViews
  result.status = TriangulationStatus::kInvalidInput;
  for (const View& v : views) {
    if (!v.T_W_C.p.allFinite() || !v.T_W_C.q.coeffs().allFinite() ||
        !(std::abs(v.T_W_C.q.norm() - 1.0) < 1e-6) || !v.f_C.allFinite() ||
        !(v.f_C.norm() > 1e-12)) {
      return result;
    }
  }
  // Parallax: the largest angle between two rays in W.
  std::vector<Eigen::Vector3d> rays_W;
  rays_W.reserve(views.size());
  for (const View& v : views) rays_W.push_back(v.T_W_C.q * v.f_C.normalized());
  double max_parallax = 0;
  for (std::size_t i = 0; i < rays_W.size(); ++i) {
    for (std::size_t j = i + 1; j < rays_W.size(); ++j) {
      max_parallax = std::max(max_parallax, angle_between(rays_W[i], rays_W[j]));
    }
  }
  if (!(max_parallax >= config.min_parallax_rad)) {
    result.status = TriangulationStatus::kLowParallax;
    return result;
  }

  const Eigen::Vector4d h =
      views.size() == 2 ? triangulate_two(views[0], views[1]) : triangulate_many(views);
  if (h(3) != 1.0 || !h.allFinite()) {
    result.status = TriangulationStatus::kBehindCamera;  // at infinity
    return result;
  }
  const Eigen::Vector3d p_W = h.head<3>();
  for (const View& v : views) {
    const Eigen::Vector3d p_C = v.T_W_C.inverse() * p_W;
    if (!(p_C.dot(v.f_C) > 0)) {
      result.status = TriangulationStatus::kBehindCamera;
      return result;
    }
  }
  for (const View& v : views) {
    if (!(bearing_error_rad(v.T_W_C, v.f_C, p_W) <= config.max_error_rad)) {
      result.status = TriangulationStatus::kLargeError;
      return result;
    }
  }
  for (const View& v : views) {
    const Eigen::Vector3d p_C = v.T_W_C.inverse() * p_W;
    if (!(p_C.dot(v.f_C.normalized()) <= config.max_depth_m)) {
      result.status = TriangulationStatus::kTooFar;
      return result;
    }
  }
  result.status = TriangulationStatus::kOk;
  result.p_W = p_W;
  return result;
}

std::optional<Eigen::Vector3d> triangulate(const std::vector<View>& views,
                                           const TriangulationConfig& config) {
  const TriangulationResult result = triangulate_checked(views, config);
  if (result.status != TriangulationStatus::kOk) return std::nullopt;
  return result.p_W;
}

RotationResult rotation_ransac(const Bearings& f1_in, const Bearings& f2_in,
                               const RansacConfig& config) {
  RotationResult result;
  result.error =
      check_sizes(f1_in.size(), f2_in.size(), "f1", "f2", kRotationMinimal, "rotation_ransac");
  if (!result.error.empty()) return result;
  bearingVectors_t f1, f2;
  result.error = to_bearings(f1_in, "f1", f1);
  if (result.error.empty()) result.error = to_bearings(f2_in, "f2", f2);
  if (!result.error.empty()) return result;

  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2);
  auto problem = std::make_shared<RotationProblem>(adapter, /*randomSeed=*/false);
  seed_problem(*problem, config.seed);
  // One view's angle: the score is 1 - f1 . (R f2).
  const double threshold = absolute_score_threshold(config.threshold_rad);
  opengv::sac::Ransac<RotationProblem> ransac(config.max_iterations, threshold,
                                              config.probability);
  ransac.sac_model_ = problem;
  if (!ransac.computeModel() || !ransac.model_coefficients_.allFinite()) {
    result.error = "RANSAC found no rotation";
    return result;
  }
  rotation_t R = ransac.model_coefficients_;
  std::vector<int> inliers;
  problem->selectWithinDistance(R, threshold, inliers);
  std::sort(inliers.begin(), inliers.end());
  for (int pass = 0; pass < 2 && static_cast<int>(inliers.size()) >= kRotationMinimal; ++pass) {
    const rotation_t refined = opengv::relative_pose::rotationOnly(adapter, inliers);
    if (!refined.allFinite()) break;
    std::vector<int> refined_inliers;
    problem->selectWithinDistance(refined, threshold, refined_inliers);
    std::sort(refined_inliers.begin(), refined_inliers.end());
    if (refined_inliers.size() < inliers.size()) break;
    const bool changed = refined_inliers != inliers;
    R = refined;
    inliers = std::move(refined_inliers);
    if (!changed) break;
  }
  result.inliers = inliers;
  if (static_cast<int>(inliers.size()) < kRotationMinimal) {
    result.error = "only " + std::to_string(inliers.size()) + " inliers (need " +
                   std::to_string(kRotationMinimal) + ")";
    return result;
  }
  if (!bearings_spread(f1, inliers, 2, config.threshold_rad)) {
    result.error = "degenerate scene: the inlier bearings all have one direction";
    return result;
  }
  // Arun's fit is an orthogonal Procrustes solution: re-orthonormalise against drift.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d Rn = svd.matrixU() * svd.matrixV().transpose();
  if (Rn.determinant() < 0) {
    result.error = "rotation fit is a reflection";
    return result;
  }
  result.R_1_2 = Rn;
  result.ok = true;
  return result;
}

}  // namespace geoposed::slam
