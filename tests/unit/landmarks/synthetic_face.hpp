// Test fixtures of the landmark tests: a small analytic rig, a mirror-symmetric height-field "face" mesh facing the
// centre camera, and 68 landmark positions exactly on it (triangle centroids).
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/landmarks/points.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <functional>

namespace facebooth::landmarks::testing {

// Three pinhole cameras (no distortion), "left" at rig -x, "centre" (identity), "right", on an arc of 500 mm around
// the seat point (0, 0, 500), aimed at it; width x height pixels, f px.
inline calib::Rig arcRig(int width = 728, int height = 544, double f = 1160.0, double sideDeg = 35.0) {
  calib::Rig rig;
  rig.projector.name = "projector";
  rig.projector.width = 1280;
  rig.projector.height = 800;
  rig.projector.K << 1750, 0, 640, 0, 1750, 400, 0, 0, 1;
  rig.projector.t = Eigen::Vector3d(-100, 20, 0);
  const Eigen::Vector3d seat(0, 0, 500);
  // Checked against sim::defaultRig: its left camera's optical axis is (+0.574, 0, 0.819) in the rig frame.
  for (const auto& [name, deg] : {std::pair{"left", -sideDeg}, std::pair{"centre", 0.0}, std::pair{"right", sideDeg}}) {
    calib::DeviceModel d;
    d.name = name;
    d.width = width;
    d.height = height;
    d.K << f, 0, (width - 1) / 2.0, 0, f, (height - 1) / 2.0, 0, 0, 1;
    // Camera centre on the arc; the camera looks at the seat. A camera at rig -x turns toward +x: x_dev = R·x_rig+t.
    const double a = deg * M_PI / 180.0;
    const Eigen::Vector3d centre = seat + 500.0 * Eigen::Vector3d(std::sin(a), 0, -std::cos(a));
    const Eigen::Matrix3d Rdr = Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()).toRotationMatrix();  // device->rig
    d.R = Rdr.transpose();
    d.t = -d.R * centre;
    rig.cameras.push_back(d);
  }
  return rig;
}

// Face depth below the plane z = 500 (mm, toward +z = away from the cameras), mirror-symmetric in x; a nose ridge.
inline double faceDepth(double x, double y) {
  const double nose = 20.0 * std::exp(-(x * x) / (2 * 7.0 * 7.0) - ((y - 5) * (y - 5)) / (2 * 18.0 * 18.0));
  return 0.006 * x * x + 0.002 * y * y - nose;
}

// Height-field mesh over x in [-span, span], y in [-80, 90] (rig frame, y down), step mm, z = 500 + faceDepth.
// Triangles wound counter-clockwise seen from the cameras (outside = toward -z). `keep` may drop triangles (holes).
inline Mesh faceMesh(double step = 1.0, const std::function<bool(const Eigen::Vector3d&)>& keepCentroid = {},
                     double span = 90.0) {
  const int nx = static_cast<int>(std::lround(2 * span / step)) + 1, ny = static_cast<int>(std::lround(170 / step)) + 1;
  Mesh m;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = -span + i * step, y = -80 + j * step;
      m.V.row(j * nx + i) << x, y, 500 + faceDepth(x, y);
    }
  std::vector<Eigen::Vector3i> tris;
  auto add = [&](int a, int b, int c) {
    const Eigen::Vector3d cen = (m.V.row(a) + m.V.row(b) + m.V.row(c)).transpose() / 3.0;
    if (!keepCentroid || keepCentroid(cen)) tris.emplace_back(a, b, c);
  };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      // Seen from -z with y down the image, (a, c, b) is counter-clockwise... checked by the tests (normal.z < 0).
      add(a, c, b);
      add(b, c, d);
    }
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t k = 0; k < tris.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = tris[k].transpose();
  return m;
}

// The 68 landmark (x, y) positions of the synthetic face (rig frame, mm), mirror-symmetric about x = 0.
inline std::array<Eigen::Vector2d, kDetectedCount> facePlan() {
  std::array<Eigen::Vector2d, kDetectedCount> p{};
  for (int k = 0; k <= 8; ++k) {  // jaw 0..8 (subject's right = rig -x)
    const double a = M_PI * k / 16.0;
    p[static_cast<std::size_t>(k)] = {-62.0 * std::cos(a), 5.0 + 62.0 * std::sin(a)};
  }
  const double brow[5][2] = {{-52, -36}, {-42, -40}, {-31, -41}, {-21, -39}, {-11, -36}};
  for (int k = 0; k < 5; ++k) p[static_cast<std::size_t>(17 + k)] = {brow[k][0], brow[k][1]};
  p[27] = {0, -26};
  p[28] = {0, -16};
  p[29] = {0, -6};
  p[30] = {0, 5};
  p[31] = {-12, 14};
  p[32] = {-6, 16};
  p[33] = {0, 17};
  const double eye[6][2] = {{-44, -22}, {-37, -26}, {-28, -26}, {-19, -22}, {-28, -18}, {-37, -18}};
  for (int k = 0; k < 6; ++k) p[static_cast<std::size_t>(36 + k)] = {eye[k][0], eye[k][1]};
  p[48] = {-25, 37};
  p[49] = {-16, 32};
  p[50] = {-7, 30};
  p[51] = {0, 31};
  p[57] = {0, 48};
  p[58] = {-7, 47};
  p[59] = {-16, 44};
  p[60] = {-20, 37};
  p[61] = {-8, 35};
  p[62] = {0, 35};
  p[66] = {0, 40};
  p[67] = {-8, 40};
  for (int i = 0; i < kDetectedCount; ++i) {
    const int m = mirrorIndex(i);
    if (m != i && p[static_cast<std::size_t>(i)].x() < 0) {
      p[static_cast<std::size_t>(m)] = {-p[static_cast<std::size_t>(i)].x(), p[static_cast<std::size_t>(i)].y()};
    }
  }
  return p;
}

// A point exactly on faceMesh(step) near (x, y): the centroid of the triangle (a, c, b) of the grid cell.
inline Eigen::Vector3d onFace(const Eigen::Vector2d& xy, double step = 1.0, double span = 90.0) {
  const double i = std::floor((xy.x() + span) / step), j = std::floor((xy.y() + 80) / step);
  const double x0 = -span + i * step, y0 = -80 + j * step;
  const Eigen::Vector3d a(x0, y0, 500 + faceDepth(x0, y0));
  const Eigen::Vector3d b(x0 + step, y0, 500 + faceDepth(x0 + step, y0));
  const Eigen::Vector3d c(x0, y0 + step, 500 + faceDepth(x0, y0 + step));
  return (a + b + c) / 3.0;
}

}  // namespace facebooth::landmarks::testing
