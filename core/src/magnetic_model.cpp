#include "geoposed/core/magnetic_model.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/SphericalHarmonic.hpp>

#include "geoposed/core/error.hpp"

namespace geoposed {

extern const char* const kWmm2025Cof;  // wmm2025_cof.cpp, generated from core/data/WMM2025.COF

/// Coefficients in GeographicLib's layout (column-major over m, S without its m = 0 terms)
/// and the two sums over them. The harmonics refer to the vectors: the struct is never
/// copied or moved once built (held by a shared_ptr).
struct MagneticFieldModel::Coefficients {
  std::string name;
  double epoch = 0.0, valid_from = 0.0, valid_until = 0.0;
  int degree = 0;
  std::vector<double> C, S, C_dot, S_dot;
  std::unique_ptr<GeographicLib::SphericalHarmonic> main, rate;
};

namespace {

constexpr double kReferenceRadiusM = 6371200.0;  // the WMM's geomagnetic reference radius
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::vector<std::string_view> lines_of(std::string_view text) {
  std::vector<std::string_view> v;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    v.push_back(text.substr(0, nl));
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return v;
}

bool blank(std::string_view s) { return s.find_first_not_of(" \t\r") == std::string_view::npos; }

}  // namespace

MagneticFieldModel MagneticFieldModel::from_cof(std::string_view text, const std::string& source,
                                                double valid_years) {
  auto c = std::make_shared<Coefficients>();
  const std::vector<std::string_view> lines = lines_of(text);
  std::size_t i = 0;
  while (i < lines.size() && blank(lines[i])) ++i;
  if (i == lines.size()) throw InputError(source, "empty: no WMM.COF header");
  {
    std::istringstream head{std::string(lines[i])};
    std::string date;
    if (!(head >> c->epoch >> c->name >> date) || !(c->epoch > 1900 && c->epoch < 2200))
      throw InputError(source, i + 1,
                       "expected a WMM.COF header 'EPOCH NAME RELEASE-DATE' such as "
                       "'2025.0 WMM-2025 11/13/2024'");
  }
  const std::size_t header_line = i + 1;
  struct Row {
    int n, m;
    double g, h, g_dot, h_dot;
  };
  std::vector<Row> rows;
  std::set<std::pair<int, int>> seen;
  bool closed = false;
  for (++i; i < lines.size(); ++i) {
    const std::string_view l = lines[i];
    if (blank(l)) continue;
    const std::size_t first = l.find_first_not_of(" \t");
    if (l.substr(first, 6) == "999999") {
      closed = true;
      break;
    }
    std::istringstream in{std::string(l)};
    Row r{};
    std::string extra;
    if (!(in >> r.n >> r.m >> r.g >> r.h >> r.g_dot >> r.h_dot) || (in >> extra))
      throw InputError(source, i + 1, "expected 'n m g h g_dot h_dot' (6 numbers)");
    if (r.n < 1 || r.n > 720 || r.m < 0 || r.m > r.n)
      throw InputError(source, i + 1,
                       "degree/order (" + std::to_string(r.n) + ", " + std::to_string(r.m) +
                           ") out of range: need 1 <= n, 0 <= m <= n");
    if (!std::isfinite(r.g) || !std::isfinite(r.h) || !std::isfinite(r.g_dot) ||
        !std::isfinite(r.h_dot))
      throw InputError(source, i + 1, "a coefficient is not finite");
    if (!seen.insert({r.n, r.m}).second)
      throw InputError(source, i + 1,
                       "(" + std::to_string(r.n) + ", " + std::to_string(r.m) + ") given twice");
    rows.push_back(r);
    c->degree = std::max(c->degree, r.n);
  }
  if (!closed) throw InputError(source, "no closing line of 9s after the coefficients");
  if (rows.empty()) throw InputError(source, header_line, "no coefficients after the header");
  const int N = c->degree;
  if (seen.size() != static_cast<std::size_t>((N + 1) * (N + 2) / 2 - 1))
    throw InputError(source, "coefficients missing: degree " + std::to_string(N) + " needs " +
                                 std::to_string((N + 1) * (N + 2) / 2 - 1) + " rows, got " +
                                 std::to_string(seen.size()));
  // GeographicLib's SphericalEngine::coeff::index for nmx = mmx = N.
  const auto index = [N](int n, int m) { return m * N - m * (m - 1) / 2 + n; };
  const std::size_t c_size = static_cast<std::size_t>((N + 1) * (N + 2) / 2);
  const std::size_t s_size = c_size - static_cast<std::size_t>(N + 1);
  c->C.assign(c_size, 0.0);
  c->C_dot.assign(c_size, 0.0);
  c->S.assign(s_size, 0.0);
  c->S_dot.assign(s_size, 0.0);
  for (const Row& r : rows) {
    const int k = index(r.n, r.m);
    c->C[k] = r.g;
    c->C_dot[k] = r.g_dot;
    if (r.m > 0) {
      c->S[k - (N + 1)] = r.h;
      c->S_dot[k - (N + 1)] = r.h_dot;
    }
  }
  using GeographicLib::SphericalHarmonic;
  c->main = std::make_unique<SphericalHarmonic>(c->C, c->S, N, kReferenceRadiusM,
                                                SphericalHarmonic::SCHMIDT);
  c->rate = std::make_unique<SphericalHarmonic>(c->C_dot, c->S_dot, N, kReferenceRadiusM,
                                                SphericalHarmonic::SCHMIDT);
  c->valid_from = c->epoch;
  c->valid_until = c->epoch + valid_years;
  return MagneticFieldModel(std::move(c));
}

MagneticFieldModel MagneticFieldModel::wmm2025() {
  return from_cof(kWmm2025Cof, "WMM2025.COF (compiled in)");
}

MagneticElements MagneticFieldModel::field(const Geodetic& at, double year) const {
  double X = 0, Y = 0, Z = 0;
  std::vector<double> M(9);  // v_ECEF = M v_ENU, row-major
  GeographicLib::Geocentric::WGS84().Forward(at.latitude_deg, at.longitude_deg, at.height_m, X,
                                             Y, Z, M);
  const Eigen::Matrix3d R_ECEF_L = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(M.data());
  // B = -grad(a V), V the sum GeographicLib evaluates (its MagneticModel::Field does the same).
  const auto gradient = [&](const GeographicLib::SphericalHarmonic& h) {
    Eigen::Vector3d g;
    h(X, Y, Z, g.x(), g.y(), g.z());
    return Eigen::Vector3d(-kReferenceRadiusM * g);
  };
  MagneticElements e;
  e.decimal_year = year;
  e.in_validity_period = year >= c_->valid_from && year < c_->valid_until;
  e.b_dot_ENU_nT = R_ECEF_L.transpose() * gradient(*c_->rate);
  e.b_ENU_nT = R_ECEF_L.transpose() * gradient(*c_->main) + (year - c_->epoch) * e.b_dot_ENU_nT;
  const Eigen::Vector3d& b = e.b_ENU_nT;
  e.horizontal_intensity_nT = std::hypot(b.x(), b.y());
  e.total_intensity_nT = b.norm();
  e.declination_deg = std::atan2(b.x(), b.y()) * kRadToDeg;
  e.inclination_deg = std::atan2(-b.z(), e.horizontal_intensity_nT) * kRadToDeg;
  return e;
}

const std::string& MagneticFieldModel::name() const { return c_->name; }
double MagneticFieldModel::epoch() const { return c_->epoch; }
double MagneticFieldModel::valid_from() const { return c_->valid_from; }
double MagneticFieldModel::valid_until() const { return c_->valid_until; }
int MagneticFieldModel::degree() const { return c_->degree; }

double decimal_year(int year, int month, int day) {
  using namespace std::chrono;
  const sys_days d{std::chrono::year{year} / std::chrono::month{static_cast<unsigned>(month)} /
                   std::chrono::day{static_cast<unsigned>(day)}};
  const sys_days start{std::chrono::year{year} / January / 1};
  const sys_days next{std::chrono::year{year + 1} / January / 1};
  return year + static_cast<double>((d - start).count()) / static_cast<double>((next - start).count());
}

double decimal_year_of_unix_ns(std::int64_t unix_ns) {
  using namespace std::chrono;
  const sys_time<nanoseconds> t{nanoseconds{unix_ns}};
  const year_month_day ymd{floor<days>(t)};
  const int y = static_cast<int>(ymd.year());
  const sys_time<nanoseconds> start{sys_days{ymd.year() / January / 1}};
  const sys_time<nanoseconds> next{sys_days{std::chrono::year{y + 1} / January / 1}};
  return y + static_cast<double>((t - start).count()) / static_cast<double>((next - start).count());
}

}  // namespace geoposed
