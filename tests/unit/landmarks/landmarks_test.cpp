// The landmark core without dlib: the point table, the face frame on exact synthetic faces, lifting of mock
// detections onto analytic meshes (exactness, visibility/occlusion, disagreeing views, holes), manual overrides,
// landmarks.json and findLandmarks' decisions (no face, too small, two faces, side views, closed eyes).
#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"
#include "facebooth/landmarks/lifting.hpp"
#include "facebooth/landmarks/manual.hpp"
#include "facebooth/landmarks/points.hpp"
#include "synthetic_face.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

namespace facebooth::landmarks {
namespace {

using testing::arcRig;
using testing::faceDepth;
using testing::faceMesh;
using testing::facePlan;
using testing::onFace;
namespace fs = std::filesystem;

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
bool hasWarning(const LandmarkSet& set, const std::string& code) {
  return std::any_of(set.warnings.begin(), set.warnings.end(), [&](const auto& w) { return w.code == code; });
}

// ---------------------------------------------------------------------------------------------------------- table
TEST(PointTable, NamesIdsAndSides) {
  EXPECT_EQ(pointIndex("nasion"), pt::kNasion);
  EXPECT_EQ(pointIndex("pronasale"), pt::kPronasale);
  EXPECT_EQ(pointIndex("subnasale"), pt::kSubnasale);
  EXPECT_EQ(pointIndex("cheilion_r"), pt::kCheilionRight);
  EXPECT_EQ(pointInfo(pt::kEarlobeLeft).paperId, 71);
  EXPECT_EQ(pointInfo(pt::kEarlobeLeft).side, Side::Left);
  EXPECT_EQ(pointIndexOfPaperId(71, Side::Right), pt::kEarlobeRight);
  EXPECT_EQ(pointIndexOfPaperId(73), pt::kSubmental);
  EXPECT_EQ(pointIndexOfPaperId(30), pt::kPronasale);
  EXPECT_THROW(pointIndex("nasio"), InvalidInputError);
  EXPECT_THROW(pointInfo(kPointCount), InvalidInputError);
  EXPECT_THROW(pointIndexOfPaperId(71), InvalidInputError);  // bilateral: needs a side
  for (int i = 0; i < kPointCount; ++i) EXPECT_EQ(pointTable()[static_cast<std::size_t>(i)].index, i);
}

TEST(PointTable, MirrorPairs) {
  const std::pair<int, int> expected[] = {{0, 16},
                                          {8, 8},
                                          {17, 26},
                                          {21, 22},
                                          {27, 27},
                                          {31, 35},
                                          {33, 33},
                                          {36, 45},
                                          {39, 42},
                                          {40, 47},
                                          {41, 46},
                                          {48, 54},
                                          {55, 59},
                                          {57, 57},
                                          {60, 64},
                                          {65, 67},
                                          {66, 66},
                                          {pt::kEarlobeRight, pt::kEarlobeLeft},
                                          {pt::kMalarRight, pt::kMalarLeft},
                                          {pt::kHairlineRight, pt::kHairlineLeft},
                                          {pt::kSubmental, pt::kSubmental}};
  for (auto [a, b] : expected) {
    EXPECT_EQ(mirrorIndex(a), b) << a;
    EXPECT_EQ(mirrorIndex(b), a) << b;
  }
  for (int i = 0; i < kPointCount; ++i) EXPECT_EQ(mirrorIndex(mirrorIndex(i)), i);
  EXPECT_THROW(mirrorIndex(-1), InvalidInputError);
  EXPECT_FALSE(faceFrameDependsOn(3));
  EXPECT_TRUE(faceFrameDependsOn(pt::kNasion));
  EXPECT_FALSE(faceFrameDependsOn(pt::kMalarLeft));
}

// ---------------------------------------------------------------------------------------------------- face frame
// The synthetic face's 68 points exactly on its analytic surface (mirror-symmetric about rig x = 0).
LandmarkSet analyticFace() {
  LandmarkSet set;
  const auto plan = facePlan();
  for (int i = 0; i < kDetectedCount; ++i) {
    const auto& xy = plan[static_cast<std::size_t>(i)];
    set[i].rigMm = Eigen::Vector3d(xy.x(), xy.y(), 500 + faceDepth(xy.x(), xy.y()));
    set[i].source = Source::Detected;
    set[i].confidence = 0.9;
  }
  return set;
}

// The frame fitFaceFrame must give for a face symmetric about the plane x·n = c, by its definition.
FaceFrame expectedFrame(const LandmarkSet& set, const Eigen::Vector3d& n, double c) {
  const Eigen::Vector3d up0 = set[pt::kNasion].rigMm - set[pt::kSubnasale].rigMm;
  const Eigen::Vector3d y = (up0 - up0.dot(n) * n).normalized();
  const Eigen::Vector3d origin = set[pt::kNasion].rigMm - (n.dot(set[pt::kNasion].rigMm) - c) * n;
  FaceFrame f;
  f.R.row(0) = n.transpose();
  f.R.row(1) = y.transpose();
  f.R.row(2) = n.cross(y).transpose();
  f.t = -f.R * origin;
  return f;
}

TEST(FaceFrame, ExactOnASymmetricFace) {
  const LandmarkSet set = analyticFace();
  FaceFrameReport report;
  const FaceFrame f = fitFaceFrame(set, {}, &report);
  const FaceFrame e = expectedFrame(set, Eigen::Vector3d::UnitX(), 0.0);
  EXPECT_LT((f.R - e.R).norm(), 1e-9);
  EXPECT_LT((f.t - e.t).norm(), 1e-9);
  // The convention: x rig +x (subject's right -> left), y up (rig -y), z toward the camera (rig -z), right-handed.
  EXPECT_GT(f.R.row(0).dot(Eigen::RowVector3d::UnitX()), 0.999999);
  EXPECT_LT(f.R.row(1).dot(Eigen::RowVector3d::UnitY()), -0.9);
  EXPECT_LT(f.R.row(2).dot(Eigen::RowVector3d::UnitZ()), -0.3);
  EXPECT_NEAR(f.R.determinant(), 1.0, 1e-12);
  EXPECT_LT(f.toFace(set[pt::kNasion].rigMm).norm(), 1e-9);  // origin at the nasion
  EXPECT_GT(f.toFace(set[pt::kPronasale].rigMm).z(), 5.0);   // the nose tip sticks out (+z)
  EXPECT_GT(f.toFace(set[pt::kExocanthionLeft].rigMm).x(), 30.0);
  for (int i = 17; i < kDetectedCount; ++i) {  // mirror images in the face frame: x -> -x, same y, z
    const Eigen::Vector3d a = f.toFace(set[i].rigMm), b = f.toFace(set[mirrorIndex(i)].rigMm);
    EXPECT_NEAR(a.x(), -b.x(), 1e-9);
    EXPECT_NEAR(a.y(), b.y(), 1e-9);
    EXPECT_NEAR(a.z(), b.z(), 1e-9);
  }
  EXPECT_EQ(report.pairsUsed, 21);
  EXPECT_EQ(report.midlineUsed, 9);
  EXPECT_LT(report.planeRmsMm, 1e-9);
  EXPECT_LT(report.mirrorRmsMm, 1e-9);
  EXPECT_EQ(report.upFrom, "nasion-subnasale");
}

TEST(FaceFrame, FollowsARigidMotionExactly) {
  // The same face moved rigidly (a yawed, pitched, rolled head elsewhere in the booth): every point keeps its face
  // coordinates, and the axes are the moved ones.
  const LandmarkSet base = analyticFace();
  const FaceFrame f0 = fitFaceFrame(base);
  const Eigen::Matrix3d Q =
      (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Vector3d s(12, -30, 40);
  LandmarkSet moved = base;
  for (int i = 0; i < kDetectedCount; ++i) moved[i].rigMm = Q * base[i].rigMm + s;
  const FaceFrame f1 = fitFaceFrame(moved);
  for (int i = 0; i < kDetectedCount; ++i) {
    EXPECT_LT((f1.toFace(moved[i].rigMm) - f0.toFace(base[i].rigMm)).norm(), 1e-9) << i;
  }
  EXPECT_LT((f1.R - f0.R * Q.transpose()).norm(), 1e-9);
}

TEST(FaceFrame, MirroredFaceGivesTheMirroredPoints) {
  // Reflecting the face (x -> -x) and swapping the left/right labels gives the same face: same face coordinates.
  const LandmarkSet base = analyticFace();
  LandmarkSet mirrored = base;
  for (int i = 0; i < kDetectedCount; ++i) {
    Eigen::Vector3d p = base[mirrorIndex(i)].rigMm;
    p.x() = -p.x();
    mirrored[i].rigMm = p;
  }
  const FaceFrame f0 = fitFaceFrame(base), f1 = fitFaceFrame(mirrored);
  for (int i = 0; i < kDetectedCount; ++i) {
    EXPECT_LT((f1.toFace(mirrored[i].rigMm) - f0.toFace(base[i].rigMm)).norm(), 1e-9) << i;
  }
}

TEST(FaceFrame, DropsAnAsymmetricPairAndFallsBack) {
  LandmarkSet set = analyticFace();
  set[pt::kCheilionRight].rigMm.x() += 12.0;  // a badly placed mouth corner
  FaceFrameReport report;
  const FaceFrame f = fitFaceFrame(set, {}, &report);
  const FaceFrame e = expectedFrame(analyticFace(), Eigen::Vector3d::UnitX(), 0.0);
  ASSERT_EQ(report.droppedPairs.size(), 1u);
  EXPECT_EQ(report.droppedPairs[0], pt::kCheilionRight);
  EXPECT_LT((f.R - e.R).norm(), 1e-9);
  EXPECT_LT((f.t - e.t).norm(), 1e-9);

  // No subnasale: up from the eye and mouth corners; no nasion: origin from the inner eye corners.
  LandmarkSet partial = analyticFace();
  partial[pt::kSubnasale] = Landmark{};
  partial[pt::kNasion] = Landmark{};
  const FaceFrame g = fitFaceFrame(partial, {}, &report);
  EXPECT_EQ(report.upFrom, "eyes-mouth");
  EXPECT_GT(g.R.row(0).dot(Eigen::RowVector3d::UnitX()), 0.999999);
  EXPECT_NEAR(g.toFace(0.5 * (partial[39].rigMm + partial[42].rigMm)).norm(), 0.0, 1e-9);

  LandmarkSet empty;
  EXPECT_THROW(fitFaceFrame(empty), InvalidInputError);
}

// ------------------------------------------------------------------------------------------------------- lifting
std::vector<ViewDetection> project(const calib::Rig& rig, const std::array<Eigen::Vector3d, kDetectedCount>& pts,
                                   const std::vector<std::string>& cams) {
  std::vector<ViewDetection> out;
  for (const auto& name : cams) {
    const auto it = std::find_if(rig.cameras.begin(), rig.cameras.end(), [&](const auto& c) { return c.name == name; });
    ViewDetection v{name, {}, name == "centre"};
    for (int i = 0; i < kDetectedCount; ++i)
      v.face.points[static_cast<std::size_t>(i)] = calib::project(*it, pts[static_cast<std::size_t>(i)]);
    out.push_back(v);
  }
  return out;
}

std::array<Eigen::Vector3d, kDetectedCount> truthOnMesh() {
  std::array<Eigen::Vector3d, kDetectedCount> t{};
  const auto plan = facePlan();
  for (int i = 0; i < kDetectedCount; ++i) t[static_cast<std::size_t>(i)] = onFace(plan[static_cast<std::size_t>(i)]);
  return t;
}

class Lifting : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tree_ = new measure::ClosestPointQuery(faceMesh()); }
  static void TearDownTestSuite() { delete tree_; }
  static measure::ClosestPointQuery* tree_;
  calib::Rig rig_ = arcRig();
};
measure::ClosestPointQuery* Lifting::tree_ = nullptr;

TEST_F(Lifting, MeshIsWoundOutward) {
  for (int f = 0; f < tree_->faceCount(); f += 997) EXPECT_LT(tree_->faceNormal(f).z(), 0.0);
}

TEST_F(Lifting, ProjectionsOfMeshPointsLiftExactly) {
  const auto truth = truthOnMesh();
  const LandmarkSet set = liftDetections(*tree_, rig_, project(rig_, truth, {"centre", "left", "right"}));
  for (int i = 0; i < kDetectedCount; ++i) {
    ASSERT_TRUE(set[i].usable()) << i;
    EXPECT_LT((set[i].rigMm - truth[static_cast<std::size_t>(i)]).norm(), 1e-4) << i;
    EXPECT_EQ(set[i].source, Source::Detected);
    EXPECT_GT(set[i].confidence, 0.0);
    EXPECT_LE(set[i].confidence, 1.0);
    EXPECT_TRUE(has(set[i].views, "centre")) << i;
    EXPECT_FALSE(has(set[i].flags, "views-disagree")) << i;
  }
  // Inner points are seen by more than one camera; the jaw contour uses the centre view alone.
  EXPECT_EQ(set[pt::kNasion].views.size(), 3u);
  EXPECT_GE(set[pt::kExocanthionRight].views.size(), 2u);
  EXPECT_EQ(set[3].views, std::vector<std::string>{"centre"});
  EXPECT_LT(set[3].confidence, set[pt::kNasion].confidence);
  for (int i = kDetectedCount; i < kPointCount; ++i) EXPECT_FALSE(set[i].usable());
  EXPECT_FALSE(set.hasFrame);
  EXPECT_TRUE(set.warnings.empty());
}

TEST_F(Lifting, OutlierViewIsDroppedAndFlagged) {
  const auto truth = truthOnMesh();
  auto dets = project(rig_, truth, {"centre", "left", "right"});
  dets[2].face.points[pt::kPronasale] += Eigen::Vector2d(0, 30);  // the right view misplaces the nose tip ~13 mm
  const LandmarkSet set = liftDetections(*tree_, rig_, dets);
  const Landmark& tip = set[pt::kPronasale];
  EXPECT_LT((tip.rigMm - truth[pt::kPronasale]).norm(), 1e-4);
  EXPECT_TRUE(has(tip.flags, "views-disagree"));
  EXPECT_FALSE(has(tip.views, "right"));
  EXPECT_EQ(tip.views.size(), 2u);
  EXPECT_LT(tip.confidence, set[pt::kNasion].confidence);
  EXPECT_FALSE(hasWarning(set, "views-disagree"));  // one point: normal for dlib across views, flagged only

  // Most points off in one view (a knocked camera): a warning.
  for (auto& p : dets[2].face.points) p += Eigen::Vector2d(0, 30);
  EXPECT_TRUE(hasWarning(liftDetections(*tree_, rig_, dets), "views-disagree"));
}

TEST(LiftingScenes, OccludedInASideViewIsNotUsedThere) {
  // A plane z = 500 with a tall fin (x in [-1, 1], 40 mm toward the cameras): a point at x = +8 behind the fin as
  // seen from the left camera (at rig -x). The left "detection" is where the point projects (what a shape model
  // predicts for an occluded point); its ray hits the fin.
  Mesh m;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  auto quad = [&](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c, Eigen::Vector3d d) {
    const int k = static_cast<int>(V.size());
    V.insert(V.end(), {a, b, c, d});
    F.emplace_back(k, k + 1, k + 2);
    F.emplace_back(k, k + 2, k + 3);
  };
  // Plane, wound so its normal points to -z (toward the cameras).
  quad({-100, -100, 500}, {-100, 100, 500}, {100, 100, 500}, {100, -100, 500});
  quad({-1, -60, 460}, {-1, 60, 460}, {1, 60, 460}, {1, -60, 460});    // fin front
  quad({-1, -60, 500}, {-1, 60, 500}, {-1, 60, 460}, {-1, -60, 460});  // fin side toward -x
  quad({1, -60, 460}, {1, 60, 460}, {1, 60, 500}, {1, -60, 500});      // fin side toward +x
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t k = 0; k < V.size(); ++k) m.V.row(static_cast<Eigen::Index>(k)) = V[k].transpose();
  for (std::size_t k = 0; k < F.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = F[k].transpose();
  const measure::ClosestPointQuery tree(m);
  const calib::Rig rig = arcRig();
  ASSERT_LT(tree.faceNormal(0).z(), 0.0);
  ASSERT_LT(tree.faceNormal(4).x(), 0.0);

  std::array<Eigen::Vector3d, kDetectedCount> pts{};
  for (int i = 0; i < kDetectedCount; ++i) pts[static_cast<std::size_t>(i)] = {20.0 + 0.5 * i, -30.0 + i, 500};
  const Eigen::Vector3d hidden(8, 10, 500);
  pts[pt::kPronasale] = hidden;
  const auto dets = project(rig, pts, {"centre", "left", "right"});
  // The left ray of the hidden point really does hit the fin.
  const calib::Ray leftRay = calib::pixelRay(rig.cameras[0], dets[1].face.points[pt::kPronasale]);
  ASSERT_LT(tree.firstHit(leftRay.origin, leftRay.direction).point.z(), 499.0);

  const LandmarkSet set = liftDetections(tree, rig, dets);
  const Landmark& p = set[pt::kPronasale];
  EXPECT_LT((p.rigMm - hidden).norm(), 1e-4);
  EXPECT_EQ(p.views, (std::vector<std::string>{"centre", "right"}));
  EXPECT_FALSE(has(p.flags, "views-disagree"));  // excluded as not visible, not as an outlier
}

// The largest distance between consecutive points of a walk (a point lifted at each step of a moving scene).
struct LargestStep {
  double mm = 0;
  Eigen::Vector3d last = Eigen::Vector3d::Constant(std::nan(""));
  void add(const Eigen::Vector3d& p) {
    if (last.allFinite()) mm = std::max(mm, (p - last).norm());
    last = p;
  }
};

// Appends the quad (corners in order round it) to the mesh as two triangles facing n.
void appendQuad(Mesh& m, const std::array<Eigen::Vector3d, 4>& corners, const Eigen::Vector3d& n) {
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  m.V.conservativeResize(nv + 4, 3);
  for (int k = 0; k < 4; ++k) m.V.row(nv + k) = corners[static_cast<std::size_t>(k)].transpose();
  m.F.conservativeResize(nf + 2, 3);
  const int v = static_cast<int>(nv);
  if ((corners[1] - corners[0]).cross(corners[2] - corners[0]).dot(n) > 0) {
    m.F.row(nf) << v, v + 1, v + 2;
    m.F.row(nf + 1) << v, v + 2, v + 3;
  } else {
    m.F.row(nf) << v, v + 2, v + 1;
    m.F.row(nf + 1) << v, v + 3, v + 2;
  }
}

TEST(LiftingScenes, HoleFallsBackToALocalSurfaceFit) {
  // A 3 mm hole around the brow point 19 (every camera's ray to it goes through the hole) and, behind the face, a
  // wall whose outside faces away from the cameras (the inside of the back of a head).
  const Eigen::Vector2d at = facePlan()[19];
  Mesh m = faceMesh(1.0, [&](const Eigen::Vector3d& c) { return (c.head<2>() - at).norm() > 3.0; });
  const Eigen::Index nf = m.F.rows();
  appendQuad(m, {{{-200, -200, 600}, {200, -200, 600}, {200, 200, 600}, {-200, 200, 600}}}, Eigen::Vector3d::UnitZ());
  const measure::ClosestPointQuery tree(m);
  ASSERT_GT(tree.faceNormal(int(nf)).z(), 0.0);  // faces away from the cameras

  const calib::Rig rig = arcRig();
  auto truth = truthOnMesh();
  const Eigen::Vector3d exact(at.x(), at.y(), 500 + faceDepth(at.x(), at.y()));
  truth[19] = exact;
  const LandmarkSet set = liftDetections(tree, rig, project(rig, truth, {"centre", "left", "right"}));
  const Landmark& p = set[19];
  EXPECT_EQ(p.source, Source::Estimated);
  EXPECT_TRUE(has(p.flags, "hole-fallback"));
  EXPECT_LE(p.confidence, 0.4);
  EXPECT_GT(p.confidence, 0.0);
  EXPECT_LT((p.rigMm - exact).norm(), 0.3);  // the fitted plane, not the wall 100 mm behind
  EXPECT_TRUE(hasWarning(set, "point-on-hole"));
  EXPECT_LT((set[20].rigMm - truth[20]).norm(), 1e-4);  // its neighbours are untouched

  // A ray that meets nothing at all gives a Missing point, not garbage.
  const Landmark none = castOntoMesh(tree, {{0, 0, 0}, {0, -1, 0}}, std::nan(""));
  EXPECT_EQ(none.source, Source::Missing);
  EXPECT_FALSE(none.usable());
}

// A hole around the brow point 19 whose rim recedes 0.25 mm a step, from 4 to 14 mm in radius (a noise seed's scan
// ends a little sooner at an unlit edge): the hole fit moves smoothly, at most 0.15 mm a step. A disc with few points
// blends into the next radius's fit, all of it at the minimum of 8. Switching from one disc to the next at that
// minimum, the point jumped 0.11 mm at 5.25 mm and 0.34 mm at 10.5 mm: on a curved surface the planes through two
// rings lie at different depths.
// The brow point 19 on the synthetic face, seen by the centre camera, and the face with a hole of that radius around
// it (the two hole-growing scenes below).
struct BrowHole {
  Eigen::Vector2d at = facePlan()[19];
  calib::Rig rig = arcRig();
  std::array<Eigen::Vector3d, kDetectedCount> truth = truthOnMesh();
  std::vector<ViewDetection> detections;
  BrowHole() {
    truth[19] = Eigen::Vector3d(at.x(), at.y(), 500 + faceDepth(at.x(), at.y()));
    detections = project(rig, truth, {"centre"});
  }
  Mesh mesh(double radius) const {
    return faceMesh(1.0, [&](const Eigen::Vector3d& c) { return (c.head<2>() - at).norm() > radius; });
  }
};

TEST(LiftingScenes, AHoleFitMovesSmoothlyAsTheHoleGrows) {
  const BrowHole scene;
  LargestStep step;
  for (double radius = 4.0; radius <= 14.0 + 1e-9; radius += 0.25) {
    const measure::ClosestPointQuery tree(scene.mesh(radius));
    const Landmark p = liftDetections(tree, scene.rig, scene.detections)[19];
    ASSERT_TRUE(has(p.flags, "hole-fallback")) << radius;
    step.add(p.rigMm);
  }
  RecordProperty("max_step_mm", std::to_string(step.mm));
  EXPECT_LT(step.mm, 0.25);
}

// The same hole grown from 2 to 14 mm in radius: the fit's confidence says how far it reaches past the scan. 0.4 while
// the rim lies within 3 mm of the fit (an eye's, a nostril's opening), falling smoothly to 0.2 at 10 mm (past the
// scan's edge: fran360's unlit jaw fits lie 6-15 mm from the scan, 13-30 mm from the truth's points), flag and
// warning "beyond-scan" from 6.5 mm. Before session 28 every fit had 0.4.
TEST(LiftingScenes, AHoleFitsConfidenceFallsAsItReachesPastTheScan) {
  const BrowHole scene;
  double last = 0.4;
  for (double radius = 2.0; radius <= 14.0 + 1e-9; radius += 0.5) {
    const measure::ClosestPointQuery tree(scene.mesh(radius));
    const LandmarkSet set = liftDetections(tree, scene.rig, scene.detections);
    const Landmark& p = set[19];
    ASSERT_TRUE(has(p.flags, "hole-fallback")) << radius;
    const double gap = (tree.closest(p.rigMm, 100.0).point - p.rigMm).norm();
    EXPECT_LE(p.confidence, last + 1e-12) << radius;  // never rises as the hole grows
    EXPECT_LT(last - p.confidence, 0.05) << radius;   // and falls smoothly
    if (gap <= 3.0) {
      EXPECT_DOUBLE_EQ(p.confidence, 0.4) << radius;
    } else if (gap >= 10.0) {
      EXPECT_DOUBLE_EQ(p.confidence, 0.2) << radius;
    }
    std::printf("hole %.1f mm: fit %.2f mm from the rim, confidence %.3f\n", radius, gap, p.confidence);
    EXPECT_EQ(has(p.flags, "beyond-scan"), gap > 6.5) << radius << " mm hole, fit " << gap << " mm from the rim";
    EXPECT_EQ(hasWarning(set, "beyond-scan"), gap > 6.5) << radius;
    last = p.confidence;
  }
  EXPECT_DOUBLE_EQ(last, 0.2);
  // castOntoMesh (a manual ray) grades its fit the same way.
  const measure::ClosestPointQuery tree(scene.mesh(14.0));
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero(), target = scene.truth[19];
  const Landmark cast = castOntoMesh(tree, {origin, (target - origin).normalized()}, (target - origin).norm());
  EXPECT_TRUE(has(cast.flags, "hole-fallback"));
  EXPECT_TRUE(has(cast.flags, "beyond-scan"));
  EXPECT_DOUBLE_EQ(cast.confidence, 0.2);
}

// The primary ray on a hole, and the side views' answers for the point 6 mm away where the surface is whole (the
// detector in another picture): the point follows the primary detection through the surface fit, not a side view's
// answer. Since session 18 the other views take no part at all where the primary ray is on a hole (their hits lie
// on the hole's rim and come and go between noise seeds): side answers 1 mm away give the same point, bit for bit,
// as the centre view alone.
TEST(LiftingScenes, APrimaryRayOnAHoleKeepsThePrimaryDetection) {
  const Eigen::Vector2d at = facePlan()[19];
  const Mesh m = faceMesh(1.0, [&](const Eigen::Vector3d& c) { return (c.head<2>() - at).norm() > 3.0; });
  const measure::ClosestPointQuery tree(m);
  const calib::Rig rig = arcRig();
  auto truth = truthOnMesh();
  const Eigen::Vector3d exact(at.x(), at.y(), 500 + faceDepth(at.x(), at.y()));
  truth[19] = exact;
  // The centre view's detections, and the side views' with point 19 moved up by dy on the surface.
  const auto withSidesOff = [&](double dy) {
    auto sides = truth;
    const Eigen::Vector2d off = at + Eigen::Vector2d(0.0, dy);
    sides[19] = Eigen::Vector3d(off.x(), off.y(), 500 + faceDepth(off.x(), off.y()));
    std::vector<ViewDetection> views = project(rig, truth, {"centre"});
    for (auto& v : project(rig, sides, {"left", "right"})) views.push_back(v);
    return views;
  };
  const LandmarkSet set = liftDetections(tree, rig, withSidesOff(6.0));
  const Landmark& p = set[19];
  EXPECT_LT((p.rigMm - exact).norm(), 0.3);
  EXPECT_TRUE(has(p.flags, "hole-fallback"));
  EXPECT_FALSE(has(p.flags, "views-disagree"));
  EXPECT_EQ(p.views, (std::vector<std::string>{"centre"}));
  EXPECT_EQ(p.source, Source::Estimated);
  EXPECT_LE(p.confidence, 0.4);
  EXPECT_TRUE(hasWarning(set, "point-on-hole"));
  const LandmarkSet alone = liftDetections(tree, rig, project(rig, truth, {"centre"}));
  const LandmarkSet withNear = liftDetections(tree, rig, withSidesOff(1.0));
  EXPECT_EQ(withNear[19].rigMm, alone[19].rigMm);
  EXPECT_EQ(p.rigMm, alone[19].rigMm);
}

// Adds a floor at depth z (rig frame), facing the cameras (-z): x from at.x - 10 to at.x, y within 10 mm of at.y.
void addFloor(Mesh& m, const Eigen::Vector2d& at, double z) {
  const double x0 = at.x() - 10, x1 = at.x(), y0 = at.y() - 10, y1 = at.y() + 10;
  appendQuad(m, {{{x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z}}}, -Eigen::Vector3d::UnitZ());
}

// A point walked across the edge of a floor 5 mm behind a 5 mm hole (a nostril's inner wall seen past its rim),
// 0.1 mm a step: on the floor the ray hits it; past its edge the ray passes beside it, and the point goes from the
// floor's edge to the hole fit smoothly (flag "near-miss" while the floor carries it). Without the near miss
// (nearMissMm 0) it jumps from the floor to the fit. A hole whose edge lies at the surface's own depth (no floor)
// takes the hole fit alone: the near miss counts only behind the fit's plane.
TEST(LiftingScenes, ARayPassingBesideAHiddenWallTakesItSmoothly) {
  const Eigen::Vector2d at = facePlan()[19];
  const double depth = 500 + faceDepth(at.x(), at.y());
  Mesh m = faceMesh(1.0, [&](const Eigen::Vector3d& c) { return (c.head<2>() - at).norm() > 5.0; });
  const Mesh bare = m;
  addFloor(m, at, depth + 5);
  const calib::Rig rig = arcRig();
  const auto walk = [&](const Mesh& mesh, double nearMissMm, int& nearCount, double& maxStep) {
    const measure::ClosestPointQuery tree(mesh);
    LiftParams params;
    params.nearMissMm = nearMissMm;
    nearCount = 0;
    LargestStep step;
    for (double u = -1.5; u <= 2.5 + 1e-9; u += 0.1) {
      auto truth = truthOnMesh();
      truth[19] = Eigen::Vector3d(at.x() + u, at.y(), depth);  // its ray: through the hole, near the floor's edge
      const Landmark p = liftDetections(tree, rig, project(rig, truth, {"centre"}), params)[19];
      EXPECT_TRUE(p.usable()) << u;
      nearCount += has(p.flags, "near-miss");
      step.add(p.rigMm);
    }
    maxStep = step.mm;
  };
  int nearCount = 0;
  double maxStep = 0;
  walk(m, LiftParams{}.nearMissMm, nearCount, maxStep);
  EXPECT_GT(nearCount, 3);
  EXPECT_LT(maxStep, 0.8);  // 5 mm of depth over the 1.5 mm blend: ~0.5 mm a step at most
  walk(m, 0.0, nearCount, maxStep);
  EXPECT_EQ(nearCount, 0);
  EXPECT_GT(maxStep, 1.5);  // floor -> hole fit in one step
  walk(bare, LiftParams{}.nearMissMm, nearCount, maxStep);
  EXPECT_EQ(nearCount, 0);
  EXPECT_LT(maxStep, 0.35);
}

// A 5 mm hole with a floor 3 mm behind it, its edge under the ray's side: the ray passes the floor's edge 0.8 mm
// away (the mouth's inside seen through the lips' opening, fran360's inner corner 60) or touches it (0.05 mm). A brow
// point there blends the floor into the hole fit (the nostril's rule: a surface behind the fit's plane is the
// opening's inner wall); an inner lip point keeps the hole fit alone, bit for bit, and takes the floor only where
// the ray touches it.
TEST(LiftingScenes, AnInnerLipPointTakesTheMouthsInsideOnlyWhereItsRayTouchesIt) {
  const calib::Rig rig = arcRig();
  const auto lift = [&](int k, double u, double nearMissMm) {
    const Eigen::Vector2d at = facePlan()[static_cast<std::size_t>(k)];
    const double depth = 500 + faceDepth(at.x(), at.y());
    Mesh m = faceMesh(1.0, [&](const Eigen::Vector3d& c) { return (c.head<2>() - at).norm() > 5.0; });
    addFloor(m, at, depth + 3);
    const measure::ClosestPointQuery tree(m);
    auto truth = truthOnMesh();
    truth[static_cast<std::size_t>(k)] = Eigen::Vector3d(at.x() + u, at.y(), depth);
    LiftParams params;
    params.nearMissMm = nearMissMm;
    const Landmark p = liftDetections(tree, rig, project(rig, truth, {"centre"}), params)[k];
    EXPECT_TRUE(p.usable()) << k << " " << u;
    return p.rigMm;
  };
  const double on = LiftParams{}.nearMissMm;
  const Eigen::Vector3d browFit = lift(19, 0.8, 0), lipFit = lift(62, 0.8, 0), lipTouchFit = lift(62, 0.05, 0);
  const Eigen::Vector3d brow = lift(19, 0.8, on), lip = lift(62, 0.8, on), lipTouch = lift(62, 0.05, on);
  RecordProperty("behind_the_hole_fit_mm", std::to_string(brow.z() - browFit.z()) + " " +
                                               std::to_string(lip.z() - lipFit.z()) + " " +
                                               std::to_string(lipTouch.z() - lipTouchFit.z()));
  EXPECT_GT(brow.z() - browFit.z(), 0.3);
  EXPECT_EQ(lip, lipFit);
  EXPECT_GT(lipTouch.z() - lipTouchFit.z(), 0.3);
}

// The face plan's points on a face 2 x 55 mm wide (the jaw contour points at x = ±62 lie beyond its edge), point 0
// moved to 1.5 mm beyond the edge, seen by the centre camera of arcRig().
std::array<Eigen::Vector3d, kDetectedCount> pointsWithJawPastTheEdge() {
  const auto plan = facePlan();
  std::array<Eigen::Vector3d, kDetectedCount> pts{};
  for (int i = 0; i < kDetectedCount; ++i) {
    const auto& xy = plan[static_cast<std::size_t>(i)];
    pts[static_cast<std::size_t>(i)] = Eigen::Vector3d(xy.x(), xy.y(), 500 + faceDepth(xy.x(), xy.y()));
  }
  pts[0].x() = -56.5;
  pts[0].z() = 500 + faceDepth(-55, pts[0].y());
  return pts;
}

TEST(LiftingScenes, JawRayPastTheFaceTakesTheContourPoint) {
  // Point 0's ray passes the face's edge and meets nothing.
  const measure::ClosestPointQuery tree(faceMesh(1.0, {}, 55.0));
  const calib::Rig rig = arcRig();
  const auto pts = pointsWithJawPastTheEdge();
  const auto dets = project(rig, pts, {"centre"});
  const calib::Ray ray = calib::pixelRay(rig.cameras[1], dets[0].face.points[0]);
  ASSERT_LT(tree.firstHit(ray.origin, ray.direction).face, 0);
  const LandmarkSet set = liftDetections(tree, rig, dets);
  const Landmark& p = set[0];
  ASSERT_TRUE(p.usable());
  EXPECT_TRUE(has(p.flags, "contour"));
  EXPECT_LE(p.confidence, 0.4);
  const Eigen::Vector3d q = p.rigMm - ray.origin;
  EXPECT_LT((q - q.dot(ray.direction) * ray.direction).norm(), 4.0);  // near the ray
  EXPECT_NEAR(p.rigMm.x(), -55.0, 1.0);                               // on the face's edge
  EXPECT_LT(tree.closest(p.rigMm).distance, 1e-6);                    // on the surface
}

// Point 4's ray passes 40 mm beyond the face's edge: no contour point within 4 mm of it, no surface within the hole
// fit's widest disc (fran_cut seated chin-down lost its point 4 so, and the masseter with it). It goes on its ray at
// the depth of points 3 and 5, halfway between theirs, flagged and with a low confidence.
TEST(LiftingScenes, AJawPointFarPastTheEdgeTakesItsNeighboursDepth) {
  const measure::ClosestPointQuery tree(faceMesh(1.0, {}, 55.0));
  const calib::Rig rig = arcRig();
  auto pts = pointsWithJawPastTheEdge();
  pts[4].x() = -95.0;
  const auto dets = project(rig, pts, {"centre"});
  const calib::Ray ray = calib::pixelRay(rig.cameras[1], dets[0].face.points[4]);
  const Eigen::Vector3d d = ray.direction.normalized();
  ASSERT_LT(tree.firstHit(ray.origin, d).face, 0);
  const LandmarkSet set = liftDetections(tree, rig, dets);
  ASSERT_TRUE(set[3].usable());
  ASSERT_TRUE(set[5].usable());
  const Landmark& p = set[4];
  ASSERT_TRUE(p.usable());
  EXPECT_EQ(p.source, Source::Estimated);
  EXPECT_TRUE(has(p.flags, "jaw-interpolated"));
  EXPECT_LE(p.confidence, 0.2);
  EXPECT_EQ(p.views, std::vector<std::string>{"centre"});
  const Eigen::Vector3d q = p.rigMm - ray.origin;
  EXPECT_LT((q - q.dot(d) * d).norm(), 1e-6);  // on its own ray
  const double t3 = (set[3].rigMm - ray.origin).dot(d), t5 = (set[5].rigMm - ray.origin).dot(d);
  EXPECT_NEAR(q.dot(d), 0.5 * (t3 + t5), 1e-6);
  EXPECT_TRUE(hasWarning(set, "jaw-interpolated"));
  EXPECT_FALSE(hasWarning(set, "points-missing"));
  // The quick first pass (no surface fits, for the detector's boxes) leaves it missing.
  LiftParams quick;
  quick.holeFallback = false;
  const LandmarkSet first = liftDetections(tree, rig, dets, quick);
  EXPECT_FALSE(first[4].usable());
}

// Only the jaw contour is interpolated: an inner point whose ray passes far off the face (the nose tip 150 mm to the
// side) stays missing and is reported, and the jaw beside it is untouched.
TEST(LiftingScenes, AnInnerPointFarOffTheFaceStaysMissing) {
  const measure::ClosestPointQuery tree(faceMesh(1.0, {}, 55.0));
  const calib::Rig rig = arcRig();
  auto pts = pointsWithJawPastTheEdge();
  pts[30].x() += 150.0;
  const LandmarkSet set = liftDetections(tree, rig, project(rig, pts, {"centre"}));
  EXPECT_FALSE(set[30].usable());
  EXPECT_TRUE(has(set[30].flags, "not-found"));
  EXPECT_TRUE(hasWarning(set, "points-missing"));
  EXPECT_FALSE(hasWarning(set, "jaw-interpolated"));
}

// A face on a vertical cylinder (radius 60 mm, its front at z = 500): point 0 walked outward past its silhouette in
// 0.05 mm steps. The ray comes within 4 mm of the cylinder some 15 mm before its closest approach; the refinement's
// window starts there, found between the 1 mm samples, so the contour point moves smoothly (before session 19 that
// start moved in whole millimetres, and the point along the ray with it).
TEST(LiftingScenes, AJawContourPointMovesSmoothlyWithItsRay) {
  const double R = 60, zc = 560;
  Mesh m;
  const int nt = 400, ny = 171;
  m.V.resize(nt * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nt; ++i) {
      const double t = (-110.0 + 220.0 * i / (nt - 1)) * std::numbers::pi / 180.0;
      m.V.row(j * nt + i) << R * std::sin(t), -80.0 + j, zc - R * std::cos(t);
    }
  m.F.resize(2 * (nt - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nt; ++i) {
      const int a = j * nt + i, b = a + 1, c = a + nt, d = c + 1;
      m.F.row(f++) << a, d, b;
      m.F.row(f++) << a, c, d;
    }
  const measure::ClosestPointQuery tree(m);
  const calib::Rig rig = arcRig();
  const auto plan = facePlan();
  std::array<Eigen::Vector3d, kDetectedCount> pts{};
  for (int i = 0; i < kDetectedCount; ++i) {
    const double x = plan[static_cast<std::size_t>(i)].x();
    pts[static_cast<std::size_t>(i)] =
        Eigen::Vector3d(x, plan[static_cast<std::size_t>(i)].y(), zc - std::sqrt(std::max(0.0, R * R - x * x)));
  }
  LargestStep step;
  for (double x = -61.0; x >= -63.0 - 1e-9; x -= 0.05) {
    pts[0] = Eigen::Vector3d(x, pts[0].y(), zc);
    const Landmark p = liftDetections(tree, rig, project(rig, pts, {"centre"}))[0];
    ASSERT_TRUE(has(p.flags, "contour")) << x;
    step.add(p.rigMm);
  }
  RecordProperty("largest_step_mm", std::to_string(step.mm));
  EXPECT_LT(step.mm, 0.3);
}

// A jaw ray past the face's edge that only grazes a surface behind it (the neck seen past the outline: Lee's point 7
// on one noise seed of five) takes the contour point on the face's edge too, when that grazing hit lies more than
// contourGrazingBehindMm behind the nearby inner points; with the rule off it is the grazing hit on the "neck".
TEST(LiftingScenes, JawRayGrazingTheNeckBehindTakesTheContourPoint) {
  Mesh m = faceMesh(1.0, {}, 55.0);
  const calib::Rig rig = arcRig();
  const auto pts = pointsWithJawPastTheEdge();
  const auto dets = project(rig, pts, {"centre"});
  const calib::Ray ray = calib::pixelRay(rig.cameras[1], dets[0].face.points[0]);
  const Eigen::Vector3d d = ray.direction.normalized();
  // The "neck": a 20 mm square 20 mm further along the ray than the face's edge, its normal 80 degrees from the ray's
  // reverse (front-facing, grazing), turned away from the face.
  const double tEdge = (pts[0] - ray.origin).norm();
  const Eigen::Vector3d c = ray.origin + (tEdge + 20.0) * d;
  const Eigen::Vector3d e = (Eigen::Vector3d(-1, 0, 0) + d.x() * d).normalized();  // ⟂ the ray, outward
  const Eigen::Vector3d n = std::cos(80.0 * M_PI / 180) * (-d) + std::sin(80.0 * M_PI / 180) * e;
  const Eigen::Vector3d a = n.cross(Eigen::Vector3d::UnitY()).normalized(), b = n.cross(a);
  const Eigen::Index nf = m.F.rows();
  appendQuad(m, {c - 10 * a - 10 * b, c + 10 * a - 10 * b, c + 10 * a + 10 * b, c - 10 * a + 10 * b}, n);
  const measure::ClosestPointQuery tree(m);
  const auto hit = tree.firstHit(ray.origin, d);
  ASSERT_GE(hit.face, nf);  // the ray meets the "neck" first
  LiftParams params;
  params.contourBehindMm = 1000;  // the far-hit rule out of the way: the grazing rule alone decides
  params.contourGrazingBehindMm = 1000;
  const Landmark off = liftDetections(tree, rig, dets, params)[0];
  ASSERT_TRUE(off.usable());
  EXPECT_TRUE(has(off.flags, "grazing"));
  EXPECT_FALSE(has(off.flags, "contour"));
  EXPECT_LT((off.rigMm - hit.point).norm(), 1e-6);
  params.contourGrazingBehindMm = 5;
  const Landmark on = liftDetections(tree, rig, dets, params)[0];
  ASSERT_TRUE(on.usable());
  EXPECT_TRUE(has(on.flags, "contour"));
  EXPECT_NEAR(on.rigMm.x(), -55.0, 1.0);  // on the face's edge
  EXPECT_LT(std::abs((on.rigMm - ray.origin).dot(d) - tEdge), 5.0);
}

// A jaw point is the face's outline in the primary picture; another view's outline is another 3D point. Point 0's
// centre ray passes 6 mm beyond the face's edge (no contour within reach) while the left camera's detection of it
// lies on the face 8 mm inside the edge: the point does not take the left view's (fran360's right jaw, whose scan
// lacks the outline: the right camera's point lay 46 mm from the truth's contour point, the centre ray's hole fit
// 12.6 mm).
TEST(LiftingScenes, AJawRayThatMissesDoesNotTakeAnotherViewsOutline) {
  const measure::ClosestPointQuery tree(faceMesh(1.0, {}, 55.0));
  const calib::Rig rig = arcRig();
  auto pts = pointsWithJawPastTheEdge();
  pts[0].x() = -61.0;
  auto side = pts;
  side[0] = Eigen::Vector3d(-47.0, pts[0].y(), 500 + faceDepth(-47.0, pts[0].y()));
  std::vector<ViewDetection> views = project(rig, pts, {"centre"});
  for (auto& v : project(rig, side, {"left"})) views.push_back(v);
  const calib::Ray ray = calib::pixelRay(rig.cameras[1], views[0].face.points[0]);
  ASSERT_LT(tree.firstHit(ray.origin, ray.direction).face, 0);
  const calib::Ray leftRay = calib::pixelRay(rig.cameras[0], views[1].face.points[0]);
  const auto leftHit = tree.firstHit(leftRay.origin, leftRay.direction);
  ASSERT_GE(leftHit.face, 0);  // the left view does see "its" point 0
  ASSERT_LT((leftHit.point - side[0]).norm(), 1e-3);
  const LandmarkSet set = liftDetections(tree, rig, views);
  const Landmark& p = set[0];
  EXPECT_FALSE(has(p.views, "left"));
  if (p.usable()) {
    EXPECT_GT((p.rigMm - side[0]).norm(), 5.0);
    EXPECT_LE(p.confidence, 0.4);
  } else {
    EXPECT_TRUE(has(p.flags, "not-found"));
  }
  // The left view changes nothing: the same as from the centre view alone.
  const LandmarkSet centreOnly = liftDetections(tree, rig, project(rig, pts, {"centre"}));
  EXPECT_EQ(p.usable(), centreOnly[0].usable());
  if (p.usable()) {
    EXPECT_LT((p.rigMm - centreOnly[0].rigMm).norm(), 1e-9);
  }
}

// Point 0 20 mm beyond the face's edge, its centre ray meeting a flat strip instead: the strip's surface runs 20
// degrees from the ray (its normal 70 degrees from the ray's reverse: a valid hit, as steep as an under-chin seen
// from the front), 20 mm wide, reaching 30 mm back towards the camera from its far edge. The strip meets the ray
// behindMm past point 0's depth, and its far edge lies 5 mm beyond the ray along the strip. The ray comes within 4 mm
// of the strip 11.7 mm before it meets it, so the contour point's 8 mm window ends 3.7 mm short of the hit.
struct JawStripScene {
  calib::Rig rig = arcRig();
  std::array<Eigen::Vector3d, kDetectedCount> pts = pointsWithJawPastTheEdge();
  std::vector<ViewDetection> dets;
  calib::Ray ray;
  JawStripScene() {
    pts[0].x() = -75.0;
    dets = project(rig, pts, {"centre"});
    ray = calib::pixelRay(rig.cameras[1], dets[0].face.points[0]);
    ray.direction.normalize();
  }
  Eigen::Vector3d meets(double behindMm) const {
    return ray.origin + ((pts[0] - ray.origin).norm() + behindMm) * ray.direction;
  }
  Landmark lift(double behindMm, const LiftParams& params = {}) const {
    const Eigen::Vector3d& d = ray.direction;
    const Eigen::Vector3d e = (Eigen::Vector3d(-1, 0, 0) + d.x() * d).normalized();  // ⟂ the ray, outward
    const double tilt = 70.0 * std::numbers::pi / 180.0;
    const Eigen::Vector3d n = std::cos(tilt) * (-d) + std::sin(tilt) * e;
    const Eigen::Vector3d v = (d - d.dot(n) * n).normalized();  // along the strip, away from the camera
    const Eigen::Vector3d w = n.cross(v).normalized();
    const Eigen::Vector3d far = meets(behindMm) + 5.0 * v, near = far - 30.0 * v;
    Mesh m = faceMesh(1.0, {}, 55.0);
    appendQuad(m, {near - 10 * w, far - 10 * w, far + 10 * w, near + 10 * w}, n);
    const measure::ClosestPointQuery tree(m);
    return liftDetections(tree, rig, dets, params)[0];
  }
};

// The strip walked back along the ray in 0.25 mm steps (the ray always meets it): a hit close to contourBehindMm
// behind the nearby inner points is blended with the contour point, so the point does not jump when those points'
// depth moves (fran360's point 10: 25.3 mm behind on one noise seed of five, 22.4 on the others, the contour point
// 1.6 mm from the hit). With contourBlendMm 0 it jumped from the hit to the contour point at one step.
TEST(LiftingScenes, AJawHitGivesWayToTheContourPointGradually) {
  const JawStripScene scene;
  const Landmark near = scene.lift(0.0), far = scene.lift(40.0);
  EXPECT_FALSE(has(near.flags, "contour"));
  EXPECT_LT((near.rigMm - scene.meets(0.0)).norm(), 1e-6);
  EXPECT_TRUE(has(far.flags, "contour"));
  EXPECT_GT((far.rigMm - scene.meets(40.0)).norm(), 2.0);
  auto largestStep = [&](const LiftParams& params) {
    LargestStep step;
    for (int k = 0; k <= 160; ++k) {
      const Landmark p = scene.lift(0.25 * k, params);
      EXPECT_TRUE(p.usable()) << 0.25 * k;
      step.add(p.rigMm);
    }
    return step.mm;
  };
  const double smooth = largestStep({});
  LiftParams hard;
  hard.contourBlendMm = 0;
  const double jump = largestStep(hard);
  RecordProperty("largest_step_mm", std::to_string(smooth));
  RecordProperty("largest_step_hard_switch_mm", std::to_string(jump));
  EXPECT_LT(smooth, 0.5);  // measured 0.25: the strip's own step along the ray (the hard switch: 3.9 mm)
  EXPECT_GT(jump, 2.0);
}

TEST_F(Lifting, BadInputIsAClearError) {
  const auto truth = truthOnMesh();
  EXPECT_THROW(liftDetections(*tree_, rig_, {}), InvalidInputError);
  auto dets = project(rig_, truth, {"centre"});
  dets[0].camera = "top";
  EXPECT_THROW(liftDetections(*tree_, rig_, dets), InvalidInputError);
  dets = project(rig_, truth, {"centre", "left"});
  dets[1].primary = true;
  EXPECT_THROW(liftDetections(*tree_, rig_, dets), InvalidInputError);
  dets = project(rig_, truth, {"centre"});
  dets[0].face.points[5].x() = std::nan("");
  EXPECT_THROW(liftDetections(*tree_, rig_, dets), InvalidInputError);
}

// ------------------------------------------------------------------------------------------------ manual override
TEST_F(Lifting, ManualOverrideFromAPositionAndFromARay) {
  const auto truth = truthOnMesh();
  LandmarkSet set = liftDetections(*tree_, rig_, project(rig_, truth, {"centre", "left", "right"}));
  refitFaceFrame(set);
  const FaceFrame before = set.frame;

  setManualPoint(set, 3, set[3].rigMm + Eigen::Vector3d(2, 0, 0));  // the jaw: the frame does not depend on it
  EXPECT_EQ(set[3].source, Source::Manual);
  EXPECT_EQ(set[3].confidence, 1.0);
  EXPECT_TRUE(set[3].views.empty());
  EXPECT_LT((set.frame.t - before.t).norm(), 1e-12);

  const Eigen::Vector3d newNasion = truth[pt::kNasion] + Eigen::Vector3d(0, -4, 0);
  setManualPoint(set, pt::kNasion, newNasion);  // the origin is the nasion: the frame is refitted
  EXPECT_LT(std::abs(set.faceMm(pt::kNasion).y()) + std::abs(set.faceMm(pt::kNasion).z()), 1e-9);
  EXPECT_LT(std::abs(set.faceMm(pt::kNasion).x()), 0.1);  // triangle centroids are nearly, not exactly symmetric

  // From a screen ray: the first surface point along it.
  const Eigen::Vector3d target = onFace({30, 10});
  const Eigen::Vector3d from(100, -50, 300);
  const Eigen::Vector3d got = setManualPointFromRay(set, pt::kMalarLeft, *tree_, {from, (target - from).normalized()});
  EXPECT_LT((got - target).norm(), 1e-6);
  EXPECT_EQ(set[pt::kMalarLeft].source, Source::Manual);
  EXPECT_THROW(setManualPointFromRay(set, pt::kMalarLeft, *tree_, {from, {0, -1, 0}}), InvalidInputError);
  EXPECT_THROW(setManualPoint(set, kPointCount, target), InvalidInputError);
  EXPECT_THROW(setManualPoint(set, 5, Eigen::Vector3d(std::nan(""), 0, 0)), InvalidInputError);
}

// ------------------------------------------------------------------------------------------------ landmarks.json
LandmarkSet sampleSet() {
  LandmarkSet set = analyticFace();
  refitFaceFrame(set);
  set[pt::kEarlobeLeft].rigMm = {60, 20, 540};
  set[pt::kEarlobeLeft].source = Source::Estimated;
  set[pt::kEarlobeLeft].confidence = 0.5;
  set[pt::kEarlobeLeft].flags = {"texture-weak"};
  set[pt::kNasion].views = {"centre", "left"};
  set[pt::kNasion].flags = {"silhouette"};
  setManualPoint(set, pt::kSubmental, {0, 70, 520});
  set.warnings.push_back({"eyes-closed", "the eyes look closed"});
  return set;
}

TEST(LandmarksJson, RoundTrip) {
  const LandmarkSet a = sampleSet();
  const std::string text = formatLandmarks(a);
  const LandmarkSet b = parseLandmarks(text, "landmarks.json");
  ASSERT_TRUE(b.hasFrame);
  EXPECT_LT((a.frame.R - b.frame.R).norm(), 1e-12);
  EXPECT_LT((a.frame.t - b.frame.t).norm(), 1e-12);
  for (int i = 0; i < kPointCount; ++i) {
    EXPECT_EQ(a[i].source, b[i].source) << i;
    EXPECT_EQ(a[i].confidence, b[i].confidence) << i;
    EXPECT_EQ(a[i].views, b[i].views) << i;
    EXPECT_EQ(a[i].flags, b[i].flags) << i;
    if (a[i].source != Source::Missing) {
      EXPECT_EQ(a[i].rigMm, b[i].rigMm) << i;
    }
  }
  ASSERT_EQ(b.warnings.size(), 1u);
  EXPECT_EQ(b.warnings[0].code, "eyes-closed");
  EXPECT_EQ(formatLandmarks(b), text);

  // The schema as issue 4 names it.
  const auto j = nlohmann::json::parse(text);
  const auto& ear = j["points"][pt::kEarlobeLeft];
  EXPECT_EQ(ear["id"], 71);
  EXPECT_EQ(ear["name"], "earlobe_l");
  EXPECT_EQ(ear["side"], "left");
  EXPECT_EQ(ear["source"], "estimated");
  EXPECT_TRUE(j["points"][pt::kNasion]["side"].is_null());
  EXPECT_EQ(j["points"][pt::kNasion]["face_xyz_mm"][0], 0.0);
  EXPECT_TRUE(j["points"][pt::kHairlineCentre]["xyz_mm"].is_null());
  EXPECT_EQ(j["points"][pt::kSubmental]["source"], "manual");
  EXPECT_EQ(j["face_frame"]["face_to_rig"]["t"].size(), 3u);

  // Without a frame: face_frame and face_xyz_mm are null.
  LandmarkSet noFrame = analyticFace();
  const LandmarkSet c = parseLandmarks(formatLandmarks(noFrame), "x.json");
  EXPECT_FALSE(c.hasFrame);
  EXPECT_EQ(c[5].rigMm, noFrame[5].rigMm);
}

TEST(LandmarksJson, FileRoundTripIsAtomic) {
  const fs::path dir = fs::temp_directory_path() / ("lmcore_json_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const LandmarkSet a = sampleSet();
  writeLandmarks(a, dir / "landmarks.json");
  writeLandmarks(a, dir / "landmarks.json");  // replaces
  const LandmarkSet b = readLandmarks(dir / "landmarks.json");
  EXPECT_EQ(b[pt::kNasion].rigMm, a[pt::kNasion].rigMm);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);  // no temporary left
  EXPECT_THROW(writeLandmarks(a, dir / "no_such_folder" / "landmarks.json"), FileError);
  EXPECT_THROW(readLandmarks(dir / "missing.json"), FileError);
  fs::remove_all(dir);
}

// Each edit of a valid file is refused with a FileError naming the file and the item.
TEST(LandmarksJson, MalformedFilesAreClearErrors) {
  const nlohmann::json good = nlohmann::json::parse(formatLandmarks(sampleSet()));
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string expect;  // part of the message
  };
  const std::vector<Case> cases = {
      {[](auto& j) { j["format"] = "facebooth-scan"; }, "format"},
      {[](auto& j) { j["version"] = 2; }, "version"},
      {[](auto& j) { j["units"] = "m"; }, "units"},
      {[](auto& j) { j.erase("points"); }, "missing key \"points\""},
      {[](auto& j) { j["points"].erase(j["points"].size() - 1); }, "75 entries"},
      {[](auto& j) { j["points"][27]["name"] = "nasio"; }, "points[27].name"},
      {[](auto& j) { j["points"][27]["index"] = 26; }, "occurs twice"},
      {[](auto& j) { j["points"][72]["side"] = "right"; }, "points[72].side"},
      {[](auto& j) { j["points"][27]["side"] = "left"; }, "must be null"},
      {[](auto& j) { j["points"][27]["id"] = 28; }, "points[27].id"},
      {[](auto& j) { j["points"][5]["source"] = "guessed"; }, "points[5].source"},
      {[](auto& j) { j["points"][5]["confidence"] = 1.5; }, "outside 0..1"},
      {[](auto& j) {
         j["points"][5]["xyz_mm"] = {1, 2};
       },
       "points[5].xyz_mm"},
      {[](auto& j) { j["points"][5]["xyz_mm"][0] = "a"; }, "not a number"},
      {[](auto& j) { j["points"][5]["face_xyz_mm"][0] = 99.0; }, "disagrees"},
      {[](auto& j) {
         j["points"][68]["xyz_mm"] = {1, 2, 3};
       },
       "missing point"},
      {[](auto& j) { j["points"][5]["views"] = "centre"; }, "points[5].views"},
      {[](auto& j) { j["face_frame"]["rig_to_face"]["R"][0] = 2.0; }, "not a rotation"},
      {[](auto& j) { j["face_frame"]["face_to_rig"]["t"][0] = 2.0; }, "not the inverse"},
      {[](auto& j) { j["warnings"][0].erase("code"); }, "warnings[0]"},
  };
  for (const auto& c : cases) {
    nlohmann::json j = good;
    c.edit(j);
    try {
      parseLandmarks(j.dump(), "scan/landmarks.json");
      ADD_FAILURE() << "accepted: " << c.expect;
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find("scan/landmarks.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parseLandmarks("{\"format\": ", "x.json"), FileError);
  EXPECT_THROW(parseLandmarks("[1, 2]", "x.json"), FileError);
}

// -------------------------------------------------------------------------------------------------- findLandmarks
// A detector that knows the true 2D points per camera; it recognises the camera by the image's fill value.
class MockDetector : public FaceDetector2D {
 public:
  std::map<int, std::vector<FaceDetection2D>> faces;  // by fill value: what detect() finds
  std::map<int, FaceDetection2D> shapes;              // by fill value: what predictInBox() places
  mutable std::map<int, cv::Rect2d> boxes;            // the boxes predictInBox was given
  mutable std::mutex mutex;

  std::vector<FaceDetection2D> detect(const cv::Mat& image) const override {
    const auto it = faces.find(image.at<unsigned char>(0, 0));
    return it == faces.end() ? std::vector<FaceDetection2D>{} : it->second;
  }
  std::optional<FaceDetection2D> predictInBox(const cv::Mat& image, const cv::Rect2d& box) const override {
    std::lock_guard<std::mutex> lock(mutex);
    const int key = image.at<unsigned char>(0, 0);
    boxes[key] = box;
    const auto it = shapes.find(key);
    if (it == shapes.end()) return std::nullopt;
    FaceDetection2D f = it->second;
    f.box = box;
    f.score = 0;
    return f;
  }
};

cv::Rect2d boxAround(const FaceDetection2D& f, double grow) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const auto& p : f.points) {
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  const double w = x1 - x0, h = y1 - y0;
  return {x0 - grow * w, y0 - grow * h, w * (1 + 2 * grow), h * (1 + 2 * grow)};
}

class FindLandmarks : public Lifting {
 protected:
  void SetUp() override {
    const auto dets = project(rig_, truthOnMesh(), {"left", "centre", "right"});
    for (int c = 0; c < 3; ++c) {
      views_.push_back({rig_.cameras[static_cast<std::size_t>(c)].name,
                        cv::Mat(rig_.cameras[0].height, rig_.cameras[0].width, CV_8UC3, cv::Scalar::all(c + 1))});
      FaceDetection2D f = dets[static_cast<std::size_t>(c)].face;
      f.box = boxAround(f, 0.05);
      f.score = 1;
      det_.shapes[c + 1] = f;
    }
    det_.faces[2] = {det_.shapes[2]};  // the centre camera's detector finds the face
  }
  std::vector<CameraImage> views_;
  MockDetector det_;
};

TEST_F(FindLandmarks, PointsFrameAndSideViews) {
  const LandmarkSet set = findLandmarks(*tree_, rig_, views_, det_);
  const auto truth = truthOnMesh();
  for (int i = 0; i < kDetectedCount; ++i)
    EXPECT_LT((set[i].rigMm - truth[static_cast<std::size_t>(i)]).norm(), 1e-4) << i;
  EXPECT_EQ(set[pt::kNasion].views.size(), 3u);
  ASSERT_TRUE(set.hasFrame);
  EXPECT_LT(std::abs(set.faceMm(pt::kNasion).y()) + std::abs(set.faceMm(pt::kNasion).z()), 1e-9);
  EXPECT_TRUE(set.warnings.empty());
  // The side boxes were placed like the detector's box around the points in that view (same margins).
  for (int c : {1, 3}) {
    ASSERT_TRUE(det_.boxes.count(c));
    const cv::Rect2d expected = boxAround(det_.shapes[c], 0.05);
    const cv::Rect2d got = det_.boxes[c];
    EXPECT_GT((got & expected).area() / (got | expected).area(), 0.6) << c;
  }
}

TEST_F(FindLandmarks, FailureBehaviour) {
  // Two faces: the largest is used, with a warning.
  FaceDetection2D small = det_.shapes[2];
  for (auto& p : small.points) p = 0.3 * p + Eigen::Vector2d(5, 5);
  small.box = boxAround(small, 0.05);
  det_.faces[2] = {small, det_.shapes[2]};
  LandmarkSet set = findLandmarks(*tree_, rig_, views_, det_);
  EXPECT_TRUE(hasWarning(set, "two-faces"));
  EXPECT_LT((set[pt::kNasion].rigMm - truthOnMesh()[pt::kNasion]).norm(), 1e-4);

  // Too small: the message says the size.
  FindParams strict;
  strict.minFaceWidthPx = 2000;
  try {
    findLandmarks(*tree_, rig_, views_, det_, strict);
    ADD_FAILURE() << "a too small face was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("face too small"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("px wide"), std::string::npos) << e.what();
  }

  // No face in the centre: the side views are tried; in none: a clear error.
  det_.faces.clear();
  det_.faces[3] = {det_.shapes[3]};
  set = findLandmarks(*tree_, rig_, views_, det_);
  EXPECT_TRUE(set.hasFrame);
  EXPECT_TRUE(has(set[pt::kNasion].views, "right"));
  det_.faces.clear();
  try {
    findLandmarks(*tree_, rig_, views_, det_);
    ADD_FAILURE() << "no face accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no face found"), std::string::npos) << e.what();
  }

  // Bad inputs.
  det_.faces[2] = {det_.shapes[2]};
  auto bad = views_;
  bad[0].camera = "top";
  EXPECT_THROW(findLandmarks(*tree_, rig_, bad, det_), InvalidInputError);
  bad = views_;
  bad[1].image = cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(2));
  EXPECT_THROW(findLandmarks(*tree_, rig_, bad, det_), InvalidInputError);
  EXPECT_THROW(findLandmarks(*tree_, rig_, {}, det_), InvalidInputError);
}

TEST_F(FindLandmarks, ClosedEyesStillWork) {
  // Lids shut: the upper and lower lid points on the line between the eye corners (Lee Perry-Smith's scan).
  for (auto& [key, f] : det_.shapes) {
    for (int e : {36, 42}) {
      auto& p = f.points;
      const Eigen::Vector2d a = p[static_cast<std::size_t>(e)], b = p[static_cast<std::size_t>(e + 3)];
      p[static_cast<std::size_t>(e + 1)] = a + (b - a) / 3.0;
      p[static_cast<std::size_t>(e + 2)] = a + 2.0 * (b - a) / 3.0;
      p[static_cast<std::size_t>(e + 4)] = a + 2.0 * (b - a) / 3.0 + Eigen::Vector2d(0, 0.5);
      p[static_cast<std::size_t>(e + 5)] = a + (b - a) / 3.0 + Eigen::Vector2d(0, 0.5);
    }
  }
  det_.faces[2] = {det_.shapes[2]};
  const LandmarkSet set = findLandmarks(*tree_, rig_, views_, det_);
  EXPECT_TRUE(hasWarning(set, "eyes-closed"));
  EXPECT_TRUE(has(set[37].flags, "eyes-closed"));
  EXPECT_TRUE(set[37].usable());
  EXPECT_TRUE(set.hasFrame);
}

}  // namespace
}  // namespace facebooth::landmarks
