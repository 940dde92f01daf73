// Private: fast projection through one camera (OpenCV lens model) and a z-buffer rasteriser of a mesh.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

namespace facebooth::texture::detail {

// A camera prepared for many projections: rig frame (mm) -> pixel with distortion, like calib::project,
// without its checks and exceptions.
class ViewCamera {
 public:
  explicit ViewCamera(const calib::DeviceModel& device);

  // Projects a rig-frame point (mm). Returns false when the point is behind the camera or so far off
  // the axis that the distortion polynomial is no longer monotonic (it could fold back into the image).
  // u, v: pixel (OpenCV, centre of the top-left pixel = (0,0)); z: depth along the optical axis (mm).
  bool project(const Eigen::Vector3d& pointRig, double& u, double& v, double& z) const {
    const Eigen::Vector3d q = R_ * pointRig + t_;
    if (q.z() <= 1e-6) return false;
    const double x = q.x() / q.z(), y = q.y() / q.z();
    const double r2 = x * x + y * y;
    if (r2 > maxR2_) return false;
    const double radial = 1 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
    const double xd = x * radial + 2 * p1_ * x * y + p2_ * (r2 + 2 * x * x);
    const double yd = y * radial + p1_ * (r2 + 2 * y * y) + 2 * p2_ * x * y;
    u = fx_ * xd + cx_;
    v = fy_ * yd + cy_;
    z = q.z();
    return true;
  }

  const Eigen::Vector3d& centre() const { return centre_; }  // optical centre, rig frame (mm)
  double fx() const { return fx_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  Eigen::Vector3d centre_;
  double fx_, fy_, cx_, cy_, k1_, k2_, p1_, p2_, k3_;
  double maxR2_;
  int width_, height_;
};

// Projections of every vertex into one camera: u, v (px), z (mm, ≤ 0 when not projectable).
struct ProjectedVertices {
  std::vector<float> u, v, z;
};
ProjectedVertices projectVertices(const ViewCamera& camera, const MatX3d& V);

// Z-buffer of the mesh at the camera's resolution: depth (CV_32FC1, mm along the optical axis, +inf where
// no triangle covers the pixel centre; 1/z interpolated in the image, i.e. perspective-correct for the
// pinhole part) and, when faceId is given, the index of the nearest face per pixel (CV_32SC1, -1 = none).
// Triangles with a vertex that does not project are skipped (a reconstructed face never reaches the lens).
void rasterizeDepth(const ProjectedVertices& projected, const MatX3i& F, int width, int height, cv::Mat& depth,
                    cv::Mat* faceId = nullptr);

}  // namespace facebooth::texture::detail
