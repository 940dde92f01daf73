// The real projector-camera captures of shared/data/structured_light/procam_calibration_chessboard
// (5 chessboard poses under OpenCV's 1024×768 Gray code, 1280×1024 camera): decode, calibrate,
// compare with the source tool's calibration_result.xml.
#include "facebooth/calibration/procam_calibration.hpp"
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/structured_light/patterns.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <cstdio>
#include <filesystem>
#include <numbers>

namespace fc = facebooth::calib;
namespace sl = facebooth::sl;
namespace fs = std::filesystem;

namespace {

const fs::path kDir = fs::path(FACEBOOTH_DATA_DIR) / "structured_light" / "procam_calibration_chessboard";
// "9 (vertical) x 7 (horizontal)" inner corners: 7 per board row, 9 per column (OpenCV patternSize).
const fc::BoardSpec kBoard{cv::Size(7, 9), 75.0};
const cv::Size kCamera(1280, 1024);
const cv::Size kProjector(1024, 768);

struct RealCaptures : ::testing::Test {
  struct Data {
    std::vector<fc::ProcamView> views;
    std::vector<double> validFraction;
    cv::FileStorage reference;
  };
  static inline Data* data = nullptr;

  // Loaded and decoded once for the suite (5 × 42 frames).
  static void SetUpTestSuite() {
    if (!fs::exists(kDir)) return;
    data = new Data;
    const sl::PatternSet patterns = sl::grayCodePatterns(kProjector.width, kProjector.height);
    sl::DecodeParams dp;
    dp.minContrast = 40.0;    // the source's -black_thr 40
    dp.minBitContrast = 5.0;  // the source's -white_thr 5
    for (int i = 0; i < 5; ++i) {
      const fs::path capture = kDir / ("capture_" + std::to_string(i));
      std::vector<cv::Mat> frames;
      for (std::size_t k = 0; k < patterns.size(); ++k) {
        char name[48];
        std::snprintf(name, sizeof name, "graycode_%02zu.png", k);
        frames.push_back(cv::imread((capture / name).string(), cv::IMREAD_GRAYSCALE));
        ASSERT_FALSE(frames.back().empty()) << capture / name;
      }
      const sl::DecodedView decoded = sl::decode(patterns, frames, dp);
      fc::ProcamView view;
      const auto corners = fc::detectBoardCorners(frames[40], kBoard);  // graycode_40 = all white
      ASSERT_TRUE(corners.has_value()) << "no board in " << capture;
      view.cameraCorners = *corners;
      view.projectorCol = decoded.col;
      view.projectorRow = decoded.row;
      data->views.push_back(std::move(view));
      data->validFraction.push_back(decoded.validFraction());
    }
    data->reference.open((kDir / "calibration_result.xml").string(), cv::FileStorage::READ);
  }
  static void TearDownTestSuite() {
    delete data;
    data = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kDir)) << "real captures not found at " << kDir << " (set -DFACEBOOTH_DATA_DIR)";
    ASSERT_NE(data, nullptr);
    ASSERT_EQ(data->views.size(), 5u);
  }
};

void printDevice(const char* what, const fc::DeviceModel& d, const cv::Mat& refK, const cv::Mat& refDist) {
  std::printf("%s: fx %.2f fy %.2f cx %.2f cy %.2f (reference %.2f %.2f %.2f %.2f; diff %+.2f %+.2f %+.2f %+.2f)\n",
              what, d.K(0, 0), d.K(1, 1), d.K(0, 2), d.K(1, 2), refK.at<double>(0, 0), refK.at<double>(1, 1),
              refK.at<double>(0, 2), refK.at<double>(1, 2), d.K(0, 0) - refK.at<double>(0, 0),
              d.K(1, 1) - refK.at<double>(1, 1), d.K(0, 2) - refK.at<double>(0, 2), d.K(1, 2) - refK.at<double>(1, 2));
  std::printf("%s: dist", what);
  for (int i = 0; i < 5; ++i) std::printf(" %.4f", d.dist[static_cast<std::size_t>(i)]);
  std::printf(" (reference");
  for (int i = 0; i < 5; ++i) std::printf(" %.4f", refDist.at<double>(i));
  std::printf(")\n");
}

}  // namespace

TEST_F(RealCaptures, TheGeneratedGrayCodeIsWhatWasProjected) {
  const sl::PatternSet patterns = sl::grayCodePatterns(kProjector.width, kProjector.height);
  ASSERT_EQ(patterns.size(), 42u);
  for (std::size_t k = 0; k < patterns.size(); ++k) {
    char name[48];
    std::snprintf(name, sizeof name, "pattern_%02zu.png", k);
    const cv::Mat shown = cv::imread((kDir / "graycode_pattern" / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(shown.size(), patterns.images[k].size()) << name;
    EXPECT_EQ(cv::norm(shown, patterns.images[k], cv::NORM_INF), 0.0) << name;
  }
}

TEST_F(RealCaptures, DecodesEveryPoseAndFindsItsBoard) {
  for (std::size_t i = 0; i < data->views.size(); ++i) {
    EXPECT_EQ(data->views[i].cameraCorners.size(), 63u);
    EXPECT_GT(data->validFraction[i], 0.2) << "capture_" << i;
    std::printf("capture_%zu: %.1f %% of the camera pixels decoded\n", i, 100.0 * data->validFraction[i]);
  }
}

TEST_F(RealCaptures, CalibratesCameraAndProjectorBelowReferenceRms) {
  const fc::ProcamCalibration cal = fc::calibrateProcam(data->views, kBoard, kCamera, kProjector, "camera");
  ASSERT_EQ(cal.stereoViews.size(), 5u) << "every pose gives projector corners";
  for (std::size_t v = 0; v < cal.stereoViews.size(); ++v)
    std::printf("view %d: %d corners, camera %.4f px, projector %.4f px\n", cal.stereoViews[v],
                cal.projectorReport.cornersPerView[v], cal.cameraReport.perViewRms[v],
                cal.projectorReport.perViewRms[v]);
  std::printf("camera-only RMS %.4f px, projector-only RMS %.4f px\n", cal.cameraOnly.report.rms,
              cal.projectorOnly.report.rms);
  std::printf("final: camera RMS %.4f px, projector RMS %.4f px, stereo RMS %.4f px (reference 0.8566 px)\n",
              cal.cameraReport.rms, cal.projectorReport.rms, cal.stereoRms);
  EXPECT_LE(cal.stereoRms, 0.8);
  EXPECT_LE(cal.cameraReport.rms, 0.8);
  EXPECT_LE(cal.projectorReport.rms, 0.8);
  EXPECT_EQ(cal.cameraReport.boardSize, kBoard.innerCorners);
  EXPECT_EQ(cal.cameraReport.squareMm, 75.0);

  // Against the source tool's result (a reference, not ground truth).
  ASSERT_TRUE(data->reference.isOpened());
  cv::Mat camK, camDist, projK, projDist, R, T;
  data->reference["cam_int"] >> camK;
  data->reference["cam_dist"] >> camDist;
  data->reference["proj_int"] >> projK;
  data->reference["proj_dist"] >> projDist;
  data->reference["roration"] >> R;  // sic, the source's key
  data->reference["translation"] >> T;
  printDevice("camera", cal.camera, camK, camDist);
  printDevice("projector", cal.projector, projK, projDist);
  Eigen::Matrix3d refR;
  Eigen::Vector3d refT;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) refR(i, j) = R.at<double>(i, j);
    refT(i) = T.at<double>(i);
  }
  const double dAngle = Eigen::AngleAxisd(cal.projector.R * refR.transpose()).angle() * 180.0 / std::numbers::pi;
  std::printf("t = (%.2f, %.2f, %.2f) mm, reference (%.2f, %.2f, %.2f): |diff| %.2f mm; rotation diff %.3f deg\n",
              cal.projector.t.x(), cal.projector.t.y(), cal.projector.t.z(), refT.x(), refT.y(), refT.z(),
              (cal.projector.t - refT).norm(), dAngle);
  // The camera is seen directly: its focal length and principal point agree with the reference's.
  EXPECT_NEAR(cal.camera.K(0, 0), camK.at<double>(0, 0), 0.01 * camK.at<double>(0, 0));
  EXPECT_NEAR(cal.camera.K(1, 1), camK.at<double>(1, 1), 0.01 * camK.at<double>(1, 1));
  EXPECT_NEAR(cal.camera.K(0, 2), camK.at<double>(0, 2), 30.0);
  EXPECT_NEAR(cal.camera.K(1, 2), camK.at<double>(1, 2), 30.0);
  // The reference's intrinsics do not explain these corners (the source's projector focal length
  // is about twice ours): with them fixed, the best stereo pose leaves a far larger error.
  cv::Mat k1 = camK.clone(), d1 = camDist.clone(), k2 = projK.clone(), d2 = projDist.clone(), Rr, Tr, E, F;
  const double refRms = cv::stereoCalibrate(cal.boardPoints, cal.cameraPoints, cal.projectorPoints, k1, d1, k2, d2,
                                            kCamera, Rr, Tr, E, F, cv::CALIB_FIX_INTRINSIC);
  std::printf("the reference's intrinsics on our corners: stereo RMS %.4f px (ours %.4f px)\n", refRms, cal.stereoRms);
  EXPECT_GT(refRms, 2.0 * cal.stereoRms);
}
