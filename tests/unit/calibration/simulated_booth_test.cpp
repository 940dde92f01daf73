// Calibration through the simulated booth: a chessboard (a textured plane) in several poses in
// front of the default rig, rendered (texture frame for the corners, gray-phase row+column
// patterns for the projector), decoded, calibrated, and compared with the rig that rendered it.
#include "facebooth/calibration/procam_calibration.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <cstdio>
#include <numbers>
#include <thread>

namespace fc = facebooth::calib;
namespace sl = facebooth::sl;
namespace sim = facebooth::sim;

namespace {

const fc::BoardSpec kBoard{cv::Size(9, 6), 20.0};  // 10 × 7 squares of 20 mm
constexpr int kTexelsPerSquare = 100;
constexpr int kCamera = fc::kCentreCamera;  // the rig frame's camera: its pose is the identity

// The board as a textured plane in its own frame (mm): inner corner (c, r) at (20c, 20r, 0), a
// white margin of one square around the 10 × 7 squares; facing -z (towards a camera looking
// along +z at the identity pose).
facebooth::Mesh boardMesh() {
  const int nx = kBoard.innerCorners.width + 1, ny = kBoard.innerCorners.height + 1;  // squares
  const int mx = nx + 2, my = ny + 2;                                                 // with the margin
  const double s = kBoard.squareMm;
  const double x0 = -2 * s, y0 = -2 * s, x1 = x0 + mx * s, y1 = y0 + my * s;
  facebooth::Mesh m;
  m.V.resize(4, 3);
  m.V << x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0;
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  m.TC.resize(4, 2);
  m.TC << 0, 1, 1, 1, 1, 0, 0, 0;  // v up: the image's top row is y0
  m.FTC = m.F;
  cv::Mat tex(my * kTexelsPerSquare, mx * kTexelsPerSquare, CV_8UC3, cv::Scalar(230, 230, 230));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if ((i + j) % 2 == 0)
        tex(cv::Rect((i + 1) * kTexelsPerSquare, (j + 1) * kTexelsPerSquare, kTexelsPerSquare, kTexelsPerSquare))
            .setTo(cv::Scalar(90, 90, 90));  // sRGB 90: dark but still decodable under the patterns
  m.texture = tex;
  m.textureName = "chessboard.png";
  return m;
}

// Board poses: tilts (degrees about x, y), board centre in the rig frame (mm).
struct Pose {
  double ax, ay;
  Eigen::Vector3d centre;
};
// Spread over the image (the lens distortion needs points towards the corners) and tilted up to
// 30° (the focal length needs foreshortening).
const Pose kPoses[] = {
    {0, 0, {0, 0, 480}},       {28, 0, {-45, 35, 500}},  {-28, 4, {45, -35, 520}},
    {4, 30, {-45, -35, 500}},  {-6, -30, {45, 35, 490}}, {20, 22, {0, 40, 530}},
    {-20, -18, {0, -40, 460}}, {15, -25, {55, 0, 510}},  {-15, 25, {-55, 0, 500}},
};

facebooth::Mesh posed(const facebooth::Mesh& board, const Pose& p) {
  const double d = std::numbers::pi / 180.0;
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(p.ax * d, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(p.ay * d, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  const Eigen::Vector3d mid(0.5 * (kBoard.innerCorners.width - 1) * kBoard.squareMm,
                            0.5 * (kBoard.innerCorners.height - 1) * kBoard.squareMm, 0.0);
  facebooth::Mesh m = board;
  for (int i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d v = m.V.row(i).transpose();
    m.V.row(i) = (R * (v - mid) + p.centre).transpose();
  }
  return m;
}

}  // namespace

TEST(SimulatedBoothCalibration, RecoversTheRigThatRenderedTheBoard) {
  const fc::Rig rig = sim::defaultRig();
  const fc::DeviceModel& cam = rig.cameras[kCamera];
  const fc::DeviceModel& proj = rig.projector;
  sl::PatternParams pp;
  pp.width = proj.width;
  pp.height = proj.height;
  pp.periodPx = 16;
  pp.phaseSteps = 8;
  pp.rows = true;
  const sl::PatternSet patterns = sl::grayPhasePatterns(pp);
  sim::SimParams sp;
  sp.supersampling = 2;

  const facebooth::Mesh board = boardMesh();
  std::vector<fc::ProcamView> views;
  for (const Pose& pose : kPoses) {
    const sim::BoothRenderer renderer(rig, posed(board, pose), sp);
    cv::Mat texture = renderer.renderTexture(kCamera, 0);
    const auto corners = fc::detectBoardCorners(texture, kBoard);
    ASSERT_TRUE(corners.has_value()) << "pose tilted " << pose.ax << "°, " << pose.ay << "°";
    std::vector<cv::Mat> frames(patterns.size());
    auto render = [&](std::size_t first) {
      for (std::size_t k = first; k < frames.size(); k += 2)
        frames[k] = renderer.renderPattern(kCamera, patterns.images[k], static_cast<int>(k) + 1);
    };
    std::thread other(render, 1);
    render(0);
    other.join();
    const sl::DecodedView decoded = sl::decode(patterns, frames);
    fc::ProcamView v;
    v.cameraCorners = *corners;
    v.projectorCol = decoded.col;
    v.projectorRow = decoded.row;
    views.push_back(std::move(v));
  }

  fc::ProcamParams params;
  // 9 views of a board that cannot fill the image do not pin k3 down (it trades against k1, k2
  // and the principal point); the booth's lenses need k1, k2 and the tangential terms only.
  params.camera.fixK3 = true;
  params.projector.fixK3 = true;
  const fc::ProcamCalibration cal =
      fc::calibrateProcam(views, kBoard, {cam.width, cam.height}, {proj.width, proj.height}, cam.name, params);
  ASSERT_EQ(cal.stereoViews.size(), std::size(kPoses));

  const auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  std::printf(
      "camera: RMS %.4f px; fx %.3f (true %.3f, %.4f %%) fy %.3f (%.4f %%) cx %.3f (true %.3f) cy %.3f (true %.3f)\n",
      cal.cameraReport.rms, cal.camera.K(0, 0), cam.K(0, 0), 100 * rel(cal.camera.K(0, 0), cam.K(0, 0)),
      cal.camera.K(1, 1), 100 * rel(cal.camera.K(1, 1), cam.K(1, 1)), cal.camera.K(0, 2), cam.K(0, 2),
      cal.camera.K(1, 2), cam.K(1, 2));
  std::printf(
      "projector: RMS %.4f px; fx %.3f (true %.3f, %.4f %%) fy %.3f (%.4f %%) cx %.3f (true %.3f) cy %.3f (true "
      "%.3f)\n",
      cal.projectorReport.rms, cal.projector.K(0, 0), proj.K(0, 0), 100 * rel(cal.projector.K(0, 0), proj.K(0, 0)),
      cal.projector.K(1, 1), 100 * rel(cal.projector.K(1, 1), proj.K(1, 1)), cal.projector.K(0, 2), proj.K(0, 2),
      cal.projector.K(1, 2), proj.K(1, 2));
  std::printf("dist camera");
  for (int i = 0; i < 5; ++i) std::printf(" %.5f (%.5f)", cal.camera.dist[i], cam.dist[i]);
  std::printf("\ndist projector");
  for (int i = 0; i < 5; ++i) std::printf(" %.5f (%.5f)", cal.projector.dist[i], proj.dist[i]);
  const double dt = (cal.projector.t - proj.t).norm();
  const double dR = Eigen::AngleAxisd(cal.projector.R * proj.R.transpose()).angle() * 180.0 / std::numbers::pi;
  std::printf("\nstereo RMS %.4f px; t (%.3f %.3f %.3f) true (%.3f %.3f %.3f): |dt| %.4f mm, rotation %.4f deg\n",
              cal.stereoRms, cal.projector.t.x(), cal.projector.t.y(), cal.projector.t.z(), proj.t.x(), proj.t.y(),
              proj.t.z(), dt, dR);

  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(rel(cal.camera.K(i, i), cam.K(i, i)), 1e-3);
    EXPECT_LT(rel(cal.projector.K(i, i), proj.K(i, i)), 1e-3);
  }
  EXPECT_LT(std::abs(cal.camera.K(0, 2) - cam.K(0, 2)), 1e-3 * cam.width);
  EXPECT_LT(std::abs(cal.camera.K(1, 2) - cam.K(1, 2)), 1e-3 * cam.width);
  EXPECT_LT(std::abs(cal.projector.K(0, 2) - proj.K(0, 2)), 1e-3 * proj.width);
  EXPECT_LT(std::abs(cal.projector.K(1, 2) - proj.K(1, 2)), 1e-3 * proj.width);
  EXPECT_LT(dt, 0.1);
  EXPECT_LT(dR, 0.05);
  EXPECT_LT(cal.stereoRms, 0.3);
}
