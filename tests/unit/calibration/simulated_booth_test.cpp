// Calibration through the simulated booth: the simulator's calibration chessboard
// (sim::chessboardMesh, a textured plane) in its 9 first poses (sim::calibrationPoses) in front of
// the default rig, rendered (texture frame for the corners, gray-phase row+column
// patterns for the projector), decoded, calibrated, and compared with the rig that rendered it.
#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/calibration/procam_calibration.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/chessboard_scene.hpp"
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

constexpr int kCamera = fc::kCentreCamera;  // the rig frame's camera: its pose is the identity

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

  const fc::BoardSpec kBoard = sim::calibrationBoard();
  const facebooth::Mesh board = sim::chessboardMesh(kBoard);
  const std::vector<sim::ChessboardPose> poses = sim::calibrationPoses(9);
  std::vector<fc::ProcamView> views;
  for (const sim::ChessboardPose& pose : poses) {
    const sim::BoothRenderer renderer(rig, sim::posedChessboard(board, kBoard, pose), sp);
    cv::Mat texture = renderer.renderTexture(kCamera, 0);
    const auto corners = fc::findBoardCorners(texture, kBoard);
    ASSERT_TRUE(corners.has_value()) << "pose tilted " << pose.tiltXDeg << "°, " << pose.tiltYDeg << "°";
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
  ASSERT_EQ(cal.stereoViews.size(), poses.size());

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
  // Principal points within 0.1 % of the focal length (the optical axis within 0.057°), as `facebooth
  // calibrate` judges them; measured 0.7 / 0.4 px (camera), 1.46 / 0.34 px (projector, fx 1750 px).
  EXPECT_LT(std::abs(cal.camera.K(0, 2) - cam.K(0, 2)), 1e-3 * cam.K(0, 0));
  EXPECT_LT(std::abs(cal.camera.K(1, 2) - cam.K(1, 2)), 1e-3 * cam.K(0, 0));
  EXPECT_LT(std::abs(cal.projector.K(0, 2) - proj.K(0, 2)), 1e-3 * proj.K(0, 0));
  EXPECT_LT(std::abs(cal.projector.K(1, 2) - proj.K(1, 2)), 1e-3 * proj.K(0, 0));
  EXPECT_LT(dt, 0.1);
  EXPECT_LT(dR, 0.05);
  EXPECT_LT(cal.stereoRms, 0.3);
}
