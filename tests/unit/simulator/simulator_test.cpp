// The simulated booth on analytic scenes: radiometry (plane, tilted plane, sphere), projector
// shadows, stripe geometry through the projector's lens model, noise statistics, determinism,
// gamma and defocus; plus the default rig and the SimParams file.
#include "facebooth/core/error.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/sim_params.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <thread>

namespace fs = facebooth::sim;
namespace fc = facebooth::calib;
using facebooth::Mesh;

namespace {

// A square plane (2 triangles) through centre with unit normal n (facing the side n points to).
Mesh plane(const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double half) {
  const Eigen::Vector3d a =
      (std::abs(n.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX()).cross(n).normalized();
  const Eigen::Vector3d b = n.cross(a);
  Mesh m;
  m.V.resize(4, 3);
  m.V.row(0) = (centre - half * a - half * b).transpose();
  m.V.row(1) = (centre + half * a - half * b).transpose();
  m.V.row(2) = (centre + half * a + half * b).transpose();
  m.V.row(3) = (centre - half * a + half * b).transpose();
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  m.N = n.transpose().replicate(4, 1);
  return m;
}

// An icosphere with exact radial normals.
Mesh sphere(const Eigen::Vector3d& c, double r, int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v{{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f{{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int ab = midpoint(tri[0], tri[1]), bc = midpoint(tri[1], tri[2]), ca = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], ab, ca});
      g.push_back({tri[1], bc, ab});
      g.push_back({tri[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f.swap(g);
  }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  m.N.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) {
    m.N.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
    m.V.row(static_cast<Eigen::Index>(i)) = (c + r * v[i]).transpose();
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
  return m;
}

Mesh merge(const Mesh& a, const Mesh& b) {
  Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.N.resize(a.N.rows() + b.N.rows(), 3);
  m.N << a.N, b.N;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

// Noise, blur, gamma, black level, vignetting and auto exposure off: the pure radiometry.
fs::SimParams analytic() {
  fs::SimParams p;
  p.shotNoise = false;
  p.readNoise = false;
  p.cameraBlur = false;
  p.projectorBlur = false;
  p.projectorGamma = 1.0;
  p.projectorBlackLevel = 0.0;
  p.vignetting = false;
  p.autoExposure = false;
  p.exposureElectrons = 8000.0;
  p.ambient = 0.05;
  p.backdropDistanceMm = 0.0;
  p.defaultAlbedo = Eigen::Vector3d::Constant(0.5);
  p.supersampling = 2;
  return p;
}

constexpr double kAlbedo = 0.5;

// The default rig with cameras binned by `factor` (same optics, factor× larger pixels): the
// radiometric tests do not need 1456×1088 and run 4× faster at half resolution.
fc::Rig binnedRig(int factor) {
  fc::Rig rig = fs::defaultRig();
  for (fc::DeviceModel& c : rig.cameras) {
    c.width /= factor;
    c.height /= factor;
    c.K(0, 0) /= factor;
    c.K(1, 1) /= factor;
    c.K(0, 2) = (c.K(0, 2) + 0.5) / factor - 0.5;
    c.K(1, 2) = (c.K(1, 2) + 0.5) / factor - 0.5;
  }
  return rig;
}

// DN the model promises for a surface point p with unit normal n lit by projector white:
// albedo·(cosθ_p·(d_ref/d)² + ambient)·exposure/fullWell·255.
double expectedDN(const fs::SimParams& prm, const fc::Rig& rig, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                  bool lit) {
  const Eigen::Vector3d pc = fc::deviceCentre(rig.projector);
  const double dref = (Eigen::Vector3d(0, 0, prm.seatDistanceMm) - pc).norm();
  const Eigen::Vector3d l = pc - p;
  const double d = l.norm();
  const double cosP = std::max(0.0, n.dot(l / d));
  const double I = kAlbedo * ((lit ? cosP * (dref / d) * (dref / d) : 0.0) + prm.ambient);
  return I * prm.exposureElectrons / prm.fullWellElectrons * (prm.bitDepth == 10 ? 1023.0 : 255.0);
}

cv::Mat uniformPattern(const fc::Rig& rig, int value) {
  return cv::Mat(rig.projector.height, rig.projector.width, CV_8UC1, cv::Scalar(value));
}

Eigen::Vector3d point(const fs::GroundTruth& gt, int y, int x) {
  const cv::Vec3f v = gt.pointRig.at<cv::Vec3f>(y, x);
  return {v[0], v[1], v[2]};
}

bool projectorInside(const fs::GroundTruth& gt, const fc::Rig& rig, int y, int x, double margin) {
  const cv::Vec2f q = gt.projectorPixel.at<cv::Vec2f>(y, x);
  return !std::isnan(q[0]) && q[0] > margin && q[1] > margin && q[0] < rig.projector.width - 1 - margin &&
         q[1] < rig.projector.height - 1 - margin;
}

// Checks a plane scene pixel by pixel against expectedDN; returns the number of pixels checked.
int checkPlane(const Eigen::Vector3d& normal) {
  const fc::Rig rig = binnedRig(2);
  const fs::SimParams prm = analytic();
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, 500), normal, 400), prm);
  const cv::Mat img = r.renderPattern(fc::kCentreCamera, uniformPattern(rig, 255), 0);
  const fs::GroundTruth gt = r.groundTruth(fc::kCentreCamera);
  int checked = 0;
  double worst = 0.0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      if (!projectorInside(gt, rig, y, x, 2.0)) continue;
      const double e = expectedDN(prm, rig, point(gt, y, x), normal, true);
      worst = std::max(worst, std::abs(img.at<std::uint8_t>(y, x) - e));
      ++checked;
    }
  EXPECT_LE(worst, 1.0) << "worst deviation from albedo·(E·cosθ/d² + ambient) in DN";
  return checked;
}

}  // namespace

TEST(DefaultRig, BoothGeometryAsSpecified) {
  const fc::Rig rig = fs::defaultRig();
  EXPECT_NO_THROW(fc::validate(rig));
  const Eigen::Vector3d seat(0, 0, 500);
  const Eigen::Vector3d pc = fc::deviceCentre(rig.projector);
  EXPECT_NEAR(pc.x(), 100.0, 1e-9);  // column baseline to the centre camera
  for (int c : {fc::kLeftCamera, fc::kRightCamera}) {
    const Eigen::Vector3d cc = fc::deviceCentre(rig.cameras[static_cast<std::size_t>(c)]);
    const double angle = std::acos((cc - seat).normalized().dot(-Eigen::Vector3d::UnitZ())) * 180 / std::numbers::pi;
    EXPECT_GE(angle, 30.0);
    EXPECT_LE(angle, 40.0);
  }
  EXPECT_LT(fc::deviceCentre(rig.cameras[0]).x(), 0.0) << "left camera at negative x";
  for (const fc::DeviceModel& d : rig.cameras) {
    EXPECT_EQ(d.width, 1456);
    EXPECT_EQ(d.height, 1088);
    EXPECT_LT(d.dist[0], -0.05);
    const Eigen::Vector2d px = fc::project(d, seat);
    EXPECT_NEAR(px.x(), d.width / 2.0, 30.0) << d.name << " aims at the seat";
    EXPECT_NEAR(px.y(), d.height / 2.0, 30.0) << d.name;
  }
  // Pixel footprints at the seat: projector / camera must not be an integer ratio.
  const double cam = 500.0 / rig.cameras[1].K(0, 0);
  const double proj = (seat - pc).norm() / rig.projector.K(0, 0);
  const double ratio = proj / cam;
  EXPECT_GT(std::abs(ratio - std::round(ratio)), 0.2) << ratio;
}

TEST(Radiometry, PlaneFacingTheProjector) {
  const Eigen::Vector3d n = (fc::deviceCentre(fs::defaultRig().projector) - Eigen::Vector3d(0, 0, 500)).normalized();
  EXPECT_GT(checkPlane(n), 50000);
}

TEST(Radiometry, TiltedPlaneFollowsCosine) {
  const Eigen::Vector3d toProj =
      (fc::deviceCentre(fs::defaultRig().projector) - Eigen::Vector3d(0, 0, 500)).normalized();
  const Eigen::Vector3d n = Eigen::AngleAxisd(50.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()) * toProj;
  EXPECT_GT(checkPlane(n.normalized()), 30000);
}

TEST(Radiometry, SphereShadingFollowsIncidence) {
  const fc::Rig rig = binnedRig(2);
  const fs::SimParams prm = analytic();
  const Eigen::Vector3d c(0, 0, 520);
  const fs::BoothRenderer r(rig, sphere(c, 60.0, 5), prm);
  // The left camera sees both the lit side and the side turned away from the projector.
  const fc::DeviceModel& cam = rig.cameras[fc::kLeftCamera];
  const cv::Mat img = r.renderPattern(fc::kLeftCamera, uniformPattern(rig, 255), 0);
  const fs::GroundTruth gt = r.groundTruth(fc::kLeftCamera);
  const Eigen::Vector3d pc = fc::deviceCentre(rig.projector);
  int checked = 0, shadedSide = 0;
  double worst = 0.0;
  for (int y = 2; y < img.rows - 2; ++y)
    for (int x = 2; x < img.cols - 2; ++x) {
      if (!gt.onMesh.at<std::uint8_t>(y, x)) continue;
      const Eigen::Vector3d p = point(gt, y, x);
      const Eigen::Vector3d n = (p - c).normalized();
      if (n.dot((fc::deviceCentre(cam) - p).normalized()) < 0.3)
        continue;  // near the silhouette a pixel straddles the edge
      const double cosP = n.dot((pc - p).normalized());
      if (cosP < 0.1 && cosP > -0.05) continue;  // the terminator (faceting)
      const double e = expectedDN(prm, rig, p, n, cosP > 0);
      worst = std::max(worst, std::abs(img.at<std::uint8_t>(y, x) - e));
      ++checked;
      if (cosP < 0) ++shadedSide;
    }
  EXPECT_GT(checked, 20000);
  EXPECT_GT(shadedSide, 100) << "the side turned away from the projector gets only ambient";
  EXPECT_LE(worst, 1.0);
}

TEST(Radiometry, SmallSphereCastsThePredictedShadow) {
  const fc::Rig rig = binnedRig(2);
  const fs::SimParams prm = analytic();
  const Eigen::Vector3d c(25, 0, 430);
  const double radius = 15.0;
  const Eigen::Vector3d wallN(0, 0, -1);
  const fs::BoothRenderer r(rig, merge(plane(Eigen::Vector3d(0, 0, 560), wallN, 300), sphere(c, radius, 4)), prm);
  const cv::Mat img = r.renderPattern(fc::kCentreCamera, uniformPattern(rig, 255), 0);
  const fs::GroundTruth gt = r.groundTruth(fc::kCentreCamera);
  const Eigen::Vector3d pc = fc::deviceCentre(rig.projector);
  // Pixels seeing the sphere, grown by 2 px (their neighbours mix sphere and wall samples).
  cv::Mat onSphere(img.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (point(gt, y, x).z() < 555.0) onSphere.at<std::uint8_t>(y, x) = 255;
  cv::dilate(onSphere, onSphere, cv::Mat::ones(3, 3, CV_8UC1));
  int inShadow = 0, lit = 0, wrong = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const Eigen::Vector3d p = point(gt, y, x);
      if (std::isnan(p.z()) || onSphere.at<std::uint8_t>(y, x)) continue;  // only the wall
      const cv::Vec2f q = gt.projectorPixel.at<cv::Vec2f>(y, x);
      // Distance from the sphere's centre to the segment wall point -> projector.
      const Eigen::Vector3d d = (pc - p).normalized();
      const double s = std::clamp((c - p).dot(d), 0.0, (pc - p).norm());
      const double dist = (p + s * d - c).norm();
      const double v = img.at<std::uint8_t>(y, x);
      if (dist < radius - 0.6) {
        ++inShadow;
        if (std::abs(v - expectedDN(prm, rig, p, wallN, false)) > 1.0 || !std::isnan(q[0])) ++wrong;
      } else if (dist > radius + 0.6 && projectorInside(gt, rig, y, x, 2.0)) {
        ++lit;
        if (std::abs(v - expectedDN(prm, rig, p, wallN, true)) > 1.0) ++wrong;
      }
    }
  EXPECT_GT(inShadow, 500) << "the shadow must be visible to the centre camera";
  EXPECT_GT(lit, 25000);
  EXPECT_EQ(wrong, 0);
}

TEST(ProjectorModel, StripesLandWhereTheRigProjects) {
  const fc::Rig rig = fs::defaultRig();
  fs::SimParams prm = analytic();
  prm.supersampling = 3;
  prm.bitDepth = 10;
  const Eigen::Vector3d n(0, 0, -1);
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, 500), n, 400), prm);
  constexpr int kHalfPeriod = 10;  // projector px
  cv::Mat pattern(rig.projector.height, rig.projector.width, CV_8UC1);
  for (int x = 0; x < pattern.cols; ++x) pattern.col(x).setTo((x / kHalfPeriod) % 2 ? 0 : 255);
  const cv::Mat img = r.renderPattern(fc::kCentreCamera, pattern, 0);
  const fs::GroundTruth gt = r.groundTruth(fc::kCentreCamera);
  fc::DeviceModel pinhole = rig.projector;
  pinhole.dist = {0, 0, 0, 0, 0};
  double worst = 0.0, distortionEffect = 0.0;
  int edges = 0;
  for (int y = 40; y < img.rows - 40; y += 37) {
    for (int x = 4; x + 6 < img.cols; ++x) {
      if (!projectorInside(gt, rig, y, x, 3.0) || !projectorInside(gt, rig, y, x + 1, 3.0)) continue;
      // Predicted: the camera column where the projected column crosses an edge k·P - 0.5.
      const double u0 = fc::project(rig.projector, point(gt, y, x)).x();
      const double u1 = fc::project(rig.projector, point(gt, y, x + 1)).x();
      const double edge = std::floor((std::max(u0, u1) + 0.5) / kHalfPeriod) * kHalfPeriod - 0.5;
      if (!((u0 - edge) * (u1 - edge) < 0)) continue;
      const double predicted = x + (edge - u0) / (u1 - u0);
      // Measured: where the 10-bit profile crosses the middle between lit and ambient levels.
      const Eigen::Vector3d p = point(gt, y, x);
      const double mid = 0.5 * (expectedDN(prm, rig, p, n, true) + expectedDN(prm, rig, p, n, false));
      double measured = std::nan("");
      for (int k = x - 3; k <= x + 3; ++k) {
        const double a = img.at<std::uint16_t>(y, k), b = img.at<std::uint16_t>(y, k + 1);
        if ((a - mid) * (b - mid) <= 0 && a != b) measured = k + (mid - a) / (b - a);
      }
      ASSERT_FALSE(std::isnan(measured)) << "no crossing near x=" << x << " y=" << y;
      worst = std::max(worst, std::abs(measured - predicted));
      const double v0 = fc::project(pinhole, p).x();
      distortionEffect = std::max(distortionEffect, std::abs(v0 - u0) * (1.0 / std::abs(u1 - u0)));
      ++edges;
    }
  }
  EXPECT_GT(edges, 500);
  std::printf("stripe edges: %d checked, worst %.3f camera px from the rig's prediction\n", edges, worst);
  EXPECT_LT(worst, 0.25) << "camera px between rendered and predicted stripe edges";
  EXPECT_GT(distortionEffect, 1.5) << "the projector's distortion must matter at this scale (else the test is blind)";
}

TEST(Sensor, NoiseMatchesReadPlusShotAtDefaults) {
  const fc::Rig rig = binnedRig(2);
  fs::SimParams prm;  // the product defaults (binned pixels: twice the pitch, same optics)
  prm.pixelPitchMm *= 2;
  prm.patternExposureTarget = prm.autoExposureTarget;  // metered below full scale: the noise is measurable
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(0, 0, -1), 400), prm);
  const cv::Mat a = r.renderPattern(fc::kCentreCamera, uniformPattern(rig, 255), 0);
  const cv::Mat b = r.renderPattern(fc::kCentreCamera, uniformPattern(rig, 255), 1);
  const double gain = 255.0 / prm.fullWellElectrons;
  const double readDN = prm.readNoiseFraction * 255.0;
  double sumDiff2 = 0.0, sumVar = 0.0;
  int n = 0;
  for (int y = 222; y < 322; ++y)
    for (int x = 314; x < 414; ++x) {
      const double va = a.at<std::uint8_t>(y, x), vb = b.at<std::uint8_t>(y, x);
      ASSERT_LT(std::max(va, vb), 255) << "flat region must not clip";
      sumDiff2 += (va - vb) * (va - vb);
      const double mean = 0.5 * (va + vb);
      sumVar += gain * gain * (mean / gain) + readDN * readDN + 1.0 / 12.0;
      ++n;
    }
  const double measured = std::sqrt(sumDiff2 / n / 2.0);
  const double predicted = std::sqrt(sumVar / n);
  EXPECT_NEAR(measured, predicted, 0.1 * predicted);
  EXPECT_GE(readDN, 0.015 * 255.0);
}

TEST(Sensor, DeterministicPerSeed) {
  const fc::Rig rig = binnedRig(4);
  const Mesh scene =
      merge(plane(Eigen::Vector3d(0, 0, 560), Eigen::Vector3d(0, 0, -1), 300), sphere({0, 0, 480}, 40, 3));
  fs::SimParams prm;
  prm.supersampling = 1;
  const fs::BoothRenderer a(rig, scene, prm), b(rig, scene, prm);
  prm.seed = 2;
  const fs::BoothRenderer c(rig, scene, prm);
  const cv::Mat pat = uniformPattern(rig, 200);
  const cv::Mat ia = a.renderPattern(0, pat, 3), ib = b.renderPattern(0, pat, 3), ic = c.renderPattern(0, pat, 3);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(ia != ic), ia.total() / 2);
  EXPECT_GT(cv::countNonZero(ia != a.renderPattern(0, pat, 4)), ia.total() / 2) << "frames differ in noise";
  EXPECT_EQ(cv::norm(a.renderTexture(2, 0), b.renderTexture(2, 0), cv::NORM_INF), 0.0);
}

TEST(Projector, GammaIsUncorrected) {
  const fc::Rig rig = binnedRig(4);
  fs::SimParams prm = analytic();
  prm.projectorGamma = 2.2;
  prm.bitDepth = 10;
  prm.ambient = 0.0;
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(0, 0, -1), 400), prm);
  cv::Mat half(rig.projector.height, rig.projector.width, CV_32FC1, cv::Scalar(0.5));
  const cv::Mat full = r.renderPattern(1, uniformPattern(rig, 255), 0);
  const cv::Mat mid = r.renderPattern(1, half, 0);
  const cv::Rect roi(157, 111, 50, 50);
  const double ratio = cv::mean(mid(roi))[0] / cv::mean(full(roi))[0];
  EXPECT_NEAR(ratio, std::pow(0.5, 2.2), 0.003);
  // The black level: v = 0 still emits 1/contrast of white.
  fs::SimParams dark = prm;
  dark.projectorBlackLevel = 1.0 / 100.0;
  const fs::BoothRenderer rd(rig, plane(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(0, 0, -1), 400), dark);
  const double black = cv::mean(rd.renderPattern(1, uniformPattern(rig, 0), 0)(roi))[0];
  EXPECT_NEAR(black / cv::mean(full(roi))[0], 0.01, 0.002);
}

namespace {

// σ (camera px) of the blur of vertical stripe edges: second moment of the row derivative,
// minus the projector's bilinear ramp (width w), the pixel box and the difference's box.
double edgeSigma(double distanceMm, bool blur = true) {
  const fc::Rig rig = binnedRig(2);
  fs::SimParams prm = analytic();
  prm.pixelPitchMm *= 2;
  prm.cameraBlur = blur;
  prm.supersampling = 3;
  prm.bitDepth = 10;
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, distanceMm), Eigen::Vector3d(0, 0, -1), 800), prm);
  cv::Mat pattern(rig.projector.height, rig.projector.width, CV_8UC1);
  for (int x = 0; x < pattern.cols; ++x) pattern.col(x).setTo((x / 40) % 2 ? 0 : 255);
  const cv::Mat img = r.renderPattern(1, pattern, 0);
  const fs::GroundTruth gt = r.groundTruth(1);
  // Projector px -> camera px along the row at the centre (the ramp width).
  const double du =
      fc::project(rig.projector, point(gt, 272, 365)).x() - fc::project(rig.projector, point(gt, 272, 364)).x();
  const double ramp = 1.0 / std::abs(du);
  double m2 = 0.0;
  int edges = 0;
  for (int y = 230; y < 320; y += 3) {
    std::vector<double> d(static_cast<std::size_t>(img.cols - 1));
    for (int x = 0; x + 1 < img.cols; ++x)
      d[static_cast<std::size_t>(x)] = double(img.at<std::uint16_t>(y, x + 1)) - img.at<std::uint16_t>(y, x);
    for (int x = 200; x < 520; ++x) {
      // A rising or falling edge: a local extremum of |d| above half the step.
      const double v = std::abs(d[static_cast<std::size_t>(x)]);
      if (v < 20 || v < std::abs(d[static_cast<std::size_t>(x - 1)]) ||
          v <= std::abs(d[static_cast<std::size_t>(x + 1)]))
        continue;
      double s0 = 0, s1 = 0, s2 = 0;
      // |d| ≤ 2 DN away from the edge are quantisation steps of the slowly varying lit level.
      auto weight = [&](int k) {
        const double w = std::abs(d[static_cast<std::size_t>(k)]);
        return w > 2.0 ? w : 0.0;
      };
      for (int k = x - 8; k <= x + 8; ++k) {
        s0 += weight(k);
        s1 += weight(k) * k;
      }
      const double mean = s1 / s0;
      for (int k = x - 8; k <= x + 8; ++k) s2 += weight(k) * (k - mean) * (k - mean);
      m2 += s2 / s0;
      ++edges;
    }
  }
  EXPECT_GT(edges, 10);
  // Subtract the projector's bilinear ramp, the pixel's box and the finite difference's box.
  return std::sqrt(std::max(0.0, m2 / edges - ramp * ramp / 12.0 - 2.0 / 12.0));
}

double modelSigma(double distanceMm) {
  fs::SimParams p;
  p.pixelPitchMm *= 2;
  const double f = binnedRig(2).cameras[1].K(0, 0) * p.pixelPitchMm;
  const double c = f / p.cameraFNumber * std::abs(distanceMm - p.cameraFocusDistanceMm) / distanceMm * f /
                   (p.cameraFocusDistanceMm - f);
  return std::hypot(p.cameraBlurSigmaPx, c / 4.0 / p.pixelPitchMm);
}

}  // namespace

TEST(Optics, DefocusGrowsAwayFromFocus) {
  EXPECT_LT(edgeSigma(520.0, false), 0.1) << "the measurement itself adds no blur";
  // Half-resolution pixels (binned rig) halve the defocus in px, so the distances are wider.
  const double atFocus = edgeSigma(520.0), near = edgeSigma(370.0), far = edgeSigma(950.0);
  std::printf("edge blur σ (binned px): %.2f at 370 mm, %.2f at 520 (focus), %.2f at 950 (model %.2f %.2f %.2f)\n",
              near, atFocus, far, modelSigma(370), modelSigma(520), modelSigma(950));
  EXPECT_GE(atFocus, 0.7);
  EXPECT_GT(near, atFocus + 0.12);
  EXPECT_GT(far, atFocus + 0.12);
  EXPECT_NEAR(atFocus, modelSigma(520), 0.12 * modelSigma(520));
  EXPECT_NEAR(near, modelSigma(370), 0.12 * modelSigma(370));
  EXPECT_NEAR(far, modelSigma(950), 0.12 * modelSigma(950));
}

TEST(Renderer, BadInputIsAClearError) {
  const fc::Rig rig = fs::defaultRig();
  const fs::BoothRenderer r(rig, plane(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(0, 0, -1), 100), analytic());
  EXPECT_THROW((void)r.renderPattern(3, uniformPattern(rig, 0), 0), facebooth::InvalidInputError);
  EXPECT_THROW((void)r.renderPattern(0, cv::Mat(10, 10, CV_8UC1), 0), facebooth::InvalidInputError);
  EXPECT_THROW((void)r.renderPattern(0, cv::Mat(800, 1280, CV_16UC1), 0), facebooth::InvalidInputError);
  EXPECT_THROW((void)r.renderTexture(0, -1), facebooth::InvalidInputError);
  EXPECT_THROW(fs::BoothRenderer(rig, Mesh{}, analytic()), facebooth::InvalidInputError);
  fs::SimParams bad = analytic();
  bad.bitDepth = 12;
  EXPECT_THROW(fs::BoothRenderer(rig, plane(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(0, 0, -1), 100), bad),
               facebooth::InvalidInputError);
}

TEST(SimParamsFile, RoundTripPartialAndErrors) {
  fs::SimParams p;
  p.seed = 42;
  p.ledPositionMm = Eigen::Vector3d(1, 2, 3);
  p.headMotion = true;
  const auto back = fs::parseSimParams(fs::formatSimParams(p), "sim.json");
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(back.ledPositionMm, p.ledPositionMm);
  EXPECT_TRUE(back.headMotion);
  EXPECT_EQ(fs::formatSimParams(back), fs::formatSimParams(p));
  // Partial config with comments: the rest keeps its defaults.
  const auto partial = fs::parseSimParams("{ // booth demo\n \"ambient\": 0.1 }", "sim.json");
  EXPECT_EQ(partial.ambient, 0.1);
  EXPECT_EQ(partial.supersampling, fs::SimParams{}.supersampling);
  auto message = [](const std::string& text) {
    try {
      (void)fs::parseSimParams(text, "sim.json");
    } catch (const facebooth::FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{\"ambiant\": 0.1}").find("sim.json: ambiant: unknown"), std::string::npos);
  EXPECT_NE(message("{\"bitDepth\": \"8\"}").find("sim.json: bitDepth: expected an integer"), std::string::npos);
  EXPECT_NE(message("{\"bitDepth\": 12}").find("bitDepth: must be 8 or 10"), std::string::npos);
  EXPECT_NE(message("{\"ledPositionMm\": [1, 2]}").find("ledPositionMm: expected an array of 3"), std::string::npos);
  EXPECT_NE(message("[1]").find("expected a JSON object"), std::string::npos);
}

TEST(Renderer, ParallelCamerasEqualSequential) {
  const fc::Rig rig = binnedRig(4);
  const Mesh scene =
      merge(plane(Eigen::Vector3d(0, 0, 560), Eigen::Vector3d(0, 0, -1), 300), sphere({0, 0, 480}, 40, 3));
  fs::SimParams prm;
  prm.pixelPitchMm *= 4;
  const fs::BoothRenderer parallel(rig, scene, prm), sequential(rig, scene, prm);
  const cv::Mat pat = uniformPattern(rig, 180);
  std::vector<cv::Mat> a(3), b(3);
  std::vector<std::thread> threads;
  for (int c = 0; c < 3; ++c)
    threads.emplace_back([&, c] { a[static_cast<std::size_t>(c)] = parallel.renderPattern(c, pat, 7); });
  for (auto& t : threads) t.join();
  for (int c = 0; c < 3; ++c) {
    b[static_cast<std::size_t>(c)] = sequential.renderPattern(c, pat, 7);
    EXPECT_EQ(cv::norm(a[static_cast<std::size_t>(c)], b[static_cast<std::size_t>(c)], cv::NORM_INF), 0.0) << c;
  }
}

TEST(HeadMotion, SmallRigidRandomWalkWhenOn) {
  const fc::Rig rig = binnedRig(4);
  fs::SimParams prm = analytic();
  prm.pixelPitchMm *= 4;
  prm.headMotion = true;
  const Mesh scene = sphere({0, 0, 500}, 50, 3);
  const fs::BoothRenderer r(rig, scene, prm);
  EXPECT_TRUE(r.headPose(0).isApprox(Eigen::Isometry3d::Identity()));
  for (int k = 1; k < 20; ++k) {
    const Eigen::Isometry3d step = r.headPose(k) * r.headPose(k - 1).inverse();
    const double angleDeg = Eigen::AngleAxisd(step.linear()).angle() * 180 / std::numbers::pi;
    // Motion of the nose-tip region (the seat point) per frame.
    const double moved = (step * Eigen::Vector3d(0, 0, 500) - Eigen::Vector3d(0, 0, 500)).norm();
    EXPECT_LE(angleDeg, prm.motionStepDeg + 1e-12);
    EXPECT_LE(moved, prm.motionStepMm + 100.0 * prm.motionStepDeg * std::numbers::pi / 180 + 1e-9);
  }
  EXPECT_GT((r.headPose(19).translation()).norm(), 0.0);
  // Frame 0 is the still head; a later frame sees the moved head (the sphere's edge shifts).
  const cv::Mat pat = uniformPattern(rig, 255);
  const fs::BoothRenderer still(rig, scene, analytic());
  EXPECT_EQ(cv::norm(r.renderPattern(1, pat, 0), still.renderPattern(1, pat, 0), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(r.renderPattern(1, pat, 19), still.renderPattern(1, pat, 19), cv::NORM_L1), 0.0);
  fs::SimParams off = prm;
  off.headMotion = false;
  EXPECT_TRUE(fs::BoothRenderer(rig, scene, off).headPose(5).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(ShippedConfig, FilesEqualTheCodeDefaults) {
  const std::filesystem::path dir = std::filesystem::path(FACEBOOTH_SOURCE_DIR) / "appliance/simulator/config";
  EXPECT_EQ(fs::formatSimParams(fs::readSimParams(dir / "sim_defaults.json")), fs::formatSimParams(fs::SimParams{}));
  EXPECT_EQ(fc::formatRig(fc::readRig(dir / "default_rig.json")), fc::formatRig(fs::defaultRig()));
}
