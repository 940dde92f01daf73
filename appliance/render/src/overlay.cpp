// Markers, labels and axes drawn with OpenCV on a rendering.
#include "facebooth/render/overlay.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace facebooth::render {
namespace {

cv::Scalar rgb(const Eigen::Vector3d& c) {
  return {std::clamp(c.x(), 0.0, 1.0) * 255, std::clamp(c.y(), 0.0, 1.0) * 255, std::clamp(c.z(), 0.0, 1.0) * 255};
}

// Pixel of a point through the picture camera (no distortion); false when behind the camera.
bool toPixel(const calib::DeviceModel& cam, const Eigen::Vector3d& p, Eigen::Vector2d& px, double& z) {
  const Eigen::Vector3d c = cam.R * p + cam.t;
  if (c.z() <= 1e-6) return false;
  z = c.z();
  px = {cam.K(0, 0) * c.x() / c.z() + cam.K(0, 2), cam.K(1, 1) * c.y() / c.z() + cam.K(1, 2)};
  return true;
}

}  // namespace

int drawMarkers(Rendering& r, const calib::DeviceModel& cam, const std::vector<Marker>& markers, int radiusPx,
                double fontScale, double occlusionToleranceMm) {
  int drawn = 0;
  for (const Marker& m : markers) {
    Eigen::Vector2d px;
    double z = 0;
    if (!m.position.allFinite() || !toPixel(cam, m.position, px, z)) continue;
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (u < 0 || v < 0 || u >= r.image.cols || v >= r.image.rows) continue;
    // Hidden when the surface at this pixel (or a neighbour: the point lies on the surface) is clearly in front.
    bool hidden = true;
    for (int dv = -1; dv <= 1 && hidden; ++dv)
      for (int du = -1; du <= 1 && hidden; ++du) {
        const int uu = std::clamp(u + du, 0, r.image.cols - 1), vv = std::clamp(v + dv, 0, r.image.rows - 1);
        const float d = r.depth.empty() ? std::numeric_limits<float>::quiet_NaN() : r.depth.at<float>(vv, uu);
        if (!std::isfinite(d) || z <= d + occlusionToleranceMm) hidden = false;
      }
    const cv::Point p(u, v);
    const cv::Scalar colour = rgb(m.colour);
    if (hidden) {
      cv::circle(r.image, p, radiusPx, colour, 1, cv::LINE_AA);
    } else {
      cv::circle(r.image, p, radiusPx + 1, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
      cv::circle(r.image, p, radiusPx, colour, cv::FILLED, cv::LINE_AA);
    }
    if (!m.label.empty()) {
      const cv::Point at(u + radiusPx + 2, v - radiusPx - 1);
      cv::putText(r.image, m.label, at, cv::FONT_HERSHEY_SIMPLEX, fontScale, cv::Scalar(255, 255, 255), 3,
                  cv::LINE_AA);
      cv::putText(r.image, m.label, at, cv::FONT_HERSHEY_SIMPLEX, fontScale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    ++drawn;
  }
  return drawn;
}

void drawAxes(Rendering& r, const calib::DeviceModel& cam, const Eigen::Vector3d& origin, const Eigen::Matrix3d& axes,
              double lengthMm, int thicknessPx) {
  Eigen::Vector2d o;
  double z = 0;
  if (!toPixel(cam, origin, o, z)) return;
  const char* names[3] = {"x", "y", "z"};
  const Eigen::Vector3d colours[3] = {{0.9, 0.1, 0.1}, {0.1, 0.7, 0.1}, {0.1, 0.2, 0.95}};
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector2d e;
    if (!toPixel(cam, origin + lengthMm * axes.col(a).normalized(), e, z)) continue;
    const cv::Point p0(static_cast<int>(std::lround(o.x())), static_cast<int>(std::lround(o.y())));
    const cv::Point p1(static_cast<int>(std::lround(e.x())), static_cast<int>(std::lround(e.y())));
    cv::arrowedLine(r.image, p0, p1, rgb(colours[a]), thicknessPx, cv::LINE_AA, 0, 0.12);
    cv::putText(r.image, names[a], p1 + cv::Point(4, 4), cv::FONT_HERSHEY_SIMPLEX, 0.6, rgb(colours[a]), 2,
                cv::LINE_AA);
  }
}

}  // namespace facebooth::render
