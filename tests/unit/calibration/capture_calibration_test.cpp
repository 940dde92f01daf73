// calibrateFromCaptures (facebooth::calibration_captures) and the simulator's chessboard scene:
// the real Gray-code captures of shared/data, a small simulated three-camera set written as capture
// sets, and the bad inputs of `facebooth calibrate`.
#include "facebooth/calibration/capture_calibration.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/chessboard_scene.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

namespace fc = facebooth::calib;
namespace sim = facebooth::sim;
namespace sl = facebooth::sl;
namespace fs = std::filesystem;

namespace {

const fs::path kRealDir = fs::path(FACEBOOTH_DATA_DIR) / "structured_light" / "procam_calibration_chessboard";
const fc::BoardSpec kRealBoard{cv::Size(7, 9), 75.0};

std::vector<fs::path> realDirs() {
  std::vector<fs::path> d;
  for (int i = 0; i < 5; ++i) d.push_back(kRealDir / ("capture_" + std::to_string(i)));
  return d;
}

// A scratch folder removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("facebooth_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

template <typename E, typename F>
std::string thrownMessage(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "nothing thrown";
  return {};
}

// The default rig at a fraction of its camera resolution (same fields of view).
fc::Rig scaledRig(double s) {
  fc::Rig rig = sim::defaultRig();
  for (auto& c : rig.cameras) {
    c.width = static_cast<int>(std::lround(c.width * s));
    c.height = static_cast<int>(std::lround(c.height * s));
    c.K(0, 0) *= s;
    c.K(1, 1) *= s;
    c.K(0, 2) = (c.K(0, 2) + 0.5) * s - 0.5;
    c.K(1, 2) = (c.K(1, 2) + 0.5) * s - 0.5;
  }
  return rig;
}

}  // namespace

// Every pose shows the whole board to the cameras it is for (all three, or the side camera whose image corner it
// reaches), facing them, and its inner corners to the projector; the poses for a side camera reach within 300 px of
// one corner of its image (inner corner to image corner), each corner of each side camera once.
TEST(ChessboardScene, EveryPoseShowsTheWholeBoardToItsCamerasAndItsCornersToTheProjector) {
  const fc::Rig rig = sim::defaultRig();
  const fc::BoardSpec board = sim::calibrationBoard();
  const facebooth::Mesh mesh = sim::chessboardMesh(board, 16);
  ASSERT_EQ(mesh.V.rows(), 4);
  const auto poses = sim::calibrationPoses(sim::kMaxCalibrationPoses);
  ASSERT_EQ(poses.size(), static_cast<std::size_t>(sim::kMaxCalibrationPoses));
  std::map<std::pair<int, int>, int> cornersReached;  // (camera, image corner) -> poses
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const facebooth::Mesh posed = sim::posedChessboard(mesh, board, poses[p]);
    const Eigen::Isometry3d T = sim::boardToRig(board, poses[p]);
    const Eigen::Vector3d normal = T.linear() * Eigen::Vector3d::UnitZ();  // the back; the print faces -normal
    // Every square with half a square of white around it, 10 px clear of the image border.
    const double sq = board.squareMm, lo = -1.5 * sq;
    const double hx = (board.innerCorners.width + 0.5) * sq, hy = (board.innerCorners.height + 0.5) * sq;
    const Eigen::Vector3d outline[4] = {{lo, lo, 0}, {hx, lo, 0}, {hx, hy, 0}, {lo, hy, 0}};
    const int forCamera = poses[p].forCamera;
    ASSERT_TRUE(forCamera == -1 || forCamera == 0 || forCamera == 2) << "pose " << p;
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      if (forCamera >= 0 && static_cast<int>(c) != forCamera) continue;
      const fc::DeviceModel& cam = rig.cameras[c];
      for (const Eigen::Vector3d& q : outline) {
        const Eigen::Vector2d px = fc::project(cam, T * q);
        EXPECT_GT(px.x(), 10) << "pose " << p << " " << cam.name;
        EXPECT_GT(px.y(), 10) << "pose " << p << " " << cam.name;
        EXPECT_LT(px.x(), cam.width - 11) << "pose " << p << " " << cam.name;
        EXPECT_LT(px.y(), cam.height - 11) << "pose " << p << " " << cam.name;
      }
      // The printed side faces the camera, at most 62° off its normal (pose 6: 60.5° from the right camera).
      const Eigen::Vector3d toCam = (fc::deviceCentre(cam) - T.translation()).normalized();
      EXPECT_GT(-normal.dot(toCam), std::cos(62.0 * M_PI / 180.0)) << "pose " << p << " " << cam.name;
      if (forCamera < 0) continue;
      const Eigen::Vector2d imageCorners[4] = {{0, 0}, {cam.width, 0}, {cam.width, cam.height}, {0, cam.height}};
      int nearest = -1;
      double best = 1e9;
      for (int k = 0; k < 4; ++k)
        for (const cv::Point3f& b : fc::boardCorners(board)) {
          const double d = (fc::project(cam, T * Eigen::Vector3d(b.x, b.y, b.z)) - imageCorners[k]).norm();
          if (d < best) best = d, nearest = k;
        }
      EXPECT_LT(best, 300.0) << "pose " << p << " " << cam.name;
      ++cornersReached[{forCamera, nearest}];
    }
    // The card's mesh is the posed card.
    EXPECT_LT((posed.V.row(0).transpose() - T * mesh.V.row(0).transpose()).norm(), 1e-9);
    // The projector lights every inner corner, with room for the local homography window.
    for (const cv::Point3f& c : fc::boardCorners(board)) {
      const Eigen::Vector2d px = fc::project(rig.projector, T * Eigen::Vector3d(c.x, c.y, c.z));
      EXPECT_GT(px.x(), 20);
      EXPECT_GT(px.y(), 20);
      EXPECT_LT(px.x(), rig.projector.width - 21);
      EXPECT_LT(px.y(), rig.projector.height - 21);
    }
  }
  for (const int cam : {0, 2})
    for (int k = 0; k < 4; ++k) EXPECT_EQ((cornersReached[{cam, k}]), 1) << "camera " << cam << " corner " << k;
  // The first 8 poses: 4 for all cameras, then 2 toward opposite corners of each side camera's image.
  for (int p = 0; p < 4; ++p) EXPECT_EQ(poses[static_cast<std::size_t>(p)].forCamera, -1) << p;
  EXPECT_EQ(poses[4].forCamera, 2);
  EXPECT_EQ(poses[5].forCamera, 2);
  EXPECT_EQ(poses[6].forCamera, 0);
  EXPECT_EQ(poses[7].forCamera, 0);
  EXPECT_THROW(sim::calibrationPoses(2), facebooth::InvalidInputError);
  EXPECT_THROW(sim::calibrationPoses(sim::kMaxCalibrationPoses + 1), facebooth::InvalidInputError);
  EXPECT_THROW(sim::chessboardMesh(fc::BoardSpec{cv::Size(1, 5), 20.0}), facebooth::InvalidInputError);
}

TEST(SingleCameraRig, WritesAndReadsBack) {
  fc::Rig rig = sim::defaultRig();
  rig.cameras = {rig.cameras[fc::kCentreCamera]};
  TempDir tmp("one_camera_rig");
  fc::writeRig(rig, tmp.path / "rig.json");
  const fc::Rig back = fc::readRig(tmp.path / "rig.json");
  ASSERT_EQ(back.cameras.size(), 1u);
  EXPECT_EQ(back.cameras[0].name, "centre");
  EXPECT_EQ((back.projector.t - rig.projector.t).norm(), 0.0);
  rig.cameras[0].t.x() = 5.0;  // the only camera must define the frame
  EXPECT_THROW(fc::validate(rig), facebooth::InvalidInputError);
  rig = sim::defaultRig();
  rig.cameras.pop_back();
  EXPECT_THROW(fc::validate(rig), facebooth::InvalidInputError);
}

struct RealCaptureCalibration : ::testing::Test {
  static inline fc::CaptureCalibration* result = nullptr;
  static void SetUpTestSuite() {
    if (!fs::exists(kRealDir)) return;
    fc::CalibrateOptions o;
    o.board = kRealBoard;
    o.jointRefinement = true;
    const auto dirs = realDirs();
    result = new fc::CaptureCalibration(fc::calibrateFromCaptures(dirs, o));
  }
  static void TearDownTestSuite() {
    delete result;
    result = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kRealDir)) << "real captures not found at " << kRealDir;
    ASSERT_NE(result, nullptr);
  }
};

TEST_F(RealCaptureCalibration, RecognisesTheFoldersAndExpandsTheirParent) {
  EXPECT_EQ(fc::detectCaptureLayout(kRealDir / "capture_0"), fc::CaptureLayout::GrayCodeFolder);
  const std::vector<fs::path> parent{kRealDir};
  EXPECT_EQ(fc::expandCaptureFolders(parent), realDirs());  // graycode_pattern/ is not a capture
  const std::string msg =
      thrownMessage<facebooth::FileError>([] { fc::detectCaptureLayout(kRealDir / "graycode_pattern"); });
  EXPECT_NE(msg.find("not a capture folder"), std::string::npos) << msg;
}

TEST_F(RealCaptureCalibration, OneCameraRigBelowTheIssueRms) {
  const fc::CaptureCalibration& cal = *result;
  ASSERT_EQ(cal.cameras.size(), 1u);
  ASSERT_EQ(cal.rig.cameras.size(), 1u);
  const auto& c = cal.cameras[0];
  std::printf("real captures: camera %.4f px, projector %.4f px, stereo %.4f px RMS, %zu views\n",
              c.calibration.cameraReport.rms, c.calibration.projectorReport.rms, c.calibration.stereoRms,
              c.calibration.stereoViews.size());
  EXPECT_EQ(c.calibration.stereoViews.size(), 5u);
  EXPECT_TRUE(c.missed.empty());
  EXPECT_LE(c.calibration.stereoRms, 0.6);
  EXPECT_LE(c.calibration.cameraReport.rms, 0.6);
  EXPECT_LE(c.calibration.projectorReport.rms, 0.6);
  EXPECT_EQ(cal.projectorSize, cv::Size(1024, 768));
  EXPECT_EQ(cal.rig.cameras[0].width, 1280);
  EXPECT_EQ(cal.rig.cameras[0].height, 1024);
  EXPECT_EQ(cal.rig.cameras[0].t.norm(), 0.0);
  // The pairwise rig's projector is the stereo result (x_proj = R·x_cam + t); the joint one stays near it.
  EXPECT_EQ((cal.pairwiseRig.projector.t - c.calibration.projector.t).norm(), 0.0);
  EXPECT_LT((cal.rig.projector.t - c.calibration.projector.t).norm(), 5.0);
  EXPECT_NO_THROW(fc::parseRig(fc::formatRig(cal.rig), "rig.json"));
  // The rig is the joint refinement's; with one camera it is the stereo solve again (same cost function), so it
  // keeps the issue's RMS target per device and does not lose against the pairwise result.
  ASSERT_TRUE(cal.joint.has_value());
  ASSERT_EQ(cal.joint->devices.size(), 2u);
  for (const auto& d : cal.joint->devices) {
    std::printf("joint %s: RMS %.4f -> %.4f px over %d points\n", d.device.c_str(), d.rmsBefore, d.rmsAfter,
                d.points);
    EXPECT_LE(d.rmsAfter, 0.6) << d.device;
  }
  EXPECT_LE(cal.joint->rmsAfter, cal.joint->rmsBefore + 1e-9);
  EXPECT_LE(cal.joint->rmsAfter, c.calibration.stereoRms + 1e-3);
}

TEST(CaptureCalibrationErrors, SayWhatIsMissing) {
  ASSERT_TRUE(fs::exists(kRealDir)) << kRealDir;
  const std::vector<fs::path> none;
  std::string msg = thrownMessage<facebooth::InvalidInputError>([&] { fc::calibrateFromCaptures(none, {}); });
  EXPECT_NE(msg.find("no capture folders"), std::string::npos) << msg;

  const std::vector<fs::path> real = realDirs();
  msg = thrownMessage<facebooth::InvalidInputError>([&] { fc::calibrateFromCaptures(real, {}); });
  EXPECT_NE(msg.find("does not name its chessboard"), std::string::npos) << msg;

  fc::CalibrateOptions wrongBoard;
  wrongBoard.board = fc::BoardSpec{cv::Size(11, 12), 30.0};  // larger than the 7×9 board (a smaller one is
                                                              // found inside it)
  msg = thrownMessage<facebooth::InvalidInputError>([&] { fc::calibrateFromCaptures(real, wrongBoard); });
  EXPECT_NE(msg.find("no camera finds the whole 11×12 chessboard"), std::string::npos) << msg;
  EXPECT_NE(msg.find("capture_0"), std::string::npos) << msg;

  const std::vector<fs::path> notCapture{kRealDir / "graycode_pattern"};
  msg = thrownMessage<facebooth::FileError>([&] { fc::calibrateFromCaptures(notCapture, wrongBoard); });
  EXPECT_NE(msg.find("graycode_pattern"), std::string::npos) << msg;
}

// Four poses of the three-camera booth at half its resolution, written as capture sets,
// calibrated through the same path as `facebooth calibrate`. A smoke test of the plumbing (capture
// sets, board metadata, three cameras -> assembleRig -> joint refinement); the accuracy is the integration test's
// (full resolution) and the RigRefinement suite's (synthetic corners).
TEST(SimulatedCaptureCalibration, ThreeCameraRigFromCaptureSets) {
  const fc::Rig rig = scaledRig(0.5);
  const fc::BoardSpec board = sim::calibrationBoard();
  const facebooth::Mesh card = sim::chessboardMesh(board, 40);
  const sl::PatternSet patterns = sl::patternSet("gray-phase-rows", rig.projector.width, rig.projector.height);
  sim::SimParams sp = sim::calibrationPreflight({});
  sp.supersampling = 1;  // one ray per pixel: jagged edges, but a fifth of the default render time
  TempDir tmp("sim_calibration");
  std::vector<fs::path> dirs;
  const auto poses = sim::calibrationPoses(4);
  for (std::size_t p = 0; p < poses.size(); ++p) {
    sp.seed = 11 + p;
    const sim::BoothRenderer renderer(rig, sim::posedChessboard(card, board, poses[p]), sp);
    facebooth::capture::CaptureSet set;
    set.source = "simulated booth";
    set.rig = rig;
    set.patterns = patterns;
    set.cameras.resize(3);
    const int per = static_cast<int>(patterns.size()) + 1;
    for (int c = 0; c < 3; ++c) {
      set.cameras[c].name = rig.cameras[c].name;
      set.cameras[c].frames.resize(patterns.size());
    }
    cv::parallel_for_(cv::Range(0, 3 * per), [&](const cv::Range& r) {
      for (int job = r.start; job < r.end; ++job) {
        const int c = job / per, k = job % per;
        if (k == 0) set.cameras[c].texture = renderer.renderTexture(c, 0);
        else set.cameras[c].frames[k - 1] = renderer.renderPattern(c, patterns.images[k - 1], k);
      }
    });
    set.metadata["calibration_board"] = {{"inner_corners", {board.innerCorners.width, board.innerCorners.height}},
                                         {"square_mm", board.squareMm}};
    dirs.push_back(tmp.path / ("pose_0" + std::to_string(p)));
    facebooth::capture::writeCaptureSet(set, dirs.back(), false);
  }
  ASSERT_EQ(fc::detectCaptureLayout(dirs[0]), fc::CaptureLayout::CaptureSet);
  const std::vector<fs::path> parent{tmp.path};
  EXPECT_EQ(fc::expandCaptureFolders(parent), dirs);

  fc::CalibrateOptions options;
  options.jointRefinement = true;
  const fc::CaptureCalibration cal = fc::calibrateFromCaptures(dirs, options);
  ASSERT_EQ(cal.rig.cameras.size(), 3u);
  EXPECT_EQ(cal.board.innerCorners, board.innerCorners);
  const auto errors = fc::rigErrors(cal.rig, rig);
  ASSERT_EQ(errors.size(), 4u);
  for (const auto& c : cal.cameras) {
    std::printf("%s: stereo RMS %.4f px over %zu views\n", c.camera.c_str(), c.calibration.stereoRms,
                c.calibration.stereoViews.size());
    EXPECT_EQ(c.calibration.stereoViews.size(), 4u);
    EXPECT_LT(c.calibration.stereoRms, 0.5);  // measured 0.23-0.30 px (jagged one-ray edges)
  }
  // The joint refinement ran over every observation: 3 cameras' corners and the projector's through each.
  ASSERT_TRUE(cal.joint.has_value());
  EXPECT_EQ(cal.observations.size(), 4u * 3u * 2u);
  ASSERT_EQ(cal.joint->devices.size(), 4u);
  for (const auto& d : cal.joint->devices) {
    std::printf("joint %s: RMS %.4f -> %.4f px over %d points\n", d.device.c_str(), d.rmsBefore, d.rmsAfter,
                d.points);
    EXPECT_LE(d.rmsAfter, d.rmsBefore + 1e-9) << d.device;
    EXPECT_LT(d.rmsAfter, 0.5) << d.device;
  }
  for (const auto& e : errors) {
    std::printf("%s: fx %.3f %% fy %.3f %%, t %.3f mm, R %.4f deg\n", e.device.c_str(), e.fxPercent, e.fyPercent,
                e.translationMm, e.rotationDeg);
    // Four poses at half resolution, one ray per pixel: loose bounds (pairwise measured f ≤ 1.2 %, t ≤ 3.0 mm,
    // R ≤ 0.52°). A wrong frame composition in the assembly would be off by tens of mm and degrees.
    EXPECT_LT(e.fxPercent, 3.0) << e.device;
    EXPECT_LT(e.fyPercent, 3.0) << e.device;
    EXPECT_LT(e.translationMm, 8.0) << e.device;
    EXPECT_LT(e.rotationDeg, 1.5) << e.device;
  }
  EXPECT_EQ(cal.rig.cameras[fc::kCentreCamera].t.norm(), 0.0);

  // A pose whose cameras are of another size is refused, naming the folder and the camera.
  facebooth::capture::CaptureSet odd = facebooth::capture::readCaptureSet(dirs[3]);
  for (auto& cam : odd.cameras) {
    for (auto& f : cam.frames) cv::resize(f, f, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    cv::resize(cam.texture, cam.texture, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  }
  for (auto& c : odd.rig.cameras) {
    c.width = odd.cameras[0].texture.cols;
    c.height = odd.cameras[0].texture.rows;
  }
  facebooth::capture::writeCaptureSet(odd, tmp.path / "odd", false);
  const std::vector<fs::path> mixed{dirs[0], dirs[1], tmp.path / "odd"};
  const std::string msg = thrownMessage<facebooth::InvalidInputError>([&] { fc::calibrateFromCaptures(mixed, {}); });
  EXPECT_NE(msg.find("odd"), std::string::npos) << msg;
  EXPECT_NE(msg.find("camera 'left' frames are"), std::string::npos) << msg;
}
