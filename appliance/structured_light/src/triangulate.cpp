#include "facebooth/structured_light/triangulate.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace facebooth::sl {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Projector column u (distorted, px) of the point a + s·b given in the projector frame; false behind the projector.
bool projectorColumn(const calib::DeviceModel& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double s,
                     double& u) {
  const Eigen::Vector3d q = a + s * b;
  if (q.z() <= 1e-9) return false;
  const Eigen::Vector2d d = calib::distortNormalized(p, Eigen::Vector2d(q.x() / q.z(), q.y() / q.z()));
  u = p.K(0, 0) * d.x() + p.K(0, 1) * d.y() + p.K(0, 2);
  return std::isfinite(u);
}

// The distance s along the camera ray (projector frame: a + s·b) whose projector column is uc: secant
// iterations from the undistorted-plane start. NaN when there is no root in front of both devices.
double solveAlongRay(const calib::DeviceModel& proj, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double uc) {
  // Start: the undistorted column plane x/z = x0 (ignores skew and distortion).
  const double x0 = (uc - proj.K(0, 2)) / proj.K(0, 0);
  const double den = b.x() - x0 * b.z();
  if (std::abs(den) < 1e-12) return std::numeric_limits<double>::quiet_NaN();
  double s = (x0 * a.z() - a.x()) / den;
  if (!(s > 0)) return std::numeric_limits<double>::quiet_NaN();
  // Secant iterations (one lens evaluation each; the column is smooth and monotonic along the ray near the root).
  double sPrev = s * (1.0 + 1e-3), fPrev;
  if (!projectorColumn(proj, a, b, sPrev, fPrev)) return std::numeric_limits<double>::quiet_NaN();
  fPrev -= uc;
  for (int it = 0; it < 30; ++it) {
    double u0;
    if (!projectorColumn(proj, a, b, s, u0)) return std::numeric_limits<double>::quiet_NaN();
    const double f = u0 - uc;
    if (std::abs(f) < 1e-5) return s;
    const double df = (f - fPrev) / (s - sPrev);
    if (!(std::abs(df) > 1e-15) || !std::isfinite(df)) return std::numeric_limits<double>::quiet_NaN();
    double step = f / df;
    while (s - step <= 0) step *= 0.5;  // damped: never behind the camera
    sPrev = s;
    fPrev = f;
    s -= step;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Triangulator::Triangulator(const calib::DeviceModel& camera, const calib::DeviceModel& projector,
                           TriangulateParams params)
    : camera_(camera), projector_(projector), params_(params) {
  calib::validate(camera_);
  calib::validate(projector_);
  rays_.create(camera_.height, camera_.width, CV_32FC3);
  const double fx = camera_.K(0, 0), fy = camera_.K(1, 1), skew = camera_.K(0, 1), cx = camera_.K(0, 2),
               cy = camera_.K(1, 2);
  const Eigen::Matrix3d Rt = camera_.R.transpose();
  cv::parallel_for_(cv::Range(0, camera_.height), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      auto* out = rays_.ptr<cv::Vec3f>(y);
      const double yd = (y - cy) / fy;
      // Newton from the previous pixel's solution shifted by the pixel step: one or two iterations per pixel.
      Eigen::Vector2d prevDistorted(std::numeric_limits<double>::quiet_NaN(), yd), prevUndistorted = prevDistorted;
      for (int x = 0; x < camera_.width; ++x) {
        const Eigen::Vector2d distorted((x - cx - skew * yd) / fx, yd);
        try {
          const Eigen::Vector2d start = prevUndistorted + (distorted - prevDistorted);
          const Eigen::Vector2d xu = calib::undistortNormalized(camera_, distorted, start);
          const Eigen::Vector3d d = Rt * Eigen::Vector3d(xu.x(), xu.y(), 1.0).normalized();
          out[x] = cv::Vec3f(float(d.x()), float(d.y()), float(d.z()));
          prevDistorted = distorted;
          prevUndistorted = xu;
        } catch (const SolverError&) {
          out[x] = cv::Vec3f(kNaN, kNaN, kNaN);  // outside the invertible region of the camera's lens model
          prevDistorted.x() = std::numeric_limits<double>::quiet_NaN();
        }
      }
    }
  });
}

PointCloud triangulate(const DecodedView& view, const calib::DeviceModel& camera, const calib::DeviceModel& projector,
                       const TriangulateParams& params) {
  return Triangulator(camera, projector, params)(view);
}

PointCloud Triangulator::operator()(const DecodedView& view) const {
  const calib::DeviceModel& camera = camera_;
  const calib::DeviceModel& projector = projector_;
  const TriangulateParams& params = params_;

  if (view.col.empty() || view.col.type() != CV_32FC1)
    throw InvalidInputError("triangulate: the decoded view has no column map (CV_32FC1)");
  if (view.col.cols != camera.width || view.col.rows != camera.height)
    throw InvalidInputError("triangulate: the decoded view is " + std::to_string(view.col.cols) + "x" +
                            std::to_string(view.col.rows) + ", camera '" + camera.name + "' is " +
                            std::to_string(camera.width) + "x" + std::to_string(camera.height));
  if (view.projectorWidth != projector.width || view.projectorHeight != projector.height)
    throw InvalidInputError("triangulate: the patterns were " + std::to_string(view.projectorWidth) + "x" +
                            std::to_string(view.projectorHeight) + ", projector '" + projector.name + "' is " +
                            std::to_string(projector.width) + "x" + std::to_string(projector.height));
  if (view.modulation.size() != view.col.size() || view.modulation.type() != CV_32FC1)
    throw InvalidInputError("triangulate: the decoded view's modulation map does not match its column map");
  if (!view.status.empty() && (view.status.size() != view.col.size() || view.status.type() != CV_8UC1))
    throw InvalidInputError("triangulate: the decoded view's status map does not match its column map");

  const int W = camera.width, H = camera.height;
  const Eigen::Vector3d camCentre = calib::deviceCentre(camera);
  const Eigen::Vector3d projCentre = calib::deviceCentre(projector);
  const double sinMin = std::sin(params.minAngleDeg * std::numbers::pi / 180.0);
  const double sinFull = std::sin(params.fullAngleDeg * std::numbers::pi / 180.0);
  const double fullMod = params.fullModulation * std::ldexp(1.0, (params.bitDepth > 0 ? params.bitDepth : 8) - 8);

  const Eigen::Vector3d a = projector.R * camCentre + projector.t;  // the camera centre in the projector frame
  // Pass 1 (parallel over rows): the point and its confidence per pixel, NaN where there is none. One 4-channel
  // image rather than several: at 1.6 MP every full-size buffer costs page faults worth more than the arithmetic.
  cv::Mat pts(H, W, CV_32FC4);
  std::vector<int> rowPoints(static_cast<std::size_t>(H), 0);  // to size the compacted arrays exactly
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      const float* col = view.col.ptr<float>(y);
      const auto* rays = rays_.ptr<cv::Vec3f>(y);
      const float* mod = view.modulation.ptr<float>(y);
      const uint8_t* status = view.status.empty() ? nullptr : view.status.ptr<uint8_t>(y);
      auto* out = pts.ptr<cv::Vec4f>(y);
      int& count = rowPoints[static_cast<std::size_t>(y)];
      for (int x = 0; x < W; ++x) {
        out[x] = cv::Vec4f(kNaN, kNaN, kNaN, 0.0f);
        if (std::isnan(col[x]) || (status && status[x] != 0)) continue;
        const cv::Vec3f r = rays[x];
        if (std::isnan(r[0])) continue;
        const Eigen::Vector3d dir(r[0], r[1], r[2]);  // unit (the table is normalised)
        const Eigen::Vector3d b = projector.R * dir;
        const double s = solveAlongRay(projector, a, b, col[x]);
        if (!std::isfinite(s)) continue;
        const Eigen::Vector3d P = camCentre + s * dir;
        const double depth = (camera.R * P + camera.t).z();
        if (depth < params.minDepthMm || depth > params.maxDepthMm) continue;
        const double sinAngle = dir.cross((P - projCentre).normalized()).norm();
        if (sinAngle < sinMin) continue;
        const double cm = std::min(1.0, double(mod[x]) / fullMod);
        const double ca = std::min(1.0, sinAngle / sinFull);
        out[x] = cv::Vec4f(float(P.x()), float(P.y()), float(P.z()), float(cm * ca));
        ++count;
      }
    }
  });

  // Pass 2 (parallel over bands of rows): normals from the organised grid and compaction, each band into its own
  // arrays, concatenated in row-major order at the end.
  const int rad = std::max(1, params.normalRadiusPx);
  const float maxJump = float(params.maxNeighbourJumpMm * rad);
  auto at = [&](int x, int y) -> Eigen::Vector3f {
    const cv::Vec4f& v = pts.at<cv::Vec4f>(y, x);
    return {v[0], v[1], v[2]};
  };
  // Difference along one grid direction: central when both neighbours are usable, else one-sided; false if none.
  auto diff = [&](int x, int y, int dx, int dy, const Eigen::Vector3f& P, Eigen::Vector3f& d) {
    bool okF = false, okB = false;
    Eigen::Vector3f F, B;
    if (x + dx < W && y + dy < H) {
      F = at(x + dx, y + dy);
      okF = std::isfinite(F.x()) && (F - P).norm() < maxJump;
    }
    if (x - dx >= 0 && y - dy >= 0) {
      B = at(x - dx, y - dy);
      okB = std::isfinite(B.x()) && (B - P).norm() < maxJump;
    }
    if (okF && okB)
      d = F - B;
    else if (okF)
      d = F - P;
    else if (okB)
      d = P - B;
    else
      return false;
    return true;
  };
  const Eigen::Vector3f camCentreF = camCentre.cast<float>();
  const int bands = std::clamp(cv::getNumThreads() * 4, 1, H);
  std::vector<PointCloud> parts(static_cast<std::size_t>(bands));
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int band = range.start; band < range.end; ++band) {
      PointCloud& part = parts[static_cast<std::size_t>(band)];
      const int y0 = int(std::int64_t(H) * band / bands), y1 = int(std::int64_t(H) * (band + 1) / bands);
      std::size_t most = 0;
      for (int y = y0; y < y1; ++y) most += static_cast<std::size_t>(rowPoints[static_cast<std::size_t>(y)]);
      part.points.reserve(most);
      part.normals.reserve(most);
      part.confidence.reserve(most);
      part.pixel.reserve(most);
      for (int y = y0; y < y1; ++y) {
        const auto* prow = pts.ptr<cv::Vec4f>(y);
        for (int x = 0; x < W; ++x) {
          if (std::isnan(prow[x][0])) continue;
          const Eigen::Vector3f P(prow[x][0], prow[x][1], prow[x][2]);
          Eigen::Vector3f du, dv;
          if (!diff(x, y, rad, 0, P, du) || !diff(x, y, 0, rad, P, dv)) continue;
          Eigen::Vector3f n = du.cross(dv);
          if (!(n.norm() > 0)) continue;
          n.normalize();
          if (n.dot(camCentreF - P) < 0) n = -n;
          part.points.push_back(P);
          part.normals.push_back(n);
          part.confidence.push_back(prow[x][3]);
          part.pixel.emplace_back(float(x), float(y));
        }
      }
    }
  });
  PointCloud cloud;
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  cloud.points.reserve(total);
  cloud.normals.reserve(total);
  cloud.confidence.reserve(total);
  cloud.pixel.reserve(total);
  for (const auto& p : parts) {
    cloud.points.insert(cloud.points.end(), p.points.begin(), p.points.end());
    cloud.normals.insert(cloud.normals.end(), p.normals.begin(), p.normals.end());
    cloud.confidence.insert(cloud.confidence.end(), p.confidence.begin(), p.confidence.end());
    cloud.pixel.insert(cloud.pixel.end(), p.pixel.begin(), p.pixel.end());
  }
  return cloud;
}

}  // namespace facebooth::sl
