// The extra points 68-73: synthetic shapes with exact answers (a cheek bump, a coloured hair cap, a bald head, an
// ear flap), the ICT FaceKit head (true 3D iBUG points) in its own frame and seated in the rig, and bad inputs.
#include "facebooth/landmarks/extra_points.hpp"

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace facebooth::landmarks {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

bool hasFlag(const Landmark& l, const std::string& f) { return l.hasFlag(f); }

// A synthetic frontal layout of the 68 iBUG points in the face frame (x subject's right -> left, y up), mm; the eye
// centres are 62 mm apart at y = 0.
std::vector<Vector2d> syntheticLayout() {
  std::vector<Vector2d> p(kDetectedCount);
  for (int k = 0; k <= 16; ++k) {
    const double phi = kPi + kPi * k / 16.0;
    p[static_cast<std::size_t>(k)] = {68.0 * std::cos(phi), -5.0 + 90.0 * std::sin(phi)};
  }
  const double brow[5][2] = {{-55, 12}, {-45, 16}, {-34, 18}, {-23, 17}, {-12, 15}};
  for (int k = 0; k < 5; ++k) {
    p[static_cast<std::size_t>(17 + k)] = {brow[k][0], brow[k][1]};
    p[static_cast<std::size_t>(26 - k)] = {-brow[k][0], brow[k][1]};
  }
  const double nose[9][2] = {{0, 2}, {0, -8}, {0, -20}, {0, -32}, {-14, -38}, {-7, -39}, {0, -40}, {7, -39}, {14, -38}};
  for (int k = 0; k < 9; ++k) p[static_cast<std::size_t>(27 + k)] = {nose[k][0], nose[k][1]};
  const double eye[6][2] = {{-45, 0}, {-36, 4}, {-26, 4}, {-17, 0}, {-26, -4}, {-36, -4}};
  for (int k = 0; k < 6; ++k) p[static_cast<std::size_t>(36 + k)] = {eye[k][0], eye[k][1]};
  const double eyeL[6][2] = {{17, 0}, {26, 4}, {36, 4}, {45, 0}, {36, -4}, {26, -4}};
  for (int k = 0; k < 6; ++k) p[static_cast<std::size_t>(42 + k)] = {eyeL[k][0], eyeL[k][1]};
  const double mouth[20][2] = {{-24, -55}, {-15, -51}, {-6, -49}, {0, -50}, {6, -49}, {15, -51}, {24, -55},
                               {15, -60},  {6, -62},   {0, -63},  {-6, -62}, {-15, -60}, {-20, -55}, {-8, -54},
                               {0, -54},   {8, -54},   {20, -55}, {8, -56},  {0, -56},   {-8, -56}};
  for (int k = 0; k < 20; ++k) p[static_cast<std::size_t>(48 + k)] = {mouth[k][0], mouth[k][1]};
  return p;
}

// The rig frame of the tests: the booth's (y down, z away from the camera), the face seated 500 mm in front.
FaceFrame boothFrame() {
  FaceFrame f;
  f.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  f.t = Vector3d(0, 0, 500);
  return f;
}

// Moves a face-frame mesh into the rig frame of `frame`.
Mesh toRig(Mesh m, const FaceFrame& frame) {
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) = frame.toRig(m.V.row(i).transpose()).transpose();
  return m;
}

// Detected points on the mesh: each layout point cast from the front (face frame) onto the rig-frame mesh.
LandmarkSet landmarksOn(const Mesh& rigMesh, const FaceFrame& frame, const std::vector<Vector2d>& layout) {
  const measure::ClosestPointQuery tree(rigMesh);
  LandmarkSet set;
  set.frame = frame;
  set.hasFrame = true;
  for (int i = 0; i < kDetectedCount; ++i) {
    const Vector3d o(layout[static_cast<std::size_t>(i)].x(), layout[static_cast<std::size_t>(i)].y(), 400);
    const auto h = tree.firstHit(frame.toRig(o), frame.R.transpose() * Vector3d(0, 0, -1));
    EXPECT_GE(h.face, 0) << "layout point " << i << " misses the synthetic surface";
    set[i].rigMm = h.point;
    set[i].source = Source::Detected;
    set[i].confidence = 1;
  }
  return set;
}

// A UV sphere (face frame): centre c, radius r, nLat rings; colour(p) per vertex.
template <class ColourFn>
Mesh sphere(const Vector3d& c, double r, int nLat, ColourFn colour) {
  const int nLon = 2 * nLat;
  Mesh m;
  m.V.resize((nLat - 1) * nLon + 2, 3);
  m.V.row(0) = (c + Vector3d(0, r, 0)).transpose();
  m.V.row(1) = (c - Vector3d(0, r, 0)).transpose();
  for (int i = 1; i < nLat; ++i)
    for (int j = 0; j < nLon; ++j) {
      const double th = kPi * i / nLat, ph = 2 * kPi * j / nLon;
      m.V.row(2 + (i - 1) * nLon + j) =
          (c + r * Vector3d(std::sin(th) * std::sin(ph), std::cos(th), std::sin(th) * std::cos(ph))).transpose();
    }
  std::vector<Eigen::Vector3i> f;
  const auto vid = [&](int i, int j) { return 2 + (i - 1) * nLon + ((j + nLon) % nLon); };
  for (int j = 0; j < nLon; ++j) {
    f.emplace_back(0, vid(1, j), vid(1, j + 1));
    f.emplace_back(1, vid(nLat - 1, j + 1), vid(nLat - 1, j));
    for (int i = 1; i + 1 < nLat; ++i) {
      f.emplace_back(vid(i, j), vid(i + 1, j), vid(i + 1, j + 1));
      f.emplace_back(vid(i, j), vid(i + 1, j + 1), vid(i, j + 1));
    }
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t k = 0; k < f.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = f[k].transpose();
  m.C.resize(m.V.rows(), 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.C.row(i) = colour(Vector3d(m.V.row(i).transpose()));
  return m;
}

// A height field z = h(x, y) on a regular grid (face frame), triangles facing +z.
template <class HeightFn>
Mesh heightField(double x0, double x1, double y0, double y1, double step, HeightFn h) {
  const int nx = static_cast<int>((x1 - x0) / step) + 1, ny = static_cast<int>((y1 - y0) / step) + 1;
  Mesh m;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + i * step, y = y0 + j * step;
      m.V.row(j * nx + i) << x, y, h(x, y);
    }
  m.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int k = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i;
      m.F.row(k++) << a, a + 1, a + 1 + nx;
      m.F.row(k++) << a, a + 1 + nx, a + nx;
    }
  return m;
}

Eigen::Matrix<std::uint8_t, 1, 3> rgb(double r, double g, double b) {
  const auto c = [](double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); };
  return {c(r), c(g), c(b)};
}

// The sphere head: radius 125 mm, centre 80 mm behind the face's front, hair where isHair(face-frame point), skin
// with a brightness falloff upward and per-vertex noise (lighting and camera noise).
template <class HairFn>
Mesh sphereHeadWith(HairFn isHair, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 4.0);
  return sphere(Vector3d(0, 0, -80), 125.0, 240, [&](const Vector3d& p) {
    const double shade = std::clamp(1.0 - 0.004 * p.y(), 0.55, 1.1);
    if (isHair(p)) return rgb(55 * shade + noise(rng), 38 * shade + noise(rng), 30 * shade + noise(rng));
    return rgb(205 * shade + noise(rng), 160 * shade + noise(rng), 140 * shade + noise(rng));
  });
}

// ... with hair above y = hairY (none if hairY is +inf).
Mesh sphereHead(double hairY, std::uint32_t seed) {
  return sphereHeadWith([hairY](const Vector3d& p) { return p.y() >= hairY; }, seed);
}

// The mesh with only the faces whose centroid (in the mesh's own frame) passes keep: a scan cut off somewhere.
template <class KeepFn>
Mesh keepFaces(Mesh m, KeepFn keep) {
  std::vector<Eigen::Vector3i> kept;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    Vector3d c = Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += m.V.row(m.F(f, k)).transpose() / 3.0;
    if (keep(c)) kept.push_back(m.F.row(f).transpose());
  }
  m.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t k = 0; k < kept.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = kept[k].transpose();
  return m;
}

// The scale d of the extra points: the distance between the eye centres (means of 36-41 and 42-47), face frame.
double interOcular(const LandmarkSet& set) {
  Vector3d er = Vector3d::Zero(), el = Vector3d::Zero();
  for (int i = 0; i < 6; ++i) {
    er += set.faceMm(36 + i) / 6.0;
    el += set.faceMm(42 + i) / 6.0;
  }
  return (el - er).norm();
}

TEST(ExtraPoints, HairCapBoundaryIsTheHairline) {
  const double hairY = 75.0;
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(sphereHead(hairY, 1), frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  const measure::ClosestPointQuery tree(head);
  for (const int i : {pt::kHairlineCentre, pt::kHairlineRight, pt::kHairlineLeft}) {
    const Landmark& l = set[i];
    SCOPED_TRACE(std::string(pointInfo(i).name));
    EXPECT_EQ(l.source, Source::Estimated);
    EXPECT_TRUE(hasFlag(l, "texture-boundary"));
    EXPECT_GT(l.confidence, 0.7);
    EXPECT_NEAR(set.faceMm(i).y(), hairY, 2.0);
    EXPECT_LT(tree.closest(l.rigMm).distance, 1e-6);
  }
  EXPECT_NEAR(set.faceMm(pt::kHairlineCentre).x(), 0.0, 1.0);
  EXPECT_NEAR(set.faceMm(pt::kHairlineRight).x(), set.faceMm(19).x(), 1.0);
  EXPECT_NEAR(set.faceMm(pt::kHairlineLeft).x(), set.faceMm(24).x(), 1.0);
}

// A loose strand of hair 3.6 mm wide and 18 mm long lies on the forehead 7 mm below the hair cap, right over the
// profile of hairline point 69 (x of brow point 19 = -34 mm), as on fran360's right side. Along its own length it
// passes the run test (0.12 d of hair above skin); the profiles 0.05 and 0.1 d to either side see skin there, so it
// is no hairline: 69 stays at the hair cap's edge.
TEST(ExtraPoints, AStrandOnTheForeheadIsNotTheHairline) {
  const double hairY = 75.0, strandX = -34.0;
  const auto hair = [&](const Vector3d& p) {
    return p.y() >= hairY || (std::abs(p.x() - strandX) < 1.8 && p.y() > 50 && p.y() < 68);
  };
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(sphereHeadWith(hair, 3), frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  ASSERT_NEAR(set.faceMm(19).x(), strandX, 1e-6);
  LandmarkSet withoutTest = set;
  ExtraPointParams noStrandTest;
  noStrandTest.hairPatchHalfWidth = 0;
  estimateExtraPoints(head, withoutTest, noStrandTest);
  estimateExtraPoints(head, set);
  // Without the test the strand's lower end is taken (the strand has teeth) ...
  EXPECT_TRUE(hasFlag(withoutTest[pt::kHairlineRight], "texture-boundary"));
  EXPECT_LT(withoutTest.faceMm(pt::kHairlineRight).y(), 55.0);
  // ... with it, the hair cap's edge; the other side and the centre are the same either way.
  EXPECT_TRUE(hasFlag(set[pt::kHairlineRight], "texture-boundary"));
  EXPECT_NEAR(set.faceMm(pt::kHairlineRight).y(), hairY, 2.0);
  EXPECT_GT(set[pt::kHairlineRight].confidence, 0.7);
  for (const int i : {pt::kHairlineCentre, pt::kHairlineLeft}) {
    EXPECT_NEAR(set.faceMm(i).y(), hairY, 2.0) << pointInfo(i).name;
    EXPECT_LT((set.faceMm(i) - withoutTest.faceMm(i)).norm(), 1e-9) << pointInfo(i).name;
  }
}

// A bald head whose scan ends at y = 60 mm (face frame), above skin and still facing the camera: without a rig this
// reads as a forehead that stops where dark hair begins ("scan-edge"). With a rig whose centre camera's top edge lies
// just above that line (cy = 320 px: the edge 24 px inside the frame, the surface 0.1 d beyond it outside), the scan
// was cut by the frame: "field-of-view", the proportional fallback. A camera that sees well above the edge (cy = 544
// px) leaves it a scan edge.
TEST(ExtraPoints, AForeheadCutByTheCamerasFrameIsNoScanEdgeHairline) {
  const FaceFrame frame = boothFrame();
  const Mesh bald = sphereHead(std::numeric_limits<double>::infinity(), 4);
  const Mesh head = toRig(keepFaces(bald, [](const Vector3d& c) { return c.y() < 60.0; }), frame);
  const LandmarkSet base = landmarksOn(head, frame, syntheticLayout());
  const auto rigWithTopAt = [](double cy) {
    calib::Rig rig;
    rig.projector.name = "projector";
    rig.projector.width = 1280;
    rig.projector.height = 800;
    rig.projector.K << 1000, 0, 640, 0, 1000, 400, 0, 0, 1;
    calib::DeviceModel centre;
    centre.name = "centre";
    centre.width = 1456;
    centre.height = 1088;
    centre.K << 2320, 0, 728, 0, 2320, cy, 0, 0, 1;
    rig.cameras = {centre};
    return rig;
  };
  const measure::ClosestPointQuery tree(head);
  LandmarkSet noRig = base, framed = base, wide = base;
  estimateExtraPoints(head, tree, noRig);
  const calib::Rig cut = rigWithTopAt(320), roomy = rigWithTopAt(544);
  estimateExtraPoints(head, tree, framed, {}, &cut);
  estimateExtraPoints(head, tree, wide, {}, &roomy);
  const Landmark& a = noRig[pt::kHairlineCentre];
  EXPECT_TRUE(hasFlag(a, "scan-edge")) << a.confidence;
  EXPECT_NEAR(noRig.faceMm(pt::kHairlineCentre).y(), 60.0, 1.5);
  const Landmark& b = framed[pt::kHairlineCentre];
  EXPECT_TRUE(hasFlag(b, "field-of-view"));
  EXPECT_TRUE(hasFlag(b, "proportions"));
  EXPECT_FALSE(hasFlag(b, "scan-edge"));
  EXPECT_LE(b.confidence, 0.25);
  EXPECT_TRUE(hasFlag(wide[pt::kHairlineCentre], "scan-edge"));
  EXPECT_LT((wide.faceMm(pt::kHairlineCentre) - noRig.faceMm(pt::kHairlineCentre)).norm(), 1e-9);
}

// A scan whose forehead ends above skin ("scan-edge") along a latitude ring, the sphere raised by sixths of the
// rings' 1.6 mm spacing: the hairline follows the edge, 0.015 d below it, whatever the edge's phase against the
// profile's sweep steps (before, the last sample: up to a step below the edge, so the point jumped by a step between
// noise seeds). The faces kept are those with all three corners below the cut, so the edge is level: a cut through
// the rings' quads leaves a sawtooth, whose teeth on the midline the side profiles rightly read as teeth (below).
TEST(ExtraPoints, AScanEdgeHairlineFollowsTheEdgeNotTheSweepsSteps) {
  const FaceFrame frame = boothFrame();
  const Mesh bald = sphereHead(std::numeric_limits<double>::infinity(), 4);
  std::vector<double> offsets;
  for (const double raise : {0.0, 0.27, 0.55, 0.82, 1.09, 1.36}) {
    Mesh raised = bald;
    raised.V.col(1).array() += raise;
    Mesh cutHead = raised;
    {
      std::vector<Eigen::Vector3i> kept;
      for (Eigen::Index f = 0; f < raised.F.rows(); ++f)
        if ((raised.V(raised.F(f, 0), 1) < 60.0) && (raised.V(raised.F(f, 1), 1) < 60.0) &&
            (raised.V(raised.F(f, 2), 1) < 60.0))
          kept.push_back(raised.F.row(f).transpose());
      cutHead.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
      for (std::size_t k = 0; k < kept.size(); ++k) cutHead.F.row(static_cast<Eigen::Index>(k)) = kept[k].transpose();
    }
    const double cut = raise;  // named in the messages
    // The edge on the midline: the highest front vertex of the kept faces at x = 0 (a ring vertex of the sphere).
    double edgeY = -std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < cutHead.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Vector3d v = cutHead.V.row(cutHead.F(f, k)).transpose();
        if (std::abs(v.x()) < 1e-9 && v.z() > 0) edgeY = std::max(edgeY, v.y());
      }
    const Mesh head = toRig(cutHead, frame);
    LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
    estimateExtraPoints(head, set);
    const Landmark& h = set[pt::kHairlineCentre];
    ASSERT_TRUE(hasFlag(h, "scan-edge")) << "raised by " << cut;
    const double d = interOcular(set);
    EXPECT_NEAR(set.faceMm(pt::kHairlineCentre).y(), edgeY - 0.015 * d, 0.15) << "raised by " << cut;
    offsets.push_back(edgeY - set.faceMm(pt::kHairlineCentre).y());
  }
  EXPECT_LT(*std::max_element(offsets.begin(), offsets.end()) - *std::min_element(offsets.begin(), offsets.end()), 0.2);
}

// The same bald scan cut at y = 60 mm, with a tooth of its ragged edge on the midline: 3 mm wide, reaching 1.6 mm
// higher (a latitude ring). The hairline centre follows the edge beside the tooth, read by a line through the side
// profiles' ends (0.05 and 0.1 d to either side), not the tooth (MediaPipe's seed 9: a 4 mm wide tooth 0.5 mm
// high at the midline; its upper facial third's SD over five seeds 0.238 -> 0.093 mm).
TEST(ExtraPoints, AScanEdgeHairlineIgnoresANarrowToothOfTheEdge) {
  const FaceFrame frame = boothFrame();
  const Mesh bald = sphereHead(std::numeric_limits<double>::infinity(), 4);
  std::array<Vector3d, 2> found;
  for (int k = 0; k < 2; ++k) {
    const bool tooth = k == 1;
    const Mesh head = toRig(keepFaces(bald,
                                      [tooth](const Vector3d& c) {
                                        return c.y() < 60.0 || (tooth && std::abs(c.x()) < 1.5 && c.y() < 61.6);
                                      }),
                            frame);
    LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
    estimateExtraPoints(head, set);
    SCOPED_TRACE(tooth ? "tooth" : "straight edge");
    ASSERT_TRUE(hasFlag(set[pt::kHairlineCentre], "scan-edge"));
    found[static_cast<std::size_t>(k)] = set.faceMm(pt::kHairlineCentre);
  }
  EXPECT_GT(found[0].y(), 57.0);
  EXPECT_NEAR(found[1].y(), found[0].y(), 0.15);
}

TEST(ExtraPoints, BaldHeadFallsBackToProportionsWithLowConfidence) {
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(sphereHead(std::numeric_limits<double>::infinity(), 2), frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  const Landmark& l = set[pt::kHairlineCentre];
  EXPECT_TRUE(hasFlag(l, "no-hair-found"));
  EXPECT_TRUE(hasFlag(l, "proportions"));
  EXPECT_LE(l.confidence, 0.25);
  EXPECT_GT(l.confidence, 0.0);
  // Upper third = middle third: brow line (y 15) + (15 - subnasale's y).
  const double browY = 0.5 * (set.faceMm(21).y() + set.faceMm(22).y());
  EXPECT_NEAR(set.faceMm(pt::kHairlineCentre).y(), browY + (browY - set.faceMm(33).y()), 2.0);
}

// A scan cut off under the chin ends in a ragged edge that is not level: here it runs 0.4 mm lower per mm to the
// subject's right. The submental point then comes from proportions (0.35 d behind, 0.1 d below menton) and is put
// onto the midline profile: the mesh's closest point to the guess lies on the edge where it reaches lowest, off the
// midline, and moved along it with the noise on the booth's scans.
TEST(ExtraPoints, ASubmentalFromProportionsStaysOnTheMidline) {
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(
      keepFaces(sphereHead(75.0, 5), [](const Vector3d& c) { return c.y() > -100.0 + 0.4 * c.x() || c.z() < -80.0; }),
      frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  const Landmark& l = set[pt::kSubmental];
  EXPECT_TRUE(hasFlag(l, "proportions"));
  const Vector3d p = set.faceMm(pt::kSubmental), menton = set.faceMm(8);
  EXPECT_NEAR(p.x(), 0.0, 0.5);
  EXPECT_LT(p.y(), menton.y());
  EXPECT_LT(p.z(), menton.z());
  const measure::ClosestPointQuery tree(head);
  EXPECT_LT(tree.closest(l.rigMm).distance, 1e-6);
  // The scene is one where the mesh's closest point would not do: it lies more than 5 mm off the midline.
  const double dEye = interOcular(set);
  const Vector3d guess(0.0, menton.y() - 0.1 * dEye, menton.z() - 0.35 * dEye);
  EXPECT_GT(std::abs(frame.toFace(tree.closest(frame.toRig(guess)).point).x()), 5.0);
}

// The same scene with menton moved back in 0.1 mm steps: the sweep under the chin moves with it, and the profile's
// last hit before the scan's edge changes now and then. The point is where the surface ends between the samples, so it
// moves smoothly (before session 19 it was the last sample, and jumped by a sample, ~1.2 mm, when that changed).
TEST(ExtraPoints, ASubmentalAtTheScansEdgeMovesSmoothlyWithMenton) {
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(
      keepFaces(sphereHead(75.0, 5), [](const Vector3d& c) { return c.y() > -100.0 + 0.4 * c.x() || c.z() < -80.0; }),
      frame);
  const LandmarkSet base = landmarksOn(head, frame, syntheticLayout());
  double maxStep = 0;
  Vector3d last = Vector3d::Constant(std::nan(""));
  for (int k = 0; k <= 20; ++k) {
    LandmarkSet set = base;
    set[8].rigMm = frame.toRig(base.faceMm(8) - 0.1 * k * Vector3d::UnitZ());
    estimateExtraPoints(head, set);
    ASSERT_TRUE(hasFlag(set[pt::kSubmental], "proportions")) << k;
    const Vector3d p = set.faceMm(pt::kSubmental);
    if (last.allFinite()) maxStep = std::max(maxStep, (p - last).norm());
    last = p;
  }
  RecordProperty("largest_step_mm", std::to_string(maxStep));
  EXPECT_LT(maxStep, 0.4);
}

// A scan that ends in front of the ears (the booth's side cameras see 60-70 degrees round the head): the earlobe
// from proportions has no surface at its place, so it stays there, flagged off the scan, instead of jumping to the
// closest point on the scan's rear edge (30-50 mm away on the shared scans, and moving along it with the noise).
TEST(ExtraPoints, AnEarlobeBehindTheScansEdgeStaysAtItsProportionalPlace) {
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(keepFaces(sphereHead(75.0, 6), [](const Vector3d& c) { return c.z() > -20.0; }), frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  const double d = interOcular(set);
  const measure::ClosestPointQuery tree(head);
  for (const int side : {-1, 1}) {
    const int i = side < 0 ? pt::kEarlobeRight : pt::kEarlobeLeft;
    SCOPED_TRACE(std::string(pointInfo(i).name));
    const Landmark& l = set[i];
    EXPECT_TRUE(hasFlag(l, "ear-not-found"));
    EXPECT_TRUE(hasFlag(l, "proportions"));
    EXPECT_TRUE(hasFlag(l, "off-scan"));
    EXPECT_LT(l.confidence, 0.25);
    const Vector3d K = set.faceMm(side < 0 ? 36 : 45);
    const Vector3d p = set.faceMm(i);
    EXPECT_NEAR(p.x(), side * (side * K.x() + 0.5 * d), 1e-9);
    EXPECT_NEAR(p.y(), set.faceMm(33).y(), 1e-9);  // at the nose base's height (the canon)
    EXPECT_NEAR(p.z(), K.z() - 1.3 * d, 1e-9);
    EXPECT_GT(tree.closest(l.rigMm).distance, 10.0);  // the scan really ends well in front of it
  }
}

// A forehead that bends back by 52 degrees at y = 38 mm and whose scan ends at y = 60 mm, under the proportional
// hairline's height (70 mm), without colour: the hairline is the fallback, put where the surface ends in the
// profile's plane ("edge-refined"). A hole of a few rays' width on the profile right at the bend (a dropout of the
// scan, as on fran360's forehead) leaves that answer as it was: the chord across the hole turns like the surface
// but spans the hole's missed rays, so it is no step onto another surface (before session 22 it read as one, and
// the point fell back to the profile's last sample, a sweep step below the edge).
TEST(ExtraPoints, AHoleWhereTheForeheadBendsIsNoStepOntoAnotherSurface) {
  const FaceFrame frame = boothFrame();
  const auto height = [](double, double y) { return y < 38.0 ? 0.0 : -1.3 * (y - 38.0); };
  const Mesh whole =
      keepFaces(heightField(-90, 90, -110, 70, 1.0, height), [](const Vector3d& c) { return c.y() < 60.0; });
  const Mesh holed =
      keepFaces(whole, [](const Vector3d& c) { return !(std::abs(c.x()) < 6 && c.y() > 38 && c.y() < 41.5); });
  ASSERT_LT(holed.F.rows(), whole.F.rows());
  std::array<Vector3d, 2> found;
  for (int k = 0; k < 2; ++k) {
    Mesh head = toRig(k == 0 ? whole : holed, frame);
    head.C.resize(0, 3);
    LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
    estimateExtraPoints(head, set);
    const Landmark& h = set[pt::kHairlineCentre];
    SCOPED_TRACE(k == 0 ? "whole" : "holed");
    EXPECT_TRUE(hasFlag(h, "proportions"));
    EXPECT_TRUE(hasFlag(h, "edge-refined"));
    found[static_cast<std::size_t>(k)] = set.faceMm(pt::kHairlineCentre);
    EXPECT_NEAR(found[static_cast<std::size_t>(k)].y(), 60.0 - 0.015 * interOcular(set), 0.3);
  }
  EXPECT_LT((found[0] - found[1]).norm(), 1e-6);
}

// The same forehead with two fragments past its end, as hair stands off fran360's forehead in layers: one 8 mm in
// front of the bent surface, up to y = 68 mm, the other 25 mm further back and lower (y 61-65), met by the sweep's
// later rays. The profile never reaches the proportional height (70 mm) and steps onto other surfaces, so no edge is
// refined; the point is the profile's highest hit, the nearest the scan comes to that height (before session 22:
// the last hit, whichever fragment the sweep met last; on fran360 it moved 1.5 mm in depth with the noise seed).
TEST(ExtraPoints, AProfileEndingPastStepsTakesItsHighestHit) {
  const FaceFrame frame = boothFrame();
  const auto height = [](double, double y) { return y < 38.0 ? 0.0 : -1.3 * (y - 38.0); };
  Mesh m = keepFaces(heightField(-90, 90, -110, 70, 1.0, height), [](const Vector3d& c) { return c.y() < 60.0; });
  for (const auto& [y0, y1, z] : {std::tuple{63.0, 68.0, -20.0}, std::tuple{61.0, 65.0, -45.0}}) {
    const Mesh f = heightField(-5, 5, y0, y1, 0.5, [z = z](double, double) { return z; });
    const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
    m.V.conservativeResize(nv + f.V.rows(), 3);
    m.V.bottomRows(f.V.rows()) = f.V;
    m.F.conservativeResize(nf + f.F.rows(), 3);
    m.F.bottomRows(f.F.rows()) = f.F.array() + static_cast<int>(nv);
  }
  Mesh head = toRig(m, frame);
  head.C.resize(0, 3);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  const Landmark& h = set[pt::kHairlineCentre];
  EXPECT_TRUE(hasFlag(h, "proportions"));
  EXPECT_FALSE(hasFlag(h, "edge-refined"));
  const Vector3d p = set.faceMm(pt::kHairlineCentre);
  EXPECT_NEAR(p.z(), -20.0, 1e-6);  // on the front fragment
  EXPECT_GT(p.y(), 66.5);           // within a sweep step of its top
  EXPECT_LE(p.y(), 68.0 + 1e-9);
}

TEST(ExtraPoints, WithoutColourTheHairlineIsFlagged) {
  const FaceFrame frame = boothFrame();
  Mesh head = toRig(sphereHead(75.0, 3), frame);
  head.C.resize(0, 3);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  estimateExtraPoints(head, set);
  EXPECT_TRUE(hasFlag(set[pt::kHairlineCentre], "no-colour"));
  EXPECT_LE(set[pt::kHairlineCentre].confidence, 0.25);
}

TEST(ExtraPoints, MalarIsTheCheekBumpApex) {
  // A plane face with a 6 mm Gaussian bump on each cheek, at different places on the two sides.
  const Vector2d bumpR(-32, -22), bumpL(30, -19);
  const auto h = [&](double x, double y) {
    const auto g = [&](const Vector2d& c) { return 6.0 * std::exp(-((x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y())) / (2 * 9.0)); };
    return g(bumpR) + g(bumpL);
  };
  const FaceFrame frame = boothFrame();
  const Mesh face = toRig(heightField(-90, 90, -110, 60, 1.0, h), frame);
  LandmarkSet set = landmarksOn(face, frame, syntheticLayout());
  estimateExtraPoints(face, set);
  const measure::ClosestPointQuery tree(face);
  for (const auto& [i, c] : {std::pair{pt::kMalarRight, bumpR}, std::pair{pt::kMalarLeft, bumpL}}) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    const Vector3d p = set.faceMm(i);
    EXPECT_NEAR(p.x(), c.x(), 1.0);
    EXPECT_NEAR(p.y(), c.y(), 1.0);
    EXPECT_NEAR(p.z(), 6.0, 0.3);
    EXPECT_TRUE(hasFlag(set[i], "prominence"));
    EXPECT_FALSE(hasFlag(set[i], "region-edge"));
    EXPECT_GT(set[i].confidence, 0.7);
    EXPECT_LT(tree.closest(set[i].rigMm).distance, 1e-6);
  }
}

// A cheek without a mound of its own whose prominence rises towards the mouth corners (a broad swelling centred on
// them, beyond the search region's lower corner): the prominence's maximum alone lies on the region's border there
// (the ICT scan's left malar point sat beside the mouth corner that way); the pull towards the typical place keeps
// the point below the eye, inside the region.
TEST(ExtraPoints, ASmoothCheekKeepsTheMalarPointBelowTheEye) {
  const auto h = [](double x, double y) {
    const auto g = [&](double cx) { return 4.0 * std::exp(-((x - cx) * (x - cx) + (y + 55) * (y + 55)) / (2 * 15.0 * 15.0)); };
    return g(-20) + g(20);
  };
  const FaceFrame frame = boothFrame();
  const Mesh face = toRig(heightField(-90, 90, -110, 60, 1.0, h), frame);
  for (const double pull : {0.0, ExtraPointParams{}.malarPriorPull}) {
    SCOPED_TRACE("pull " + std::to_string(pull));
    LandmarkSet set = landmarksOn(face, frame, syntheticLayout());
    ExtraPointParams params;
    params.malarPriorPull = pull;
    estimateExtraPoints(face, set, params);
    for (const auto& [i, sx] : {std::pair{pt::kMalarRight, -1.0}, std::pair{pt::kMalarLeft, 1.0}}) {
      SCOPED_TRACE(std::string(pointInfo(i).name));
      const Vector3d p = set.faceMm(i);
      // The layout's typical place: x = ∓33.8 (the eye centre 31 mm off the midline, a fifth of the way to the
      // canthus at 45), y = -27.8 (0.7 of the way from the lid, -4, to the alar base, -38).
      const double off = std::hypot(sx * p.x() - 33.8, p.y() + 27.8);
      if (pull == 0.0) {
        EXPECT_TRUE(hasFlag(set[i], "region-edge")) << "the case no longer needs the pull";
      } else {
        EXPECT_FALSE(hasFlag(set[i], "region-edge"));
        EXPECT_LT(off, 8.0) << p.transpose();
        EXPECT_GT(p.y(), -38.0);  // above the alar base
      }
    }
  }
}

// A smooth cheek, a 0.3 mm swelling at the typical place with 0.05 mm ripples on it (wavelength 10 mm) shifted by
// eighths of their period: the score's top is a plateau some 10 mm wide, and its highest cell moves with the ripples'
// phase (0.36 mm apart at most). Its centroid (ExtraPointParams::malarPlateau) moves 0.04 mm (the ICT head's left
// cheek over noise seeds: SD 0.78 -> 0.45 mm).
TEST(ExtraPoints, ASmoothCheeksMalarPointDoesNotFollowTheRipples) {
  const FaceFrame frame = boothFrame();
  const auto spread = [&](double plateau) {
    double worst = 0;
    std::vector<Vector3d> at;
    for (int k = 0; k < 8; ++k) {
      const double phase = 2.0 * std::numbers::pi * k / 8.0;
      const auto h = [&](double x, double y) {
        const double swell = 0.3 * std::exp(-((std::abs(x) - 33.8) * (std::abs(x) - 33.8) + (y + 27.8) * (y + 27.8)) /
                                            (2 * 15.0 * 15.0));
        const double w = 2.0 * std::numbers::pi / 10.0;
        return swell + 0.05 * std::sin(w * x + phase) * std::sin(w * y + phase);
      };
      const Mesh face = toRig(heightField(-90, 90, -110, 60, 1.0, h), frame);
      LandmarkSet set = landmarksOn(face, frame, syntheticLayout());
      ExtraPointParams params;
      params.malarPlateau = plateau;
      estimateExtraPoints(face, set, params);
      const Vector3d p = set.faceMm(pt::kMalarLeft);
      for (const Vector3d& q : at) worst = std::max(worst, (p - q).head<2>().norm());
      at.push_back(p);
    }
    return worst;
  };
  const double highest = spread(0.0), top = spread(ExtraPointParams{}.malarPlateau);
  RecordProperty("spread_highest_cell_mm", std::to_string(highest));
  RecordProperty("spread_plateau_centroid_mm", std::to_string(top));
  EXPECT_GT(highest, 0.25) << "the ripples no longer move the highest cell (0.36 mm): the case tests nothing";
  EXPECT_LT(top, 0.3 * highest) << "the centroid moved 0.04 mm";
}

TEST(ExtraPoints, FlatCheekIsLowConfidence) {
  const FaceFrame frame = boothFrame();
  const Mesh face = toRig(heightField(-90, 90, -110, 60, 2.0, [](double, double) { return 0.0; }), frame);
  LandmarkSet set = landmarksOn(face, frame, syntheticLayout());
  estimateExtraPoints(face, set);
  EXPECT_LT(set[pt::kMalarRight].confidence, 0.5);
  EXPECT_LT(set[pt::kMalarLeft].confidence, 0.5);
}

// ---- the ICT FaceKit head --------------------------------------------------------------------------------------

struct IctHead {
  Mesh mesh;                     // its own frame in mm: y up, z forward (= the face frame)
  std::vector<int> landmarkVertex;  // 68 vertex indices
};

const IctHead& ictHead() {
  static const IctHead head = [] {
    IctHead h;
    const std::string dir = std::string(FACEBOOTH_DATA_DIR) + "/scans/ict_facekit_neutral/";
    io::ReadOptions opt;
    opt.units = io::Units::Centimetres;
    h.mesh = io::readMesh(dir + "generic_neutral_mesh.obj", opt);
    std::ifstream in(dir + "landmark_vertex_indices.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("multipie68 68:", 0) != 0) continue;
      std::istringstream ss(line.substr(14));
      int v;
      while (ss >> v) h.landmarkVertex.push_back(v);
    }
    return h;
  }();
  return head;
}

LandmarkSet ictLandmarks(const Mesh& rigMesh, const FaceFrame& frame) {
  const auto& head = ictHead();
  EXPECT_EQ(head.landmarkVertex.size(), 68u);
  LandmarkSet set;
  set.frame = frame;
  set.hasFrame = true;
  for (int i = 0; i < kDetectedCount; ++i) {
    set[i].rigMm = rigMesh.V.row(head.landmarkVertex[static_cast<std::size_t>(i)]).transpose();
    set[i].source = Source::Detected;
    set[i].confidence = 1;
  }
  return set;
}

// Where each point must lie relative to the 68 points (face frame), and the two sides' points mirror images.
void expectPlausible(const LandmarkSet& set, const Mesh& rigMesh) {
  const double d = interOcularDistance(set);
  const auto P = [&](int i) { return set.faceMm(i); };
  const measure::ClosestPointQuery tree(rigMesh);
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    EXPECT_TRUE(set[i].usable());
    EXPECT_EQ(set[i].source, Source::Estimated);
    EXPECT_FALSE(set[i].flags.empty());
    EXPECT_LT(tree.closest(set[i].rigMm).distance, 1e-6) << "not on the mesh";
  }
  const Vector3d brow = 0.5 * (P(21) + P(22));
  const double xMid = P(27).x();
  // Hairline: above the brows by 0.6..1.6 d, in its vertical plane, behind the brow surface.
  EXPECT_NEAR(P(pt::kHairlineCentre).x(), xMid, 1.0);
  EXPECT_GT(P(pt::kHairlineCentre).y() - brow.y(), 0.6 * d);
  EXPECT_LT(P(pt::kHairlineCentre).y() - brow.y(), 1.6 * d);
  EXPECT_LT(P(pt::kHairlineCentre).z(), brow.z());
  EXPECT_NEAR(P(pt::kHairlineRight).x(), P(19).x(), 1.0);
  EXPECT_NEAR(P(pt::kHairlineLeft).x(), P(24).x(), 1.0);
  EXPECT_GT(P(pt::kHairlineRight).y() - P(19).y(), 0.5 * d);
  EXPECT_GT(P(pt::kHairlineLeft).y() - P(24).y(), 0.5 * d);
  for (const auto& [lobe, jaw, sx] : {std::tuple{pt::kEarlobeRight, 0, -1.0}, std::tuple{pt::kEarlobeLeft, 16, 1.0}}) {
    SCOPED_TRACE(std::string(pointInfo(lobe).name));
    EXPECT_TRUE(std::find(set[lobe].flags.begin(), set[lobe].flags.end(), "lobe-edge") != set[lobe].flags.end());
    EXPECT_GT(sx * P(lobe).x(), sx * P(jaw).x() - 0.1 * d);  // lateral to the jaw contour's end
    EXPECT_LT(P(lobe).y(), P(jaw).y());                       // below it
    EXPECT_GT(P(lobe).y(), P(8).y());                         // above menton
    EXPECT_LT(P(lobe).z(), P(jaw).z());                       // behind it
  }
  for (const auto& [malar, alar, canthus, sx] :
       {std::tuple{pt::kMalarRight, 31, 36, -1.0}, std::tuple{pt::kMalarLeft, 35, 45, 1.0}}) {
    SCOPED_TRACE(std::string(pointInfo(malar).name));
    EXPECT_GT(sx * P(malar).x(), sx * P(alar).x());
    EXPECT_LT(sx * P(malar).x(), sx * P(canthus).x());
    EXPECT_LT(P(malar).y(), std::min(P(40).y(), P(47).y()));
    EXPECT_GT(P(malar).y(), 0.5 * (P(48).y() + P(54).y()));
    EXPECT_FALSE(std::find(set[malar].flags.begin(), set[malar].flags.end(), "region-edge") != set[malar].flags.end());
  }
  EXPECT_TRUE(hasFlag(set[pt::kSubmental], "under-chin-profile"));
  EXPECT_NEAR(P(pt::kSubmental).x(), xMid, 1.0);
  EXPECT_LT(P(pt::kSubmental).y(), P(8).y());
  EXPECT_LT(P(pt::kSubmental).z(), P(8).z() - 0.2 * d);
  // Mirror consistency about the midline (the ICT head is symmetric).
  for (const auto& [r, l] : {std::pair{pt::kHairlineRight, pt::kHairlineLeft}, std::pair{pt::kEarlobeRight, pt::kEarlobeLeft},
                             std::pair{pt::kMalarRight, pt::kMalarLeft}}) {
    SCOPED_TRACE(std::string(pointInfo(r).name));
    EXPECT_NEAR(P(r).x() - xMid, -(P(l).x() - xMid), 2.0);
    EXPECT_NEAR(P(r).y(), P(l).y(), 2.0);
    EXPECT_NEAR(P(r).z(), P(l).z(), 2.0);
    EXPECT_NEAR(set[r].confidence, set[l].confidence, 0.1);
  }
}

TEST(ExtraPointsIct, PlausibleAndMirrorConsistent) {
  const auto& head = ictHead();
  FaceFrame own;  // its own frame (y up, z forward, x to the subject's left) is a face frame
  LandmarkSet set = ictLandmarks(head.mesh, own);
  ASSERT_LT(set.faceMm(36).x(), set.faceMm(45).x()) << "the subject's right eye must be at -x";
  estimateExtraPoints(head.mesh, set);
  expectPlausible(set, head.mesh);
  // No colour: the hairline from proportions, flagged, low confidence.
  EXPECT_TRUE(hasFlag(set[pt::kHairlineCentre], "no-colour"));
  EXPECT_LE(set[pt::kHairlineCentre].confidence, 0.25);
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    std::cout << "  " << pointInfo(i).name << " face " << set.faceMm(i).transpose() << " conf " << set[i].confidence
              << " flags";
    for (const auto& f : set[i].flags) std::cout << " " << f;
    std::cout << "\n";
  }
}

// The earlobe's side-view height map is anchored on the outer eye corners: moving them a fraction of the map's step
// in depth shifts every sample column. The lobe's lowest point is found between the map's rows and weighted over its
// columns, so it moves continuously, not by a column (before session 19: the middle of the run of columns on the
// lowest row, which jumped by a whole column of ~1.2 mm with the run's ends).
TEST(ExtraPointsIct, TheEarlobeDoesNotJumpWithTheSampleGrid) {
  const auto& head = ictHead();
  FaceFrame own;
  const LandmarkSet base = ictLandmarks(head.mesh, own);
  const double step = ExtraPointParams{}.profileStep * interOcularDistance(base);
  double worst = 0;
  std::vector<Vector3d> lobes[2];
  for (double f = 0; f < 1.0; f += 0.125) {
    LandmarkSet set = base;
    for (const int k : {36, 45}) set[k].rigMm.z() += f * step;
    estimateExtraPoints(head.mesh, set);
    for (int side = 0; side < 2; ++side) {
      const int i = side == 0 ? pt::kEarlobeRight : pt::kEarlobeLeft;
      ASSERT_TRUE(hasFlag(set[i], "lobe-edge")) << f;
      if (!lobes[side].empty()) worst = std::max(worst, (set.faceMm(i) - lobes[side].back()).norm());
      lobes[side].push_back(set.faceMm(i));
    }
  }
  RecordProperty("largest_move_per_eighth_step_mm", std::to_string(worst));
  EXPECT_LT(worst, 0.4 * step);
  // Its lower outline runs 22 mm front to back: a lobe must run earMinLength (0.15 d, 9.4 mm here); asked for 0.4 d
  // (25 mm) the same edge is no lobe.
  ExtraPointParams strict;
  strict.earMinLength = 0.4;
  LandmarkSet set = base;
  estimateExtraPoints(head.mesh, set, strict);
  EXPECT_TRUE(hasFlag(set[pt::kEarlobeLeft], "ear-not-found"));
  EXPECT_TRUE(hasFlag(set[pt::kEarlobeRight], "ear-not-found"));
  strict.earMinLength = 1.5;
  EXPECT_THROW(estimateExtraPoints(head.mesh, set, strict), InvalidInputError);
}

TEST(ExtraPointsIct, SeatedInTheRigGivesTheSameFacePoints) {
  // The head seated in the booth (y down, z away from the camera, 500 mm) and turned 15° about the vertical: the
  // points in the face frame must not change (every search is done in the face frame).
  const auto& head = ictHead();
  FaceFrame own;
  LandmarkSet ref = ictLandmarks(head.mesh, own);
  estimateExtraPoints(head.mesh, ref);

  FaceFrame frame;  // face = R·rig + t
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(15.0 * kPi / 180, Vector3d::UnitY()).toRotationMatrix();
  frame.R = yaw * Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
  frame.t = Vector3d(3, -20, 610);
  Mesh rig = head.mesh;
  for (Eigen::Index i = 0; i < rig.V.rows(); ++i) rig.V.row(i) = frame.toRig(rig.V.row(i).transpose()).transpose();
  LandmarkSet set = ictLandmarks(rig, frame);
  estimateExtraPoints(rig, set);
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    EXPECT_LT((set.faceMm(i) - ref.faceMm(i)).norm(), 0.05);
    EXPECT_EQ(set[i].flags, ref[i].flags);
  }
}

TEST(ExtraPointsIct, PaintedHairIsFoundOnTheHead) {
  // Vertex colours on the ICT head: skin below y = 115 mm on the forehead, dark hair above. The head is seated in
  // the booth (600 mm in front of the centre camera at the rig origin): colours are judged only where that camera
  // sees the surface squarely enough (minColourViewCos).
  const auto& head = ictHead();
  const double hairY = 115.0;
  Vector3d eyes = Vector3d::Zero();  // the camera at eye height
  for (int i = 36; i < 48; ++i) eyes += head.mesh.V.row(head.landmarkVertex[static_cast<std::size_t>(i)]).transpose() / 12;
  FaceFrame frame;  // face = R·rig + t: the rig origin at (eyes.x, eyes.y, eyes.z + 600) in the head's frame
  frame.R = Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
  frame.t = Vector3d(eyes.x(), eyes.y(), eyes.z() + 600);
  Mesh m = head.mesh;
  m.C.resize(m.V.rows(), 3);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const bool hair = head.mesh.V(i, 1) >= hairY;
    m.C.row(i) = hair ? rgb(70 + noise(rng), 50 + noise(rng), 35 + noise(rng))
                      : rgb(215 + noise(rng), 170 + noise(rng), 150 + noise(rng));
    m.V.row(i) = frame.toRig(head.mesh.V.row(i).transpose()).transpose();
  }
  LandmarkSet set = ictLandmarks(m, frame);
  estimateExtraPoints(m, set);
  for (const int i : {pt::kHairlineCentre, pt::kHairlineRight, pt::kHairlineLeft}) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    EXPECT_TRUE(hasFlag(set[i], "texture-boundary"));
    EXPECT_NEAR(set.faceMm(i).y(), hairY, 2.5);
    EXPECT_GT(set[i].confidence, 0.6);
  }
}

// ---- bad inputs and overrides ----------------------------------------------------------------------------------

TEST(ExtraPoints, BadInputsAreRefusedWithAClearError) {
  const FaceFrame frame = boothFrame();
  const Mesh face = toRig(heightField(-90, 90, -110, 60, 3.0, [](double, double) { return 0.0; }), frame);
  const LandmarkSet good = landmarksOn(face, frame, syntheticLayout());
  const auto expectThrow = [&](LandmarkSet set, const Mesh& mesh, const ExtraPointParams& params,
                               const std::string& needle) {
    try {
      estimateExtraPoints(mesh, set, params);
      ADD_FAILURE() << "no exception, expected one naming " << needle;
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  LandmarkSet noFrame = good;
  noFrame.hasFrame = false;
  expectThrow(noFrame, face, {}, "no face frame");
  LandmarkSet tiny = good;  // points in metres instead of mm
  for (auto& p : tiny.points) p.rigMm *= 0.001;
  tiny.frame.t *= 0.001;
  expectThrow(tiny, face, {}, "inter-ocular distance");
  LandmarkSet badFrame = good;
  badFrame.frame.R(0, 0) = 2;
  expectThrow(badFrame, face, {}, "not a rotation");
  ExtraPointParams badStep;
  badStep.profileStep = 0;
  expectThrow(good, face, badStep, "profileStep");
  ExtraPointParams badFraction;
  badFraction.hairFraction = 0.2;
  expectThrow(good, face, badFraction, "hairFraction");
  ExtraPointParams badPatch;
  badPatch.hairPatchHalfWidth = -0.1;
  expectThrow(good, face, badPatch, "hairPatchHalfWidth");
  ExtraPointParams badViewCos;
  badViewCos.minColourViewCos = 1.5;
  expectThrow(good, face, badViewCos, "minColourViewCos");
  ExtraPointParams badPrior;
  badPrior.malarPriorRadius = 0;
  expectThrow(good, face, badPrior, "malarPriorRadius");
  ExtraPointParams badPlateau;
  badPlateau.malarPlateau = -0.001;
  expectThrow(good, face, badPlateau, "malarPlateau");
  ExtraPointParams badBackdrop;
  badBackdrop.earBackdrop = 0;
  expectThrow(good, face, badBackdrop, "earBackdrop");
  expectThrow(good, Mesh{}, {}, "");
  // A tree of another mesh.
  const Mesh other = heightField(-10, 10, -10, 10, 5.0, [](double, double) { return 0.0; });
  const measure::ClosestPointQuery otherTree(other);
  LandmarkSet set = good;
  EXPECT_THROW(estimateExtraPoints(face, otherTree, set), InvalidInputError);
}

// A detected point that is missing costs only the extra points built from it: those are missing and flagged
// with what they needed, a warning names them, and every other extra point is estimated as without the gap.
TEST(ExtraPoints, AMissingInputPointCostsOnlyThePointsThatNeedIt) {
  const FaceFrame frame = boothFrame();
  // A flat face (cheap: the point is what is missing, not where the estimates land).
  const Mesh head = toRig(heightField(-90, 90, -110, 60, 3.0, [](double, double) { return 0.0; }), frame);
  const measure::ClosestPointQuery tree(head);
  const LandmarkSet full = [&] {
    LandmarkSet s = landmarksOn(head, frame, syntheticLayout());
    estimateExtraPoints(head, tree, s);
    return s;
  }();
  const auto countWarnings = [](const LandmarkSet& s, const std::string& code) {
    return std::count_if(s.warnings.begin(), s.warnings.end(), [&](const auto& w) { return w.code == code; });
  };
  EXPECT_EQ(countWarnings(full, "extra-points-missing"), 0);
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) EXPECT_TRUE(full[i].usable()) << i;

  // Menton (8) not finite: the submental point is missing, the other seven are the same as before.
  LandmarkSet noMenton = landmarksOn(head, frame, syntheticLayout());
  noMenton[8].rigMm.x() = std::numeric_limits<double>::quiet_NaN();
  ASSERT_NO_THROW(estimateExtraPoints(head, tree, noMenton));
  EXPECT_EQ(noMenton[pt::kSubmental].source, Source::Missing);
  EXPECT_EQ(noMenton[pt::kSubmental].confidence, 0.0);
  EXPECT_TRUE(hasFlag(noMenton[pt::kSubmental], "not-found"));
  EXPECT_TRUE(hasFlag(noMenton[pt::kSubmental], "needs-menton"));
  for (int i = pt::kHairlineCentre; i < pt::kSubmental; ++i) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    ASSERT_TRUE(noMenton[i].usable());
    EXPECT_LT((noMenton[i].rigMm - full[i].rigMm).norm(), 1.0);
  }
  ASSERT_EQ(countWarnings(noMenton, "extra-points-missing"), 1);
  const auto w = std::find_if(noMenton.warnings.begin(), noMenton.warnings.end(),
                              [](const auto& x) { return x.code == "extra-points-missing"; });
  EXPECT_NE(w->message.find("submental"), std::string::npos) << w->message;

  // Subnasale (33) missing: the three hairline points (their height is the middle third), the rest estimated.
  LandmarkSet noSubnasale = landmarksOn(head, frame, syntheticLayout());
  noSubnasale[33] = Landmark{};
  ASSERT_NO_THROW(estimateExtraPoints(head, tree, noSubnasale));
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    const bool hairline = i <= pt::kHairlineLeft;
    EXPECT_EQ(noSubnasale[i].usable(), !hairline);
    if (hairline) {
      EXPECT_TRUE(hasFlag(noSubnasale[i], "needs-subnasale"));
    }
  }
  // Pronasale (30) missing: only one of the midline points, nothing is lost.
  LandmarkSet noTip = landmarksOn(head, frame, syntheticLayout());
  noTip[30] = Landmark{};
  ASSERT_NO_THROW(estimateExtraPoints(head, tree, noTip));
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) EXPECT_TRUE(noTip[i].usable()) << i;

  // An eye point missing: no scale, so no extra point, a warning, and still no exception.
  LandmarkSet noEye = landmarksOn(head, frame, syntheticLayout());
  noEye[40] = Landmark{};
  ASSERT_NO_THROW(estimateExtraPoints(head, tree, noEye));
  for (int i = pt::kHairlineCentre; i <= pt::kSubmental; ++i) {
    EXPECT_EQ(noEye[i].source, Source::Missing) << i;
    EXPECT_TRUE(hasFlag(noEye[i], "not-found")) << i;
  }
  EXPECT_EQ(countWarnings(noEye, "extra-points-missing"), 1);
}

TEST(ExtraPoints, ManualPointsAreKeptAndNoEarsAreFlagged) {
  const FaceFrame frame = boothFrame();
  const Mesh head = toRig(sphereHead(75.0, 4), frame);
  LandmarkSet set = landmarksOn(head, frame, syntheticLayout());
  set[pt::kMalarLeft].source = Source::Manual;
  set[pt::kMalarLeft].confidence = 1;
  set[pt::kMalarLeft].rigMm = Vector3d(1, 2, 3);
  estimateExtraPoints(head, set);
  EXPECT_EQ(set[pt::kMalarLeft].source, Source::Manual);
  EXPECT_EQ(set[pt::kMalarLeft].rigMm, Vector3d(1, 2, 3));
  // A sphere has no ears and no neck: earlobes and submental from proportions, flagged, low confidence, on it.
  const measure::ClosestPointQuery tree(head);
  for (const int i : {pt::kEarlobeRight, pt::kEarlobeLeft, pt::kSubmental}) {
    SCOPED_TRACE(std::string(pointInfo(i).name));
    EXPECT_TRUE(hasFlag(set[i], "proportions"));
    EXPECT_LT(set[i].confidence, 0.25);
    EXPECT_GT(set[i].confidence, 0.0);
    EXPECT_LT(tree.closest(set[i].rigMm).distance, 1e-6);
  }
  EXPECT_TRUE(hasFlag(set[pt::kEarlobeRight], "ear-not-found"));
}

}  // namespace
}  // namespace facebooth::landmarks
