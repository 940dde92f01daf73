// Calibration on synthetic data with exact answers: board model and detection, one device,
// local homographies, and the whole camera + projector pipeline on analytic decoded maps.
#include "facebooth/calibration/chessboard.hpp"
#include "facebooth/calibration/device_calibration.hpp"
#include "facebooth/calibration/procam_calibration.hpp"
#include "facebooth/calibration/projector_corners.hpp"
#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace fc = facebooth::calib;

namespace {

cv::Matx33d toCv(const Eigen::Matrix3d& m) {
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

fc::DeviceModel device(const std::string& name, int w, int h, double f, double cx, double cy,
                       std::array<double, 5> dist) {
  fc::DeviceModel d;
  d.name = name;
  d.width = w;
  d.height = h;
  d.K << f, 0, cx, 0, f * 1.001, cy, 0, 0, 1;
  d.dist = dist;
  return d;
}

// Board poses looking at a 7×9 board of 20 mm squares from ~400 mm, tilted up to ~30°.
std::vector<fc::BoardPose> boardPoses() {
  const double tilts[][2] = {{0, 0}, {25, 0}, {-25, 5}, {5, 28}, {-8, -26}, {18, 18}};
  std::vector<fc::BoardPose> poses;
  for (const auto& t : tilts) {
    const double ax = t[0] * std::numbers::pi / 180.0, ay = t[1] * std::numbers::pi / 180.0;
    cv::Matx33d R;
    cv::Rodrigues(cv::Vec3d(ax, ay, 0.03), R);
    // Board centre (60, 80) mm in board coordinates -> (0, 0, 400) in the device frame.
    const cv::Vec3d centre(60, 80, 0);
    poses.push_back({R, cv::Vec3d(0, 0, 400) - R * centre});
  }
  return poses;
}

const fc::BoardSpec kBoard{cv::Size(7, 9), 20.0};

// A drawn kBoard-shaped board: 7×9 inner corners (8×10 squares) of 24 px squares, 40 px margin, warped by a mild
// homography (supersampled 4× then area-downsampled: realistic anti-aliased edges), 400×400.
const cv::Matx33d kDrawnH(1.1, 0.08, 30, -0.05, 1.05, 25, 0.0002, 0.0001, 1);
constexpr int kDrawnSquare = 24, kDrawnMargin = 40;

cv::Mat drawnBoard(int light, int dark) {
  const int s = kDrawnSquare, margin = kDrawnMargin;
  cv::Mat flat(10 * s + 2 * margin, 8 * s + 2 * margin, CV_8UC1, cv::Scalar(light));
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 8; ++c)
      if ((r + c) % 2 == 0) flat(cv::Rect(margin + c * s, margin + r * s, s, s)).setTo(dark);
  const cv::Matx33d S(4, 0, 1.5, 0, 4, 1.5, 0, 0, 1);
  cv::Mat big, img;
  cv::warpPerspective(flat, big, cv::Mat(S * kDrawnH), cv::Size(4 * 400, 4 * 400), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(light));
  cv::resize(big, img, cv::Size(400, 400), 0, 0, cv::INTER_AREA);
  return img;
}

// The drawn board's inner corners: corner (c, r) of the flat image through the homography.
std::vector<cv::Point2f> drawnBoardCorners() {
  std::vector<cv::Point2f> truth;
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < 7; ++c) {
      const cv::Vec3d p = kDrawnH * cv::Vec3d(kDrawnMargin + (c + 1) * kDrawnSquare - 0.5,
                                              kDrawnMargin + (r + 1) * kDrawnSquare - 0.5, 1.0);
      truth.emplace_back(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
    }
  return truth;
}

// Per true corner, the distance to the nearest found one (the detection order may be the board's 180° turn: the
// 8×10 squares are symmetric, so compare as sets).
std::vector<double> cornerErrors(const std::vector<cv::Point2f>& found) {
  std::vector<double> out;
  for (const auto& t : drawnBoardCorners()) {
    double best = 1e9;
    for (const auto& q : found) best = std::min(best, static_cast<double>(cv::norm(q - t)));
    out.push_back(best);
  }
  return out;
}

}  // namespace

TEST(Chessboard, CornersAreRowMajorInMm) {
  const auto pts = fc::boardCorners(kBoard);
  ASSERT_EQ(pts.size(), 63u);
  EXPECT_EQ(pts[0], cv::Point3f(0, 0, 0));
  EXPECT_EQ(pts[1], cv::Point3f(20, 0, 0));
  EXPECT_EQ(pts[7], cv::Point3f(0, 20, 0));
  EXPECT_EQ(pts[62], cv::Point3f(120, 160, 0));
  EXPECT_THROW(fc::boardCorners({cv::Size(1, 9), 20.0}), facebooth::InvalidInputError);
  EXPECT_THROW(fc::boardCorners({cv::Size(7, 9), 0.0}), facebooth::InvalidInputError);
}

TEST(Chessboard, DetectsADrawnBoardToSubPixel) {
  const cv::Mat img = drawnBoard(255, 20);
  for (bool sb : {true, false}) {
    const auto found = fc::detectBoardCorners(img, kBoard, {sb, 5});
    ASSERT_TRUE(found.has_value()) << (sb ? "SB" : "classic");
    ASSERT_EQ(found->size(), 63u);
    const auto e = cornerErrors(*found);
    const double worst = *std::max_element(e.begin(), e.end());
    EXPECT_LT(worst, 0.2) << (sb ? "SB" : "classic") << " worst corner error " << worst << " px";
  }
  EXPECT_FALSE(fc::detectBoardCorners(cv::Mat(200, 200, CV_8UC1, cv::Scalar(128)), kBoard).has_value());
  EXPECT_THROW(fc::detectBoardCorners(cv::Mat(), kBoard), facebooth::InvalidInputError);
  EXPECT_THROW(fc::detectBoardCorners(cv::Mat(10, 10, CV_32FC1), kBoard), facebooth::InvalidInputError);
}

// Refining on the mean of several noisy frames of a still board: the corners come closer to the truth than the
// detector's on one frame, with a window that follows the squares' size in the image.
TEST(Chessboard, RefinementOnAMeanOfNoisyFramesBeatsOneFrame) {
  cv::Mat clean = drawnBoard(230, 40);
  cv::GaussianBlur(clean, clean, cv::Size(0, 0), 0.8);
  auto rmsError = [&](const std::vector<cv::Point2f>& found) {
    double sum = 0.0;
    for (double e : cornerErrors(found)) sum += e * e;
    return std::sqrt(sum / 63.0);
  };
  cv::RNG rng(3);
  const int frames = 16;
  cv::Mat mean = cv::Mat::zeros(clean.size(), CV_32F), one;
  for (int k = 0; k < frames; ++k) {
    cv::Mat f, noise(clean.size(), CV_32F);
    clean.convertTo(f, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, 6.0);
    f += noise;
    f.convertTo(f, CV_8U);  // saturating, like a sensor
    if (k == 0) one = f.clone();
    cv::accumulate(f, mean);
  }
  mean /= frames;
  const auto detected = fc::detectBoardCorners(one, kBoard);
  ASSERT_TRUE(detected.has_value());
  std::vector<cv::Point2f> refined = *detected;
  const fc::CornerRefinement r = fc::refineBoardCorners(mean, kBoard, refined);
  const double before = rmsError(*detected), after = rmsError(refined);
  std::printf("corners: one noisy frame %.4f px, refined on the mean of %d: %.4f px (half window %d px)\n", before,
              frames, after, r.halfWindowPx);
  EXPECT_LT(after, 0.6 * before);
  EXPECT_LT(after, 0.05);
  // The squares are 22-29 px here: 0.4 of the shortest neighbour distance.
  EXPECT_GE(r.halfWindowPx, 8);
  EXPECT_LE(r.halfWindowPx, 11);
  EXPECT_EQ(r.kept, 0);
  // Refining on the frame it was found in (same noise) moves nothing far, and it never moves a corner beyond
  // maxShiftPx: a corner pushed 3 px off is left where it is, and counted.
  std::vector<cv::Point2f> off = *detected;
  off[10].x += 3.0f;
  fc::CornerRefineParams tight;
  tight.maxShiftPx = 0.5;
  const fc::CornerRefinement k = fc::refineBoardCorners(mean, kBoard, off, tight);
  EXPECT_GE(k.kept, 1);
  EXPECT_FLOAT_EQ(off[10].x, (*detected)[10].x + 3.0f);
  std::vector<cv::Point2f> few(10);
  EXPECT_THROW(fc::refineBoardCorners(mean, kBoard, few), facebooth::InvalidInputError);
  EXPECT_THROW(fc::refineBoardCorners(cv::Mat(), kBoard, refined), facebooth::InvalidInputError);
  cv::Mat colour(400, 400, CV_8UC3);
  EXPECT_THROW(fc::refineBoardCorners(colour, kBoard, refined), facebooth::InvalidInputError);
}

TEST(DeviceCalibration, RecoversAnExactCamera) {
  const auto truth = device("cam", 1280, 1024, 2400, 645.5, 508.2, {-0.12, 0.15, 0.0004, -0.0003, 0.0});
  const auto object = fc::boardCorners(kBoard);
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& pose : boardPoses()) {
    obj.push_back(object);
    img.push_back(fc::projectBoard(truth, pose, object));
  }
  fc::DeviceCalibrationParams p;
  p.fixK3 = true;
  const auto cal = fc::calibrateDevice("cam", {1280, 1024}, obj, img, kBoard, p);
  EXPECT_LT(cal.report.rms, 1e-3);
  ASSERT_EQ(cal.report.perViewRms.size(), 6u);
  EXPECT_EQ(cal.report.cornersPerView[0], 63);
  EXPECT_NEAR(cal.device.K(0, 0), truth.K(0, 0), 1e-3 * truth.K(0, 0));
  EXPECT_NEAR(cal.device.K(1, 1), truth.K(1, 1), 1e-3 * truth.K(1, 1));
  EXPECT_NEAR(cal.device.K(0, 2), truth.K(0, 2), 0.5);
  EXPECT_NEAR(cal.device.K(1, 2), truth.K(1, 2), 0.5);
  EXPECT_NEAR(cal.device.dist[0], truth.dist[0], 1e-3);
  EXPECT_NEAR(cal.boardPoses[1].t[2], boardPoses()[1].t[2], 0.1);

  EXPECT_THROW(fc::calibrateDevice("cam", {1280, 1024}, {obj[0], obj[1]}, {img[0], img[1]}, kBoard),
               facebooth::InvalidInputError);
  auto bad = img;
  bad[2].pop_back();
  EXPECT_THROW(fc::calibrateDevice("cam", {1280, 1024}, obj, bad, kBoard), facebooth::InvalidInputError);
  bad = img;
  bad[3][5].x = std::nanf("");
  EXPECT_THROW(fc::calibrateDevice("cam", {1280, 1024}, obj, bad, kBoard), facebooth::InvalidInputError);
}

TEST(ProjectorCorners, LocalHomographyThroughQuantisedCodesAndOutliers) {
  // Decoded maps of a plane: projector = H·camera, quantised to integers like a plain Gray code,
  // with 5 % wild outliers and a hole.
  const cv::Matx33d H(0.8, 0.05, 100, -0.03, 0.78, 60, 1e-5, -2e-5, 1);
  cv::Mat col(400, 400, CV_32FC1), row(400, 400, CV_32FC1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int y = 0; y < 400; ++y)
    for (int x = 0; x < 400; ++x) {
      const cv::Vec3d p = H * cv::Vec3d(x, y, 1);
      col.at<float>(y, x) = std::round(static_cast<float>(p[0] / p[2]));
      row.at<float>(y, x) = std::round(static_cast<float>(p[1] / p[2]));
      if (u(rng) < 0.05f) col.at<float>(y, x) = 1000.f * u(rng);
    }
  col(cv::Rect(190, 190, 8, 8)).setTo(std::nanf(""));
  const std::vector<cv::Point2f> corners{{200.3f, 199.6f}, {120.7f, 310.2f}, {5.f, 5.f}};
  const auto found = fc::projectorCorners(col, row, corners);
  ASSERT_EQ(found.size(), 3u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(found[i].has_value());
    const cv::Vec3d p = H * cv::Vec3d(corners[i].x, corners[i].y, 1);
    const cv::Point2f truth(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
    EXPECT_LT(cv::norm(found[i]->projector - truth), 0.03) << "corner " << i;
    EXPECT_GT(found[i]->inliers, 0.9 * found[i]->validPixels) << found[i]->rmsPx << " " << found[i]->validPixels;
    EXPECT_LT(found[i]->rmsPx, 0.5);
  }
  EXPECT_FALSE(found[2].has_value()) << "a window outside the image is not a corner";
  const cv::Mat empty(400, 400, CV_32FC1, cv::Scalar(std::nanf("")));
  EXPECT_FALSE(fc::projectorCorner(empty, empty, {200, 200}).has_value());
  EXPECT_THROW(fc::projectorCorner(col, cv::Mat(400, 400, CV_8UC1), {200, 200}), facebooth::InvalidInputError);
  EXPECT_THROW(fc::projectorCorner(col, row(cv::Rect(0, 0, 100, 100)).clone(), {50, 50}), facebooth::InvalidInputError);
}

namespace {

// Analytic decoded maps of a board pose: for every camera pixel the board point it sees, and the
// projector pixel lighting that point (quantised to integers when quantise is set).
fc::ProcamView analyticView(const fc::DeviceModel& cam, const fc::DeviceModel& proj, const fc::BoardPose& pose,
                            bool quantise) {
  fc::ProcamView v;
  v.cameraCorners = fc::projectBoard(cam, pose, fc::boardCorners(kBoard));
  v.projectorCol.create(cam.height, cam.width, CV_32FC1);
  v.projectorRow.create(cam.height, cam.width, CV_32FC1);
  std::vector<cv::Point2f> px;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) px.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> norm;
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.dist.data()));
  cv::undistortPoints(px, norm, cv::Mat(toCv(cam.K)), dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
  // Board plane in the camera frame: n·x = d.
  const cv::Vec3d n = pose.R * cv::Vec3d(0, 0, 1);
  const double d = n.dot(pose.t);
  std::vector<cv::Point3f> hits(norm.size());
  for (std::size_t i = 0; i < norm.size(); ++i) {
    const cv::Vec3d ray(norm[i].x, norm[i].y, 1.0);
    hits[i] = cv::Point3f(cv::Vec3f(ray * (d / n.dot(ray))));
  }
  std::vector<cv::Point2f> pp;
  cv::Vec3d rvec;
  cv::Rodrigues(toCv(proj.R), rvec);
  const cv::Mat pdist(1, 5, CV_64F, const_cast<double*>(proj.dist.data()));
  cv::projectPoints(hits, rvec, cv::Vec3d(proj.t(0), proj.t(1), proj.t(2)), cv::Mat(toCv(proj.K)), pdist, pp);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      cv::Point2f p = pp[static_cast<std::size_t>(y * cam.width + x)];
      const bool inside = p.x >= -0.5f && p.y >= -0.5f && p.x < proj.width - 0.5f && p.y < proj.height - 0.5f;
      if (quantise) p = cv::Point2f(std::round(p.x), std::round(p.y));
      v.projectorCol.at<float>(y, x) = inside ? p.x : std::nanf("");
      v.projectorRow.at<float>(y, x) = inside ? p.y : std::nanf("");
    }
  return v;
}

}  // namespace

TEST(ProcamCalibration, RecoversCameraProjectorAndPoseFromAnalyticMaps) {
  // A small camera (keeps the maps cheap) and a projector 120 mm to the right, turned 16° inwards.
  const auto cam = device("cam", 640, 512, 1200, 322.4, 251.3, {-0.08, 0.06, 0.0, 0.0, 0.0});
  auto proj = device("projector", 512, 384, 800, 260.2, 230.1, {-0.03, 0.01, 0.0, 0.0, 0.0});
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.02, 16.0 * std::numbers::pi / 180.0, 0.01), R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) proj.R(i, j) = R(i, j);
  proj.t = -proj.R * Eigen::Vector3d(120, -10, 0);

  std::vector<fc::ProcamView> views;
  for (const auto& pose : boardPoses()) views.push_back(analyticView(cam, proj, pose, true));
  fc::ProcamParams params;
  params.camera.fixK3 = true;
  params.projector.fixK3 = true;
  params.homography.windowHalfPx = 12;
  params.homography.minValidPixels = 100;
  const auto cal = fc::calibrateProcam(views, kBoard, {640, 512}, {512, 384}, "cam", params);

  EXPECT_GE(cal.stereoViews.size(), 5u);
  EXPECT_LT(cal.cameraReport.rms, 0.01);
  EXPECT_LT(cal.projectorReport.rms, 0.1) << "projector corners from integer codes";
  EXPECT_NEAR(cal.camera.K(0, 0), cam.K(0, 0), 1e-3 * cam.K(0, 0));
  EXPECT_NEAR(cal.projector.K(0, 0), proj.K(0, 0), 3e-3 * proj.K(0, 0));
  EXPECT_NEAR(cal.projector.K(1, 1), proj.K(1, 1), 3e-3 * proj.K(1, 1));
  EXPECT_NEAR(cal.projector.K(0, 2), proj.K(0, 2), 1.5);
  EXPECT_NEAR(cal.projector.K(1, 2), proj.K(1, 2), 1.5);
  EXPECT_LT((cal.projector.t - proj.t).norm(), 0.5) << "t " << cal.projector.t.transpose();
  const double angle = Eigen::AngleAxisd(cal.projector.R * proj.R.transpose()).angle() * 180.0 / std::numbers::pi;
  EXPECT_LT(angle, 0.05);
  EXPECT_TRUE(cal.camera.R.isIdentity());
  std::printf("analytic procam: camera RMS %.4f px, projector RMS %.4f px, |dt| %.4f mm, dR %.4f deg\n",
              cal.cameraReport.rms, cal.projectorReport.rms, (cal.projector.t - proj.t).norm(), angle);

  // Bad input: too few views, a view with a missing corner, maps of the wrong size.
  EXPECT_THROW(fc::calibrateProcam(std::span(views).first(2), kBoard, {640, 512}, {512, 384}, "cam", params),
               facebooth::InvalidInputError);
  auto bad = views;
  bad[1].cameraCorners.pop_back();
  EXPECT_THROW(fc::calibrateProcam(bad, kBoard, {640, 512}, {512, 384}, "cam", params), facebooth::InvalidInputError);
  bad = views;
  bad[0].projectorRow = bad[0].projectorRow(cv::Rect(0, 0, 100, 100)).clone();
  EXPECT_THROW(fc::calibrateProcam(bad, kBoard, {640, 512}, {512, 384}, "cam", params), facebooth::InvalidInputError);
  bad = views;
  for (auto& v : bad) v.projectorCol.setTo(std::nanf(""));
  EXPECT_THROW(fc::calibrateProcam(bad, kBoard, {640, 512}, {512, 384}, "cam", params), facebooth::InvalidInputError);
}

TEST(ProcamCalibration, AssemblesTheRigInTheCentreCameraFrame) {
  // Three cameras and a projector in a known rig; each per-camera result holds the projector's
  // pose relative to that camera, as calibrateProcam returns it.
  fc::Rig truth;
  truth.projector = device("projector", 1280, 800, 1750, 640, 400, {});
  for (const char* n : {"left", "centre", "right"}) truth.cameras.push_back(device(n, 1456, 1088, 2300, 728, 544, {}));
  auto pose = [](double ay, const Eigen::Vector3d& centre, fc::DeviceModel& d) {
    d.R = Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()).toRotationMatrix();
    d.t = -d.R * centre;
  };
  pose(0.6, {-280, 0, 90}, truth.cameras[0]);
  pose(-0.6, {280, 0, 90}, truth.cameras[2]);
  pose(-0.2, {100, -20, 0}, truth.projector);
  std::vector<fc::ProcamCalibration> perCamera(3);
  for (int i = 0; i < 3; ++i) {
    const auto& c = truth.cameras[i];
    perCamera[i].camera = c;
    perCamera[i].camera.R.setIdentity();
    perCamera[i].camera.t.setZero();
    perCamera[i].projector = truth.projector;
    // x_proj = R_p·x_rig + t_p, x_rig = R_cᵀ·(x_cam - t_c)
    perCamera[i].projector.R = truth.projector.R * c.R.transpose();
    perCamera[i].projector.t = truth.projector.t - perCamera[i].projector.R * c.t;
  }
  const fc::Rig rig = fc::assembleRig(perCamera);
  ASSERT_EQ(rig.cameras.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((rig.cameras[i].R - truth.cameras[i].R).norm(), 1e-12) << i;
    EXPECT_LT((rig.cameras[i].t - truth.cameras[i].t).norm(), 1e-9) << i;
    EXPECT_EQ(rig.cameras[i].name, truth.cameras[i].name);
  }
  EXPECT_LT((rig.projector.R - truth.projector.R).norm(), 1e-12);
  EXPECT_LT((rig.projector.t - truth.projector.t).norm(), 1e-9);
  EXPECT_THROW(fc::assembleRig(std::span(perCamera).first(2)), facebooth::InvalidInputError);
  perCamera[2].projector.width = 1024;
  EXPECT_THROW(fc::assembleRig(perCamera), facebooth::InvalidInputError);
}
