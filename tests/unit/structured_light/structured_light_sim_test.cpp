// Decoding and triangulation of frames rendered by the simulated booth, against its per-pixel ground truth and
// against analytic geometry (a plane and a sphere).
#include "facebooth/core/error.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/structured_light/decode.hpp"
#include "facebooth/structured_light/triangulate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace facebooth::sl {
namespace {

// The default rig at 1/f of its resolution (same geometry), so the scenes render in about a second.
calib::Rig smallRig(int f) {
  calib::Rig rig = sim::defaultRig();
  auto shrink = [f](calib::DeviceModel& d) {
    d.width /= f;
    d.height /= f;
    d.K.row(0) /= f;
    d.K.row(1) /= f;
  };
  for (auto& c : rig.cameras) shrink(c);
  shrink(rig.projector);
  return rig;
}

// A 400 × 400 mm plane z = zMm facing the rig.
Mesh plane(double zMm) {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -200, -200, zMm, 200, -200, zMm, 200, 200, zMm, -200, 200, zMm;
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  m.C = MatX3u8::Constant(4, 3, 200);
  return m;
}

// A finely tessellated sphere (chord error ≈ e²/(8r) ≈ 0.002 mm for r = 80 mm): the exact surface to 0.01 mm.
Mesh sphere(const Eigen::Vector3d& c, double r, int seg = 400) {
  Mesh m;
  const int rings = seg / 2;
  m.V.resize((rings + 1) * seg, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const double th = std::numbers::pi * i / rings, ph = 2 * std::numbers::pi * j / seg;
      m.V.row(i * seg + j) =
          (c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph))).transpose();
    }
  m.F.resize(2 * rings * seg, 3);
  int f = 0;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = i * seg + j, b = i * seg + (j + 1) % seg, cc = a + seg, d = b + seg;
      m.F.row(f++) << a, cc, b;
      m.F.row(f++) << b, cc, d;
    }
  m.C = MatX3u8::Constant(m.V.rows(), 3, 180);
  return m;
}

sim::SimParams idealParams() {
  sim::SimParams p;
  p.readNoise = false;
  p.shotNoise = false;
  p.cameraBlur = false;
  p.projectorBlur = false;
  p.supersampling = 4;  // the mean of the jittered samples is the pixel centre the ground truth is taken at
  p.bitDepth = 10;
  p.patternExposureTarget = 0.88;  // exact geometry: nothing clips (the face scans' clipped steps: below)
  return p;
}

PatternSet patternsFor(const calib::Rig& rig, int period) {
  PatternParams pp;
  pp.width = rig.projector.width;
  pp.height = rig.projector.height;
  pp.periodPx = period;
  pp.phaseSteps = 8;  // insensitive to the projector's uncorrected gamma up to its 6th harmonic
  return grayPhasePatterns(pp);
}

std::vector<cv::Mat> render(const sim::BoothRenderer& r, int camera, const PatternSet& set) {
  std::vector<cv::Mat> frames;
  for (std::size_t i = 0; i < set.size(); ++i) frames.push_back(r.renderPattern(camera, set.images[i], int(i)));
  return frames;
}

struct ColumnErrors {
  std::vector<double> err;  // |decoded - true| over valid pixels with a true projector pixel (mesh or backdrop)
  int gross = 0;            // errors > 1 px away from silhouettes and shadow borders
  int grossAtEdges = 0;     // ... within 2 px of them
  int validInShadow = 0;    // valid pixels where the truth has no projector pixel (away from shadow borders)
  int validInShadowAtEdges = 0;
  int truthLit = 0;  // pixels of the scene mesh the projector reaches (the dark backdrop is left out)
  double quantile(double q) const { return err.empty() ? 1e9 : err[std::size_t(q * (err.size() - 1))]; }
};

// True when a pixel within 2 px of (x, y) sees another surface (mesh vs backdrop) or lies in the projector's shadow:
// such pixels mix two surfaces or two illuminations (silhouettes, shadow borders) and their decoded value is a blend.
bool nearEdge(const sim::GroundTruth& gt, int x, int y) {
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      const int xx = std::clamp(x + dx, 0, gt.onMesh.cols - 1), yy = std::clamp(y + dy, 0, gt.onMesh.rows - 1);
      if (gt.onMesh.at<uint8_t>(yy, xx) != gt.onMesh.at<uint8_t>(y, x) ||
          std::isnan(gt.projectorPixel.at<cv::Vec2f>(yy, xx)[0]))
        return true;
    }
  return false;
}

ColumnErrors compare(const DecodedView& d, const sim::GroundTruth& gt) {
  ColumnErrors e;
  for (int y = 0; y < d.col.rows; ++y)
    for (int x = 0; x < d.col.cols; ++x) {
      const cv::Vec2f t = gt.projectorPixel.at<cv::Vec2f>(y, x);
      const float u = d.col.at<float>(y, x);
      const bool edge = nearEdge(gt, x, y);
      if (std::isnan(t[0])) {
        if (!std::isnan(u)) ++(edge ? e.validInShadowAtEdges : e.validInShadow);
        continue;
      }
      if (gt.onMesh.at<uint8_t>(y, x)) ++e.truthLit;
      if (std::isnan(u)) continue;  // valid pixels on the backdrop are judged too
      const double err = std::abs(double(u) - t[0]);
      e.err.push_back(err);
      if (err > 1.0) ++(edge ? e.grossAtEdges : e.gross);
    }
  std::sort(e.err.begin(), e.err.end());
  return e;
}

// A sphere in front of the booth's backdrop: the sphere shadows the backdrop, the silhouette blends two depths.
TEST(SimulatedDecode, ColumnsMatchTheGroundTruthWithAndWithoutNoise) {
  const calib::Rig rig = smallRig(4);
  const PatternSet set = patternsFor(rig, 8);
  for (bool realistic : {false, true}) {
    sim::SimParams p = realistic ? sim::SimParams{} : idealParams();
    p.bitDepth = 10;
    // The decoder's defaults (no precision test, no clipped-step fit) at a clip-free exposure. The face scans'
    // exposure (1.76x full scale at the 99th percentile) with their decode is reconstruct's (tests/integration); at
    // that exposure with these thresholds, the sphere's silhouette blends (documented) are 0.7 % of the valid pixels.
    p.patternExposureTarget = p.autoExposureTarget;
    const sim::BoothRenderer r(rig, sphere({0, 0, 520}, 90, 200), p);
    for (int cam : {0, 1}) {
      const auto frames = render(r, cam, set);
      const DecodedView d = decode(set, frames);
      const ColumnErrors e = compare(d, r.groundTruth(cam));
      std::printf(
          "%s camera %d: valid %zu of %d lit, median %.4f px, p90 %.4f, p99 %.4f, gross %d (+%d at edges), "
          "valid in shadow %d (+%d at edges)\n",
          realistic ? "noise+blur" : "ideal", cam, e.err.size(), e.truthLit, e.quantile(0.5), e.quantile(0.9),
          e.quantile(0.99), e.gross, e.grossAtEdges, e.validInShadow, e.validInShadowAtEdges);
      ASSERT_GT(e.err.size(), 0.8 * e.truthLit);
      EXPECT_LT(e.quantile(0.5), realistic ? 0.2 : 0.05);
      EXPECT_LE(e.gross, 0.0005 * e.err.size());  // away from edges: (almost) never a wrong period
      EXPECT_LT(e.gross + e.grossAtEdges, 0.005 * e.err.size());
      EXPECT_LE(e.validInShadow, 0.0005 * e.truthLit);
      EXPECT_LT(e.validInShadow + e.validInShadowAtEdges, 0.005 * e.truthLit);

      // The sphere's surface from these frames: radial error of the triangulated points (away from its silhouette).
      const sim::GroundTruth gt = r.groundTruth(cam);
      TriangulateParams tp;
      tp.bitDepth = 10;
      const PointCloud pc = triangulate(d, rig.cameras[cam], rig.projector, tp);
      std::vector<double> radial;
      for (std::size_t i = 0; i < pc.size(); ++i) {
        const int u = int(pc.pixel[i].x()), v = int(pc.pixel[i].y());
        if (!gt.onMesh.at<uint8_t>(v, u) || nearEdge(gt, u, v)) continue;
        radial.push_back(std::abs((pc.points[i].cast<double>() - Eigen::Vector3d(0, 0, 520)).norm() - 90.0));
      }
      ASSERT_GT(radial.size(), 0.7 * e.truthLit);
      double sq = 0;
      for (double x : radial) sq += x * x;
      std::sort(radial.begin(), radial.end());
      const double rmsMm = std::sqrt(sq / double(radial.size()));
      std::printf("%s camera %d: sphere radial error RMS %.4f mm, p95 %.4f mm, max %.3f mm (quarter-resolution rig)\n",
                  realistic ? "noise+blur" : "ideal", cam, rmsMm, radial[radial.size() * 95 / 100], radial.back());
      EXPECT_LT(rmsMm, realistic ? 0.3 : 0.1);
    }
  }
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 1e9 : std::sqrt(s / double(v.size()));
}

TEST(SimulatedTriangulation, PlaneAndSphereDepthMatchTheExactGeometry) {
  const calib::Rig rig = smallRig(2);
  const PatternSet set = patternsFor(rig, 16);
  {
    const sim::BoothRenderer r(rig, plane(500), idealParams());
    for (int cam : {0, 1, 2}) {
      const DecodedView d = decode(set, render(r, cam, set));
      using Clock = std::chrono::steady_clock;
      const auto t0 = Clock::now();
      const Triangulator triangulator(rig.cameras[cam], rig.projector);  // the precompute/solve form
      const auto t1 = Clock::now();
      const PointCloud pc = triangulator(d);
      const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
      std::printf("plane camera %d: %dx%d ray table %.0f ms, triangulation %.0f ms (reported, not asserted)\n", cam,
                  d.col.cols, d.col.rows, ms(t0, t1), ms(t1, Clock::now()));
      std::vector<double> err, normalErr;
      for (std::size_t i = 0; i < pc.size(); ++i) {
        err.push_back(pc.points[i].z() - 500.0);
        normalErr.push_back(std::acos(std::clamp(-double(pc.normals[i].z()), -1.0, 1.0)) * 180 / std::numbers::pi);
      }
      std::sort(normalErr.begin(), normalErr.end());
      std::printf("plane camera %d: %zu points (of %d valid), depth RMS %.4f mm\n", cam, pc.size(),
                  d.count(PixelStatus::Valid), rms(err));
      ASSERT_GT(pc.size(), 0.9 * d.count(PixelStatus::Valid));
      EXPECT_LT(rms(err), 0.05);
      // Degrees. Finite differences over ±2 px of ~0.4 mm turn the 0.01-0.04 mm depth noise into ~1-3°.
      std::printf("plane camera %d: normal error median %.2f deg, p99 %.2f deg\n", cam, normalErr[normalErr.size() / 2],
                  normalErr[normalErr.size() * 99 / 100]);
      EXPECT_LT(normalErr[normalErr.size() / 2], 3.0);
      EXPECT_LT(normalErr[normalErr.size() * 99 / 100], 10.0);
      for (float c : pc.confidence) ASSERT_TRUE(c > 0 && c <= 1) << c;
    }
  }
  {
    const Eigen::Vector3d c(0, 0, 520);
    const double radius = 90;
    const sim::BoothRenderer r(rig, sphere(c, radius), idealParams());
    for (int cam : {0, 1}) {
      const DecodedView d = decode(set, render(r, cam, set));
      const PointCloud pc = triangulate(d, rig.cameras[cam], rig.projector);
      const sim::GroundTruth gt = r.groundTruth(cam);
      std::vector<double> err, normalDev;
      for (std::size_t i = 0; i < pc.size(); ++i) {
        const int u = int(pc.pixel[i].x()), v = int(pc.pixel[i].y());
        if (!gt.onMesh.at<uint8_t>(v, u)) continue;  // the backdrop
        const Eigen::Vector3d P = pc.points[i].cast<double>();
        err.push_back((P - c).norm() - radius);
        normalDev.push_back(std::acos(std::clamp(pc.normals[i].cast<double>().dot((P - c).normalized()), -1.0, 1.0)));
      }
      std::sort(normalDev.begin(), normalDev.end());
      std::printf("sphere camera %d: %zu points on the sphere, radial RMS %.4f mm, median normal error %.2f deg\n", cam,
                  err.size(), rms(err),
                  normalDev.empty() ? -1 : normalDev[normalDev.size() / 2] * 180 / std::numbers::pi);
      ASSERT_GT(err.size(), 5000u);
      EXPECT_LT(rms(err), 0.05);
      EXPECT_LT(normalDev[normalDev.size() / 2] * 180 / std::numbers::pi, 3.0);
    }
  }
}

// Exact geometry, no rendering: a decoded view made from the true projector column of each camera pixel's hit on a
// tilted plane, with strong lens distortion on both devices (the projector's column "plane" is visibly curved).
// Triangulation must give the plane back to numerical precision.
TEST(SimulatedTriangulation, CurvedColumnSurfaceOfADistortedProjectorIsExact) {
  calib::Rig rig = smallRig(4);
  rig.projector.dist = {-0.25, 0.08, 0.002, -0.001, 0.0};
  rig.cameras[0].dist = {-0.2, 0.05, 0.0, 0.0, 0.0};
  const calib::DeviceModel& cam = rig.cameras[0];
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, -1.0).normalized(), p0(0, 0, 520);  // plane n·(X - p0) = 0
  DecodedView d;
  d.projectorWidth = rig.projector.width;
  d.projectorHeight = rig.projector.height;
  d.col.create(cam.height, cam.width, CV_32FC1);
  d.col.setTo(std::numeric_limits<float>::quiet_NaN());
  d.status.create(cam.height, cam.width, CV_8UC1);
  d.status.setTo(uint8_t(PixelStatus::OutOfRange));
  d.modulation = cv::Mat(cam.height, cam.width, CV_32FC1, cv::Scalar(100));
  int lit = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const calib::Ray ray = calib::pixelRay(cam, Eigen::Vector2d(u, v));
      const double s = n.dot(p0 - ray.origin) / n.dot(ray.direction);
      const Eigen::Vector2d q = calib::project(rig.projector, ray.origin + s * ray.direction);
      if (q.x() < -0.5 || q.x() > rig.projector.width - 0.5 || q.y() < -0.5 || q.y() > rig.projector.height - 0.5)
        continue;
      d.col.at<float>(v, u) = float(q.x());
      d.status.at<uint8_t>(v, u) = uint8_t(PixelStatus::Valid);
      ++lit;
    }
  const PointCloud pc = triangulate(d, cam, rig.projector);
  ASSERT_GT(lit, 1000);
  ASSERT_GT(pc.size(), 0.98 * lit);
  double worst = 0, worstNormal = 0;
  for (std::size_t i = 0; i < pc.size(); ++i) {
    worst = std::max(worst, std::abs(n.dot(pc.points[i].cast<double>() - p0)));
    worstNormal = std::max(worstNormal, std::acos(std::min(1.0, std::abs(n.dot(pc.normals[i].cast<double>())))));
  }
  std::printf("distorted projector, tilted plane: %zu points, worst distance %.2e mm, worst normal %.3f deg\n",
              pc.size(), worst, worstNormal * 180 / std::numbers::pi);
  // float columns (~1e-5 px at 300 px) and float points bound the precision, not the solver.
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worstNormal * 180 / std::numbers::pi, 0.1);
}

TEST(SimulatedTriangulation, MismatchedCalibrationIsAnError) {
  const calib::Rig rig = smallRig(4);
  const PatternSet set = grayCodePatterns(rig.projector.width, rig.projector.height);
  DecodedView d = decode(set, set.images);  // a projector-sized "camera"
  EXPECT_THROW(triangulate(d, rig.cameras[1], rig.projector), InvalidInputError);
  calib::DeviceModel cam = rig.cameras[1];
  cam.width = rig.projector.width;
  cam.height = rig.projector.height;
  calib::DeviceModel wrongProjector = rig.projector;
  wrongProjector.width += 1;
  EXPECT_THROW(triangulate(d, cam, wrongProjector), InvalidInputError);
  DecodedView broken = d;
  broken.status = cv::Mat(3, 3, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(triangulate(broken, cam, rig.projector), InvalidInputError);
  broken = d;
  broken.modulation = cv::Mat();
  EXPECT_THROW(triangulate(broken, cam, rig.projector), InvalidInputError);
  // The matching models give points (the decoded identity view is a valid, if odd, input).
  EXPECT_NO_THROW(triangulate(d, cam, rig.projector));
}

}  // namespace
}  // namespace facebooth::sl
