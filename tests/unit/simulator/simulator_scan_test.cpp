// The simulator on the real shared scans: front detection and seat placement on every scan, and a
// full capture (3 cameras × 40 frames) of fran's 224k-triangle head.
#include "facebooth/core/error.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"
#include "scan_reader.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <thread>

namespace fs = facebooth::sim;
namespace ft = facebooth::test;
using facebooth::Mesh;

namespace {

const std::filesystem::path kScans = std::filesystem::path(FACEBOOTH_DATA_DIR) / "scans";

struct Scan {
  std::string name;
  Mesh mesh;  // mm, y-up
  Eigen::Vector3d expectedFront;
};

// fran: SOURCE.txt gives x = r·sin θ, z = -r·cos θ with θ = (lg - 180)·0.012272; the face's
// midline in the registered texture is at row ≈ 266 = 511 - lg, i.e. lg ≈ 245. That is where the
// midline SITS around the scanner axis, not where the face LOOKS (the head is off the axis), so the
// detection is only expected within 15° of it; the mirror-symmetry check below is the sharp test.
Eigen::Vector3d franFront() {
  const double theta = (245 - 180) * 12272e-6;
  return {std::sin(theta), 0.0, -std::cos(theta)};
}

const std::vector<Scan>& scans() {
  static const std::vector<Scan> all = [] {
    std::vector<Scan> s;
    s.push_back({"fran",
                 ft::readFranPly(kScans / "fran/DERIVED_fran_head_360.ply", kScans / "fran/fran_texture_512.png"),
                 franFront()});
    s.push_back({"lee", ft::readObj(kScans / "lee_perry_smith/LeePerrySmith.obj", 55.0), Eigen::Vector3d::UnitZ()});
    s.push_back(
        {"ict", ft::readObj(kScans / "ict_facekit_neutral/generic_neutral_mesh.obj", 10.0), Eigen::Vector3d::UnitZ()});
    s.push_back({"mediapipe", ft::readObj(kScans / "mediapipe_canonical/canonical_face_model.obj", 10.0),
                 Eigen::Vector3d::UnitZ()});
    return s;
  }();
  return all;
}

}  // namespace

TEST(Placement, AutoFrontOnEveryScan) {
  for (const Scan& s : scans()) {
    double conf = 0;
    const Eigen::Vector3d f = fs::detectFront(s.mesh, &conf);
    const double angle = std::acos(std::clamp(f.dot(s.expectedFront), -1.0, 1.0)) * 180 / std::numbers::pi;
    const facebooth::Aabb b = facebooth::bounds(s.mesh);
    const Eigen::Vector3d tip = fs::noseTip(s.mesh, f);
    std::printf(
        "%-10s front (%.3f %.3f %.3f) off by %.1f deg, confidence %.2f, bbox %.0f x %.0f x %.0f, tip at %.2f of "
        "height\n",
        s.name.c_str(), f.x(), f.y(), f.z(), angle, conf, b.extent().x(), b.extent().y(), b.extent().z(),
        (tip.y() - b.min.y()) / b.extent().y());
    EXPECT_LT(angle, s.name == "fran" ? 15.0 : 1.0) << s.name;
  }
}

TEST(Placement, NoseTipAtTheSeatFacingTheCameras) {
  for (const Scan& s : scans()) {
    fs::PlacementReport report;
    fs::SeatParams seat;
    const Mesh placed = fs::placeAtSeat(s.mesh, seat, &report);
    // The nose tip is at the seat point and is the vertex nearest the cameras (smallest z) in the
    // face's height band.
    const Eigen::Vector3d tip = report.R * report.noseTipInMesh + report.t;
    EXPECT_LT((tip - Eigen::Vector3d(0, 0, seat.seatDistanceMm)).norm(), 1e-9) << s.name;
    EXPECT_NEAR(placed.V.col(2).minCoeff(), seat.seatDistanceMm, 40.0) << s.name;
    // y-up became y-down: the top of the head has the smallest rig y.
    const facebooth::Aabb b = facebooth::bounds(placed);
    EXPECT_LT(b.min.y(), tip.y() - 50.0) << s.name;
    EXPECT_NEAR((report.R.transpose() * report.R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(report.R.determinant(), 1.0, 1e-12);
    // A frontal head is about as wide left and right of its nose tip (at the nose's height).
    double left = 0, right = 0;
    for (Eigen::Index i = 0; i < placed.V.rows(); ++i)
      if (std::abs(placed.V(i, 1) - tip.y()) < 15.0 && placed.V(i, 2) < tip.z() + 60.0) {
        left = std::min(left, placed.V(i, 0) - tip.x());
        right = std::max(right, placed.V(i, 0) - tip.x());
      }
    std::printf("%-10s face half-widths at the nose (within 60 mm depth): left %.1f right %.1f mm\n", s.name.c_str(),
                -left, right);
    EXPECT_NEAR(-left, right, 0.08 * right) << s.name << ": the placed face is not frontal";
  }
}

// A patient sitting off centre (`simulate --offset`): the nose tip goes to the offset point, the head keeps the
// orientation it has on the axis (only translated), and a non-finite offset is refused.
TEST(Placement, AnOffsetMovesTheHeadWithoutTurningIt) {
  const Scan& s = scans()[1];
  fs::PlacementReport onAxis, off;
  (void)fs::placeAtSeat(s.mesh, fs::SeatParams{}, &onAxis);
  fs::SeatParams seat;
  seat.offsetMm = Eigen::Vector2d(40.0, -30.0);
  seat.seatDistanceMm = 460.0;
  (void)fs::placeAtSeat(s.mesh, seat, &off);
  const Eigen::Vector3d tip = off.R * off.noseTipInMesh + off.t;
  EXPECT_LT((tip - Eigen::Vector3d(40.0, -30.0, 460.0)).norm(), 1e-9);
  EXPECT_LT((off.R - onAxis.R).norm(), 1e-12);
  seat.offsetMm.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)fs::placeAtSeat(s.mesh, seat), facebooth::InvalidInputError);
}

TEST(Placement, FrontOverrideAndParsing) {
  EXPECT_EQ(fs::parseFrontAxis("-x"), fs::FrontAxis::MinusX);
  EXPECT_THROW(fs::parseFrontAxis("front"), facebooth::InvalidInputError);
  fs::SeatParams seat;
  seat.front = fs::FrontAxis::PlusZ;
  fs::PlacementReport report;
  (void)fs::placeAtSeat(scans()[1].mesh, seat, &report);
  EXPECT_EQ(report.frontInMesh, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(report.method, "override +z");
}

// The brief's performance case: fran's 224k-triangle head, 3 cameras × 40 frames at 1456×1088 at
// the default SimParams, the cameras rendered in parallel as the capture layer does. Logs times
// (no timed assertion) and checks the frames are plausible.
TEST(FranCapture, ThreeCamerasFortyFrames) {
  const Mesh placed = fs::placeAtSeat(scans()[0].mesh, fs::SeatParams{});
  const auto t0 = std::chrono::steady_clock::now();
  const fs::BoothRenderer renderer(fs::defaultRig(), placed, fs::SimParams{});
  cv::Mat white(800, 1280, CV_8UC1, cv::Scalar(255));
  std::vector<cv::Mat> stripes;
  for (int k = 0; k < 40; ++k) {
    cv::Mat p(800, 1280, CV_8UC1);
    const int period = 8 << (k % 6);
    for (int x = 0; x < 1280; ++x) p.col(x).setTo(((x + k) / period) % 2 ? 255 : 0);
    stripes.push_back(p);
  }
  std::vector<std::vector<cv::Mat>> frames(3);
  std::vector<double> prepareSeconds(3);
  std::vector<std::thread> threads;
  for (int c = 0; c < 3; ++c)
    threads.emplace_back([&, c] {
      const auto a = std::chrono::steady_clock::now();
      renderer.prepare(c);
      prepareSeconds[static_cast<std::size_t>(c)] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
      for (int k = 0; k < 40; ++k)
        frames[static_cast<std::size_t>(c)].push_back(
            renderer.renderPattern(c, stripes[static_cast<std::size_t>(k)], k));
    });
  for (auto& t : threads) t.join();
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("fran 224k tris: 3 cameras x 40 frames in %.1f s (geometry precompute %.1f / %.1f / %.1f s)\n", total,
              prepareSeconds[0], prepareSeconds[1], prepareSeconds[2]);
  const fs::GroundTruth gt = renderer.groundTruth(1);
  const cv::Mat lit = renderer.renderPattern(1, white, 99);
  int onFace = 0, saturated = 0;
  std::vector<int> values;
  for (int y = 0; y < lit.rows; ++y)
    for (int x = 0; x < lit.cols; ++x)
      if (gt.onMesh.at<std::uint8_t>(y, x) && !std::isnan(gt.projectorPixel.at<cv::Vec2f>(y, x)[0])) {
        ++onFace;
        values.push_back(lit.at<std::uint8_t>(y, x));
        if (lit.at<std::uint8_t>(y, x) == 255) ++saturated;
      }
  ASSERT_GT(onFace, 200000) << "the face should fill a good part of the centre image";
  std::sort(values.begin(), values.end());
  const int p99 = values[values.size() * 99 / 100], p50 = values[values.size() / 2];
  std::printf("centre camera, projector white: %d lit face pixels, median %d, 99th percentile %d, %.2f %% saturated\n",
              onFace, p50, p99, 100.0 * saturated / onFace);
  // The face scan's metering (SimParams::patternExposureTarget 1.76): the 99th percentile at 1.76× full scale, so
  // the brightest skin clips under white (the decoder reads it from the unclipped phase steps) and the darkest gets
  // twice the signal of a clip-free exposure.
  EXPECT_LT(saturated, onFace / 8) << "only the brightest skin should clip";
  EXPECT_GT(saturated, onFace / 200) << "the brightest skin should clip";
  EXPECT_EQ(p99, 255);
  EXPECT_GT(p50, 50);
  std::printf("exposures (e-/white): pattern %.0f %.0f %.0f, texture %.0f %.0f %.0f\n",
              renderer.patternExposureElectrons(0), renderer.patternExposureElectrons(1),
              renderer.patternExposureElectrons(2), renderer.textureExposureElectrons(0),
              renderer.textureExposureElectrons(1), renderer.textureExposureElectrons(2));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(frames[static_cast<std::size_t>(c)].size(), 40u);
  if (const char* dump = std::getenv("FACEBOOTH_SIM_DUMP")) {
    for (int c = 0; c < 3; ++c) {
      cv::imwrite(std::string(dump) + "/fran_white_" + std::to_string(c) + ".png", renderer.renderPattern(c, white, 0));
      cv::imwrite(std::string(dump) + "/fran_stripes_" + std::to_string(c) + ".png",
                  frames[static_cast<std::size_t>(c)][3]);
      cv::Mat rgb = renderer.renderTexture(c, 0), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::imwrite(std::string(dump) + "/fran_texture_" + std::to_string(c) + ".png", bgr);
    }
  }
}

// A z-up export of each shared scan (the y-up scan turned so that its top is +z and its face looks -y, as many
// scanner and CAD exports are) reads upright again with UpAxis::Auto, and the y-up file stays as it is.
TEST(Placement, AutoUpReadsZUpExportsUpright) {
  const Eigen::Matrix3d toYUp = fs::rotationToYUp(fs::UpAxis::PlusZ);
  for (const Scan& s : scans()) {
    Mesh zUp = s.mesh;
    facebooth::transform(zUp, toYUp.transpose(), Eigen::Vector3d::Zero());
    for (const bool isZUp : {false, true}) {
      const Mesh& file = isZUp ? zUp : s.mesh;
      auto readTurned = [&](const Eigen::Matrix3d& R) {
        Mesh m = file;
        facebooth::transform(m, R, Eigen::Vector3d::Zero());
        return m;
      };
      const fs::UpChoice up = fs::chooseUpAxis(fs::UpAxis::Auto, fs::FrontAxis::Auto, readTurned);
      std::printf("%-10s %s file: chose %s, %s\n", s.name.c_str(), isZUp ? "z-up" : "y-up",
                  std::string(fs::upAxisName(up.axis)).c_str(), up.method.c_str());
      EXPECT_EQ(up.axis, isZUp ? fs::UpAxis::PlusZ : fs::UpAxis::PlusY) << s.name;
      const double right = isZUp ? up.asymmetryPlusZMm : up.asymmetryPlusYMm;
      const double wrong = isZUp ? up.asymmetryPlusYMm : up.asymmetryPlusZMm;
      EXPECT_LT(right, 3.0) << s.name;
      EXPECT_GT(wrong, 2.0 * std::max(right, 1.0)) << s.name;  // upright 0.0-2.4 mm, a quarter turn off 5.9-6.8 mm
    }
  }
}

TEST(Placement, UpAxisParsingAndItsRotations) {
  const std::vector<std::pair<fs::UpAxis, Eigen::Vector3d>> axes = {
      {fs::UpAxis::PlusY, Eigen::Vector3d::UnitY()}, {fs::UpAxis::MinusY, -Eigen::Vector3d::UnitY()},
      {fs::UpAxis::PlusZ, Eigen::Vector3d::UnitZ()}, {fs::UpAxis::MinusZ, -Eigen::Vector3d::UnitZ()},
      {fs::UpAxis::PlusX, Eigen::Vector3d::UnitX()}, {fs::UpAxis::MinusX, -Eigen::Vector3d::UnitX()}};
  for (const auto& [axis, v] : axes) {
    EXPECT_EQ(fs::parseUpAxis(fs::upAxisName(axis)), axis);
    const Eigen::Matrix3d R = fs::rotationToYUp(axis);
    EXPECT_TRUE((R * R.transpose()).isIdentity(1e-12)) << fs::upAxisName(axis);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << fs::upAxisName(axis);
    EXPECT_TRUE((R * v).isApprox(Eigen::Vector3d::UnitY(), 1e-12)) << fs::upAxisName(axis);
  }
  EXPECT_EQ(fs::parseUpAxis("auto"), fs::UpAxis::Auto);
  EXPECT_THROW((void)fs::parseUpAxis("up"), facebooth::InvalidInputError);
  EXPECT_THROW((void)fs::rotationToYUp(fs::UpAxis::Auto), facebooth::InvalidInputError);
  EXPECT_EQ(fs::parseFrontAxis("-y"), fs::FrontAxis::MinusY);
  EXPECT_EQ(fs::frontAxisOf(-Eigen::Vector3d::UnitY()), fs::FrontAxis::MinusY);
  EXPECT_EQ(fs::frontAxisOf(Eigen::Vector3d(1, 1, 0).normalized()), fs::FrontAxis::Auto);
}

TEST(Placement, TheFaceMustLookAcrossTheUpAxis) {
  const Mesh& lee = scans()[1].mesh;
  int reads = 0;
  auto readTurned = [&](const Eigen::Matrix3d& R) {
    ++reads;
    Mesh m = lee;
    facebooth::transform(m, R, Eigen::Vector3d::Zero());
    return m;
  };
  // An explicit up axis is taken without reading the scan; a front along it is refused.
  EXPECT_EQ(fs::chooseUpAxis(fs::UpAxis::MinusX, fs::FrontAxis::Auto, readTurned).axis, fs::UpAxis::MinusX);
  EXPECT_THROW((void)fs::chooseUpAxis(fs::UpAxis::PlusZ, fs::FrontAxis::MinusZ, readTurned),
               facebooth::InvalidInputError);
  EXPECT_EQ(reads, 0);
  // A front of -y leaves +z the only candidate of Auto: +y is not tried.
  const fs::UpChoice up = fs::chooseUpAxis(fs::UpAxis::Auto, fs::FrontAxis::MinusY, readTurned);
  EXPECT_EQ(up.axis, fs::UpAxis::PlusZ);
  EXPECT_TRUE(std::isnan(up.asymmetryPlusYMm));
  EXPECT_EQ(reads, 1);
  fs::SeatParams seat;
  seat.front = fs::FrontAxis::PlusY;
  EXPECT_THROW((void)fs::placeAtSeat(lee, seat), facebooth::InvalidInputError);
  // A flat sheet shows no nose either way up: the message names both options.
  Mesh sheet;
  sheet.V.resize(400, 3);
  sheet.F.resize(2 * 19 * 19, 3);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) sheet.V.row(i * 20 + j) << 10.0 * i, 10.0 * j, 0.0;
  for (int i = 0, f = 0; i < 19; ++i)
    for (int j = 0; j < 19; ++j) {
      sheet.F.row(f++) << i * 20 + j, (i + 1) * 20 + j, i * 20 + j + 1;
      sheet.F.row(f++) << (i + 1) * 20 + j, (i + 1) * 20 + j + 1, i * 20 + j + 1;
    }
  try {
    (void)fs::chooseUpAxis(fs::UpAxis::Auto, fs::FrontAxis::Auto, [&](const Eigen::Matrix3d& R) {
      Mesh m = sheet;
      facebooth::transform(m, R, Eigen::Vector3d::Zero());
      return m;
    });
    ADD_FAILURE() << "a flat sheet got an up axis";
  } catch (const facebooth::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("--up and --front"), std::string::npos) << e.what();
  }
}
