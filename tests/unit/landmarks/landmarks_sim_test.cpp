// findLandmarks end to end with dlib on the simulated booth: Lee Perry-Smith (closed eyes) facing the centre camera
// and turned 20°, rendered at half resolution (white-light frames only); the mesh is the simulator's true surface.
#include "facebooth/core/error.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

namespace facebooth::landmarks {
namespace {

namespace fs = std::filesystem;

calib::Rig halfRig() {
  calib::Rig rig = sim::defaultRig();
  for (auto& c : rig.cameras) {
    c.width /= 2;
    c.height /= 2;
    c.K.row(0) /= 2;
    c.K.row(1) /= 2;
  }
  return rig;
}

struct Scene {
  Mesh mesh;
  std::vector<CameraImage> views;
};

Scene renderLee(double yawDeg) {
  io::ReadOptions ro;
  ro.units = io::Units::Auto;
  sim::SeatParams seat;
  seat.yawDeg = yawDeg;
  Scene s;
  s.mesh = sim::placeAtSeat(io::readMesh(fs::path(FACEBOOTH_DATA_DIR) / "scans/lee_perry_smith/LeePerrySmith.obj", ro),
                            seat);
  sim::SimParams sp;
  sp.seed = 7;
  sp.supersampling = 1;
  const calib::Rig rig = halfRig();
  const sim::BoothRenderer renderer(rig, s.mesh, sp);
  for (int c = 0; c < renderer.cameraCount(); ++c) {
    s.views.push_back({rig.cameras[static_cast<std::size_t>(c)].name, renderer.renderTexture(c, 0)});
  }
  return s;
}

class LeeInTheBooth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kDlibShapeModelPath)) return;
    detector_ = new DlibFaceDetector();
    for (double yaw : {0.0, 20.0}) {
      const Scene s = renderLee(yaw);
      const measure::ClosestPointQuery tree(s.mesh);
      sets_[yaw > 0] = findLandmarks(tree, halfRig(), s.views, *detector_);
      FindParams centreOnly;
      centreOnly.useSideViews = false;
      centreOnly_[yaw > 0] = findLandmarks(tree, halfRig(), s.views, *detector_, centreOnly);
    }
  }
  static void TearDownTestSuite() { delete detector_; }
  void SetUp() override {
    if (!detector_) GTEST_SKIP() << kDlibShapeModelPath << " is not installed (Debian package libdlib-data)";
  }
  static DlibFaceDetector* detector_;
  static LandmarkSet sets_[2], centreOnly_[2];  // [0] facing the camera, [1] turned 20°
};
LandmarkSet LeeInTheBooth::centreOnly_[2];
DlibFaceDetector* LeeInTheBooth::detector_ = nullptr;
LandmarkSet LeeInTheBooth::sets_[2];

void expectPlausibleFace(const LandmarkSet& set) {
  int usable = 0;
  for (int i = 0; i < kDetectedCount; ++i) usable += set[i].usable() ? 1 : 0;
  EXPECT_GE(usable, 64);
  for (int i = 17; i < kDetectedCount; ++i) EXPECT_TRUE(set[i].usable()) << i;
  ASSERT_TRUE(set.hasFrame);
  auto f = [&](int i) { return set.faceMm(i); };
  EXPECT_LT(f(pt::kNasion).norm(), 3.0);    // the origin (on the midline at the nasion)
  EXPECT_GT(f(pt::kPronasale).z(), 10.0);   // the nose sticks out toward +z
  EXPECT_LT(f(pt::kSubnasale).y(), -30.0);  // below the nasion
  EXPECT_LT(f(pt::kCheilionRight).y(), f(pt::kSubnasale).y());
  EXPECT_LT(f(pt::kExocanthionRight).x(), -30.0);  // subject's right at -x
  EXPECT_GT(f(pt::kExocanthionLeft).x(), 30.0);
  const double eyes = (set[pt::kExocanthionLeft].rigMm - set[pt::kExocanthionRight].rigMm).norm();
  EXPECT_GT(eyes, 65.0);  // adult outer-canthal width ~ 85-100 mm (Lee's scan is scaled to a 185 mm head)
  EXPECT_LT(eyes, 115.0);
  for (int i = 17; i < kDetectedCount; ++i) {
    const int m = mirrorIndex(i);
    if (m == i) {
      EXPECT_LT(std::abs(f(i).x()), 6.0) << i;  // midline points near the mid-sagittal plane
    }
  }
}

TEST_F(LeeInTheBooth, FacingTheCentreCamera) {
  const LandmarkSet& set = sets_[0];
  expectPlausibleFace(set);
  // The frame is nearly the rig's axes turned to y up and z toward the camera.
  EXPECT_GT(set.frame.R.row(0).dot(Eigen::RowVector3d::UnitX()), 0.97);
  EXPECT_GT(-set.frame.R.row(1).dot(Eigen::RowVector3d::UnitY()), 0.9);
  EXPECT_GT(-set.frame.R.row(2).dot(Eigen::RowVector3d::UnitZ()), 0.9);
  EXPECT_GE(set[pt::kNasion].views.size(), 2u);  // seen by the side cameras too
  for (const auto& w : set.warnings) std::cerr << "warning " << w.code << ": " << w.message << "\n";
  // Lee Perry-Smith's eyes are closed: warned and flagged, nothing fails.
  EXPECT_TRUE(
      std::any_of(set.warnings.begin(), set.warnings.end(), [](const auto& w) { return w.code == "eyes-closed"; }));
  EXPECT_TRUE(std::find(set[38].flags.begin(), set[38].flags.end(), "eyes-closed") != set[38].flags.end());
  // Round trip through landmarks.json with real content.
  const LandmarkSet back = parseLandmarks(formatLandmarks(set), "landmarks.json");
  EXPECT_LT((back.faceMm(pt::kPronasale) - set.faceMm(pt::kPronasale)).norm(), 1e-9);
}

TEST_F(LeeInTheBooth, TurnedTwentyDegrees) {
  const LandmarkSet& set = sets_[1];
  expectPlausibleFace(set);
  // The face's z axis (out of the face) turned toward the rig's +x by the simulator's 20° yaw.
  const Eigen::Vector3d z0 = sets_[0].frame.R.row(2).transpose(), z1 = set.frame.R.row(2).transpose();
  const double deg = std::acos(std::clamp(z0.dot(z1), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_NEAR(deg, 20.0, 4.0);
  EXPECT_GT(z1.x(), z0.x());
  // In the face frame the points are where they were facing the camera.
  double sum = 0;
  for (int i = 17; i < kDetectedCount; ++i) sum += (set.faceMm(i) - sets_[0].faceMm(i)).norm();
  const double mean = sum / (kDetectedCount - 17);
  std::cerr << "inner points 17-67, face frame, 20 deg vs 0 deg: mean " << mean << " mm; angle " << deg << " deg\n";
  EXPECT_LT(mean, 4.0);
  // The centre view alone works too (less consistent: no second view to average the 2D noise).
  expectPlausibleFace(centreOnly_[0]);
  expectPlausibleFace(centreOnly_[1]);
  double sumCentre = 0;
  for (int i = 17; i < kDetectedCount; ++i) sumCentre += (centreOnly_[1].faceMm(i) - centreOnly_[0].faceMm(i)).norm();
  std::cerr << "centre view only: mean " << sumCentre / (kDetectedCount - 17) << " mm\n";
  EXPECT_LT(sumCentre / (kDetectedCount - 17), 4.0);
}

}  // namespace
}  // namespace facebooth::landmarks
