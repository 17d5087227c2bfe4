#include "geoposed/proto/geopose.hpp"

namespace geoposed::proto {

GeoPoseBasicQuaternion to_geopose(const Geodetic& origin, const Geodetic& position,
                                  const Eigen::Quaterniond& q_W_X) {
  GeoPoseBasicQuaternion g;
  g.position = position;
  const Eigen::Quaterniond q_L_W(EnuFrame(origin).R_W_L(position).transpose());
  g.q_L_X = (q_L_W * q_W_X).normalized();
  return g;
}

}  // namespace geoposed::proto
