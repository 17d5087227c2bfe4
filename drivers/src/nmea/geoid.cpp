#include "geoposed/drivers/nmea/geoid.hpp"

#include <proj.h>

#include <cmath>
#include <numbers>

namespace geoposed::drivers::nmea {
namespace {

/// One thread's PROJ context and EGM96 grid operation (`multiplier=1`: the forward
/// transformation of height 0 gives N itself).
class Egm96 {
 public:
  Egm96() : ctx_(proj_context_create()) {
    if (!ctx_) {
      reason_ = "proj_context_create failed";
      return;
    }
    proj_log_level(ctx_, PJ_LOG_NONE);
    op_ = proj_create(ctx_, "+proj=vgridshift +grids=egm96_15.gtx +multiplier=1");
    if (!op_) reason_ = std::string("egm96_15.gtx (proj-data): ") +
                        proj_context_errno_string(ctx_, proj_context_errno(ctx_));
  }
  ~Egm96() {
    if (op_) proj_destroy(op_);
    if (ctx_) proj_context_destroy(ctx_);
  }
  Egm96(const Egm96&) = delete;
  Egm96& operator=(const Egm96&) = delete;

  std::optional<double> separation(double lat_deg, double lon_deg) {
    if (!op_ || !std::isfinite(lat_deg) || !std::isfinite(lon_deg) || std::fabs(lat_deg) > 90.0)
      return std::nullopt;
    constexpr double kDegToRad = std::numbers::pi / 180.0;
    proj_errno_reset(op_);
    const PJ_COORD out =
        proj_trans(op_, PJ_FWD, proj_coord(lon_deg * kDegToRad, lat_deg * kDegToRad, 0.0, 0.0));
    if (proj_errno(op_) != 0 || !std::isfinite(out.lpz.z) || out.lpz.z == HUGE_VAL)
      return std::nullopt;
    return out.lpz.z;
  }
  const std::string& reason() const { return reason_; }

 private:
  PJ_CONTEXT* ctx_ = nullptr;
  PJ* op_ = nullptr;
  std::string reason_;
};

Egm96& thread_model() {
  thread_local Egm96 model;
  return model;
}

}  // namespace

std::optional<double> egm96_separation_m(double latitude_deg, double longitude_deg) {
  return thread_model().separation(latitude_deg, longitude_deg);
}

std::string egm96_unavailable_reason() { return thread_model().reason(); }

}  // namespace geoposed::drivers::nmea
