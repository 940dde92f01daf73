// Rig model: lens model against OpenCV, pixel->ray->pixel round trips, rig.json round trip and errors.
#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace fc = facebooth::calib;

namespace {

fc::DeviceModel camera(const std::string& name, double k1, const Eigen::Matrix3d& R, const Eigen::Vector3d& centre) {
  fc::DeviceModel d;
  d.name = name;
  d.width = 1456;
  d.height = 1088;
  d.K << 2318.8, 0.0, 731.3, 0.0, 2319.4, 540.2, 0.0, 0.0, 1.0;
  d.dist = {k1, 0.12, 0.0006, -0.0004, -0.03};
  d.R = R;
  d.t = -R * centre;
  return d;
}

fc::Rig testRig() {
  fc::Rig rig;
  rig.projector.name = "projector";
  rig.projector.width = 1280;
  rig.projector.height = 800;
  rig.projector.K << 2000.0, 0.0, 640.0, 0.0, 2000.0, 380.0, 0.0, 0.0, 1.0;
  rig.projector.dist = {-0.04, 0.02, 0.0, 0.0, 0.0};
  rig.projector.R = Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.projector.t = -rig.projector.R * Eigen::Vector3d(100.0, 0.0, 0.0);
  const Eigen::Matrix3d Rl = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.cameras.push_back(camera("left", -0.11, Rl, Eigen::Vector3d(-287.0, 0.0, 90.0)));
  rig.cameras.push_back(camera("centre", -0.10, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()));
  rig.cameras.push_back(camera("right", -0.12, Rl.transpose(), Eigen::Vector3d(287.0, 0.0, 90.0)));
  return rig;
}

std::filesystem::path tempFile(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("facebooth_calib_" + name);
}

std::string expectFileError(const std::string& text) {
  try {
    fc::parseRig(text, "rig.json");
  } catch (const facebooth::FileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no FileError for:\n" << text;
  return {};
}

}  // namespace

TEST(LensModel, ProjectionMatchesOpenCV) {
  const fc::Rig rig = testRig();
  for (const fc::DeviceModel& d : {rig.projector, rig.cameras[0], rig.cameras[2]}) {
    // Points the device sees, over its whole image, at 420..580 mm.
    std::vector<cv::Point3d> pts;
    for (int i = 0; i <= 10; ++i)
      for (int j = 0; j <= 10; ++j) {
        const Eigen::Vector3d dirDev = Eigen::Vector3d((i - 5) * 0.06, (j - 5) * 0.045, 1.0).normalized();
        const Eigen::Vector3d p = fc::deviceCentre(d) + (420.0 + 16.0 * i) * (d.R.transpose() * dirDev);
        pts.emplace_back(p.x(), p.y(), p.z());
      }
    cv::Mat rvec, tvec(3, 1, CV_64F), K(3, 3, CV_64F), dist(1, 5, CV_64F);
    cv::Mat Rm(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        Rm.at<double>(r, c) = d.R(r, c);
        K.at<double>(r, c) = d.K(r, c);
      }
    for (int i = 0; i < 3; ++i) tvec.at<double>(i) = d.t(i);
    for (int i = 0; i < 5; ++i) dist.at<double>(i) = d.dist[static_cast<std::size_t>(i)];
    cv::Rodrigues(Rm, rvec);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(pts, rvec, tvec, K, dist, expected);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d p = fc::project(d, Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z));
      EXPECT_NEAR(p.x(), expected[i].x, 1e-8) << d.name;
      EXPECT_NEAR(p.y(), expected[i].y, 1e-8) << d.name;
    }
  }
}

TEST(LensModel, PixelRayPixelRoundTripOverWholeImage) {
  const fc::Rig rig = testRig();
  std::vector<fc::DeviceModel> devices = rig.cameras;
  devices.push_back(rig.projector);
  for (const fc::DeviceModel& d : devices) {
    double worst = 0.0;
    for (int v = 0; v <= 40; ++v)
      for (int u = 0; u <= 40; ++u) {
        // A grid including the extreme corners (-0.5 .. size-0.5 = pixel borders).
        const Eigen::Vector2d px(-0.5 + u * d.width / 40.0, -0.5 + v * d.height / 40.0);
        const fc::Ray ray = fc::pixelRay(d, px);
        EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-12);
        EXPECT_LT((ray.origin - fc::deviceCentre(d)).norm(), 1e-9);
        const Eigen::Vector2d back = fc::project(d, ray.origin + 537.0 * ray.direction);
        worst = std::max(worst, (back - px).norm());
      }
    EXPECT_LT(worst, 1e-6) << d.name;
  }
}

TEST(LensModel, UndistortInvertsDistortAndMatchesOpenCV) {
  const fc::DeviceModel d = testRig().cameras[0];
  cv::Mat K(3, 3, CV_64F), dist(1, 5, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = d.K(r, c);
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = d.dist[static_cast<std::size_t>(i)];
  std::vector<cv::Point2d> px{{0, 0}, {1455, 1087}, {700, 500}, {1455, 0}};
  std::vector<cv::Point2d> cvUndist;
  cv::undistortPoints(px, cvUndist, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  for (std::size_t i = 0; i < px.size(); ++i) {
    const fc::Ray ray = fc::pixelRay(d, Eigen::Vector2d(px[i].x, px[i].y));
    const Eigen::Vector3d q = d.R * ray.direction;
    EXPECT_NEAR(q.x() / q.z(), cvUndist[i].x, 1e-7);
    EXPECT_NEAR(q.y() / q.z(), cvUndist[i].y, 1e-7);
  }
}

TEST(LensModel, BehindTheDeviceIsAnError) {
  const fc::DeviceModel d = testRig().cameras[1];
  EXPECT_THROW(fc::project(d, Eigen::Vector3d(0, 0, -10)), facebooth::InvalidInputError);
}

TEST(LensModel, CentreAndAxis) {
  const fc::Rig rig = testRig();
  EXPECT_LT((fc::deviceCentre(rig.projector) - Eigen::Vector3d(100, 0, 0)).norm(), 1e-12);
  EXPECT_LT((fc::deviceCentre(rig.cameras[0]) - Eigen::Vector3d(-287, 0, 90)).norm(), 1e-12);
  EXPECT_LT((fc::opticalAxis(rig.cameras[1]) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  // The principal point's ray is the optical axis for an undistorted centre.
  const fc::Ray ray = fc::pixelRay(rig.cameras[1], Eigen::Vector2d(731.3, 540.2));
  EXPECT_LT((ray.direction - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(RigFile, WriteReadRoundTripIsExact) {
  const fc::Rig rig = testRig();
  const auto file = tempFile("roundtrip.json");
  fc::writeRig(rig, file);
  const fc::Rig back = fc::readRig(file);
  std::filesystem::remove(file);
  ASSERT_EQ(back.cameras.size(), 3u);
  auto same = [](const fc::DeviceModel& a, const fc::DeviceModel& b) {
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.K, b.K);
    EXPECT_EQ(a.dist, b.dist);
    EXPECT_EQ(a.R, b.R);
    EXPECT_EQ(a.t, b.t);
  };
  same(rig.projector, back.projector);
  for (int i = 0; i < 3; ++i) same(rig.cameras[static_cast<std::size_t>(i)], back.cameras[static_cast<std::size_t>(i)]);
}

TEST(RigFile, ErrorsNameFileAndKey) {
  const std::string good = fc::formatRig(testRig());
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    s.replace(pos, from.size(), to);
    return s;
  };
  std::string msg = expectFileError(replaced("\"units\": \"mm\"", "\"units\": \"m\""));
  EXPECT_NE(msg.find("rig.json: units"), std::string::npos) << msg;

  msg = expectFileError(replaced("\"width\"", "\"widht\""));
  EXPECT_NE(msg.find("rig.json: cameras[0].width: missing key"), std::string::npos) << msg;

  msg = expectFileError(replaced("\"dist\": [", "\"dist\": [1.0, "));
  EXPECT_NE(msg.find("cameras[0].dist: expected 5 numbers, found 6"), std::string::npos) << msg;

  // A rotation scaled by 1.01 is not orthonormal.
  fc::Rig bad = testRig();
  bad.cameras[2].R *= 1.01;
  msg = expectFileError(fc::formatRig(bad));
  EXPECT_NE(msg.find("cameras[2].R: not orthonormal"), std::string::npos) << msg;

  msg = expectFileError("{\"units\": \"mm\", ");
  EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;

  bad = testRig();
  bad.cameras.pop_back();
  msg = expectFileError(fc::formatRig(bad));
  EXPECT_NE(msg.find("expected 3 cameras"), std::string::npos) << msg;

  bad = testRig();
  bad.cameras[1].t = Eigen::Vector3d(5, 0, 0);
  msg = expectFileError(fc::formatRig(bad));
  EXPECT_NE(msg.find("identity pose"), std::string::npos) << msg;

  EXPECT_THROW(fc::readRig(tempFile("does_not_exist.json")), facebooth::FileError);
}
