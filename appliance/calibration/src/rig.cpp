// Lens model, projection and rays of the rig's devices (OpenCV's pinhole + 5-parameter distortion).
#include "facebooth/calibration/rig.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <sstream>

namespace facebooth::calib {

Eigen::Vector2d distortNormalized(const DeviceModel& d, const Eigen::Vector2d& p) {
  const double k1 = d.dist[0], k2 = d.dist[1], p1 = d.dist[2], p2 = d.dist[3], k3 = d.dist[4];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

namespace {

// Jacobian of distortNormalized with respect to (x, y).
Eigen::Matrix2d distortionJacobian(const DeviceModel& d, const Eigen::Vector2d& p) {
  const double k1 = d.dist[0], k2 = d.dist[1], p1 = d.dist[2], p2 = d.dist[3], k3 = d.dist[4];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dRadialDr2 = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
  Eigen::Matrix2d J;
  J(0, 0) = radial + x * dRadialDr2 * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
  J(0, 1) = x * dRadialDr2 * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
  J(1, 0) = y * dRadialDr2 * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
  J(1, 1) = radial + y * dRadialDr2 * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
  return J;
}

}  // namespace

Eigen::Vector2d undistortNormalized(const DeviceModel& d, const Eigen::Vector2d& distorted) {
  // Start from the distorted point (distortion is small).
  return undistortNormalized(d, distorted, distorted);
}

Eigen::Vector2d undistortNormalized(const DeviceModel& d, const Eigen::Vector2d& distorted,
                                    const Eigen::Vector2d& start) {
  // Newton. 50 iterations is far more than needed (quadratic convergence); not converging means the
  // model is not invertible there.
  Eigen::Vector2d p = start.allFinite() ? start : distorted;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d residual = distortNormalized(d, p) - distorted;
    if (residual.norm() < 1e-14 * std::max(1.0, distorted.norm())) return p;
    const Eigen::Matrix2d J = distortionJacobian(d, p);
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) break;
    p -= J.inverse() * residual;
    if (!p.allFinite()) break;
  }
  const Eigen::Vector2d residual = distortNormalized(d, p) - distorted;
  if (p.allFinite() && residual.norm() < 1e-12) return p;
  std::ostringstream msg;
  msg << d.name << ": lens undistortion did not converge at normalised point (" << distorted.x() << ", "
      << distorted.y() << ")";
  throw SolverError(msg.str());
}

Eigen::Vector3d toDevice(const DeviceModel& d, const Eigen::Vector3d& pointRig) { return d.R * pointRig + d.t; }

Eigen::Vector2d projectDevicePoint(const DeviceModel& d, const Eigen::Vector3d& q) {
  if (!(q.z() > 0.0)) {
    std::ostringstream msg;
    msg << d.name << ": cannot project a point behind the device (z = " << q.z() << " mm)";
    throw InvalidInputError(msg.str());
  }
  const Eigen::Vector2d xd = distortNormalized(d, Eigen::Vector2d(q.x() / q.z(), q.y() / q.z()));
  return {d.K(0, 0) * xd.x() + d.K(0, 1) * xd.y() + d.K(0, 2), d.K(1, 1) * xd.y() + d.K(1, 2)};
}

Eigen::Vector2d project(const DeviceModel& d, const Eigen::Vector3d& pointRig) {
  return projectDevicePoint(d, toDevice(d, pointRig));
}

Ray pixelRay(const DeviceModel& d, const Eigen::Vector2d& pixel) {
  const double fx = d.K(0, 0), fy = d.K(1, 1), s = d.K(0, 1), cx = d.K(0, 2), cy = d.K(1, 2);
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - s * yd) / fx;
  const Eigen::Vector2d xu = undistortNormalized(d, Eigen::Vector2d(xd, yd));
  const Eigen::Vector3d dirDevice = Eigen::Vector3d(xu.x(), xu.y(), 1.0).normalized();
  return Ray{deviceCentre(d), d.R.transpose() * dirDevice};
}

Eigen::Vector3d deviceCentre(const DeviceModel& d) { return -d.R.transpose() * d.t; }

Eigen::Vector3d opticalAxis(const DeviceModel& d) { return d.R.row(2).transpose(); }

void validate(const DeviceModel& d) {
  auto fail = [&](const std::string& problem) { throw InvalidInputError("device '" + d.name + "': " + problem); };
  if (d.name.empty()) throw InvalidInputError("device with an empty name");
  if (d.width <= 0 || d.height <= 0) fail("image size must be positive");
  if (!d.K.allFinite()) fail("K is not finite");
  if (!(d.K(0, 0) > 0.0) || !(d.K(1, 1) > 0.0)) fail("K: fx and fy must be positive");
  if (d.K(1, 0) != 0.0 || d.K(2, 0) != 0.0 || d.K(2, 1) != 0.0 || d.K(2, 2) != 1.0)
    fail("K: must be upper triangular with K[2][2] = 1");
  for (double v : d.dist)
    if (!std::isfinite(v)) fail("dist is not finite");
  if (!d.R.allFinite() || !d.t.allFinite()) fail("pose is not finite");
  const double orth = (d.R.transpose() * d.R - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-6) {
    std::ostringstream msg;
    msg << "R is not orthonormal (|RᵀR - I| = " << orth << ")";
    fail(msg.str());
  }
  if (d.R.determinant() < 0.0) fail("R is a reflection (det = -1)");
}

void validate(const Rig& rig) {
  validate(rig.projector);
  if (rig.cameras.size() != 3 && rig.cameras.size() != 1) {
    throw InvalidInputError("rig: expected 3 cameras (left, centre, right) or 1 (a single-camera rig), found " +
                            std::to_string(rig.cameras.size()));
  }
  for (const DeviceModel& c : rig.cameras) validate(c);
  const DeviceModel& centre = rig.cameras[rig.cameras.size() == 1 ? 0 : kCentreCamera];
  if ((centre.R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || centre.t.norm() > 1e-6) {
    throw InvalidInputError("rig: the centre camera '" + centre.name +
                            "' must sit at the identity pose (it defines the rig frame)");
  }
}

}  // namespace facebooth::calib
