// fusion: ICP recoveries of known motions, marching-cubes topology, fusion of analytic scenes (sphere, plane with
// holes) seen by virtual cameras, hole filling, bad input.
#include "mesh_distance.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/fusion/marching_cubes.hpp"
#include "facebooth/fusion/mesh_cleanup.hpp"
#include "facebooth/fusion/registration.hpp"
#include "facebooth/fusion/surface.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

namespace facebooth::fusion {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A smooth bumpy height field z = 500 + h(x, y) (no sliding symmetry), sampled on a grid of `step` mm from `offset`.
double bump(double x, double y) { return 25.0 * std::sin(x / 31.0) * std::cos(y / 23.0) + 0.002 * x * y; }
sl::PointCloud bumpyCloud(double step, double offset, double halfSize, double noiseMm, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noiseMm);
  sl::PointCloud pc;
  int row = 0;
  for (double y = -halfSize + offset; y <= halfSize; y += step, ++row) {
    int col = 0;
    for (double x = -halfSize + offset; x <= halfSize; x += step, ++col) {
      const double e = 1e-4;
      const double dzdx = (bump(x + e, y) - bump(x - e, y)) / (2 * e),
                   dzdy = (bump(x, y + e) - bump(x, y - e)) / (2 * e);
      const Eigen::Vector3d n = Eigen::Vector3d(dzdx, dzdy, -1).normalized();  // toward the camera at z = 0
      const Eigen::Vector3d p = Eigen::Vector3d(x, y, 500 + bump(x, y)) + (noiseMm > 0 ? noise(rng) : 0.0) * n;
      pc.points.push_back(p.cast<float>());
      pc.normals.push_back(n.cast<float>());
      pc.confidence.push_back(1.0f);
      pc.pixel.emplace_back(float(col), float(row));
    }
  }
  return pc;
}

Eigen::Isometry3d motion(double mm, double deg) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  t.translation() = mm * Eigen::Vector3d(1.0, -0.5, 0.4).normalized();
  return t;
}

// Error of an estimate of the inverse of `applied`, as rotation (degrees) and displacement at the cloud (mm).
std::pair<double, double> residualMotion(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& applied) {
  const Eigen::Isometry3d e = estimate * applied;
  const Eigen::Vector3d at(0, 0, 500);
  return {Eigen::AngleAxisd(e.linear()).angle() / kDeg, (e * at - at).norm()};
}

TEST(Icp, RecoversAKnownSmallMotionExactly) {
  const sl::PointCloud target = bumpyCloud(0.6, 0.0, 100, 0.0, 1);
  sl::PointCloud source = bumpyCloud(0.6, 0.3, 90, 0.0, 2);  // another sampling, a part of the target
  const Eigen::Isometry3d applied = motion(2.0, 1.5);
  transformCloud(source, applied);
  const IcpResult r = alignPointToPlane(source, target);
  const auto [deg, mm] = residualMotion(r.transform, applied);
  std::printf("exact: %d iterations, %zu pairs, rms %.4f -> %.6f mm, error %.5f deg %.5f mm\n", r.iterations, r.pairs,
              r.rmsBeforeMm, r.rmsAfterMm, deg, mm);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(deg, 0.01);
  EXPECT_LT(mm, 0.01);
  EXPECT_LT(r.rmsAfterMm, 0.01);
  EXPECT_GT(r.rmsBeforeMm, 0.1);
  EXPECT_NEAR(r.rotationDeg, 1.5, 0.01);
}

TEST(Icp, RecoversAMotionFromNoisyCloudsWithinFiveHundredthsOfAMillimetre) {
  const sl::PointCloud target = bumpyCloud(0.6, 0.0, 100, 0.08, 3);
  sl::PointCloud source = bumpyCloud(0.6, 0.3, 90, 0.08, 4);
  const Eigen::Isometry3d applied = motion(2.0, 1.5);
  transformCloud(source, applied);
  const IcpResult r = alignPointToPlane(source, target);
  const auto [deg, mm] = residualMotion(r.transform, applied);
  std::printf("noisy: %d iterations, %zu pairs, rms %.4f -> %.4f mm, error %.5f deg %.5f mm\n", r.iterations, r.pairs,
              r.rmsBeforeMm, r.rmsAfterMm, deg, mm);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(mm, 0.05);
  EXPECT_LT(deg, 0.05);
  EXPECT_LT(r.rmsAfterMm, 0.15);
}

TEST(Icp, CloudsWithoutOverlapGiveNoCorrection) {
  const sl::PointCloud target = bumpyCloud(1.0, 0.0, 50, 0.0, 5);
  sl::PointCloud source = bumpyCloud(1.0, 0.0, 50, 0.0, 6);
  Eigen::Isometry3d apart = Eigen::Isometry3d::Identity();
  apart.translation() = Eigen::Vector3d(300, 0, 0);
  transformCloud(source, apart);
  const IcpResult r = alignPointToPlane(source, target);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.pairs, 0u);
  EXPECT_TRUE(r.transform.isApprox(Eigen::Isometry3d::Identity()));
}

TEST(Icp, BadInputIsRejected) {
  const sl::PointCloud target = bumpyCloud(2.0, 0.0, 20, 0.0, 7);
  EXPECT_THROW(alignPointToPlane(sl::PointCloud{}, target), InvalidInputError);
  EXPECT_THROW(alignPointToPlane(target, sl::PointCloud{}), InvalidInputError);
  sl::PointCloud noNormals = target;
  noNormals.normals.pop_back();
  EXPECT_THROW(alignPointToPlane(noNormals, target), InvalidInputError);
  IcpParams bad;
  bad.maxCorrespondenceMm = 0;
  EXPECT_THROW(alignPointToPlane(target, target, bad), InvalidInputError);
}

TEST(Normals, PlaneFitIsCloserToTheTruthThanNoisyInputNormals) {
  sl::PointCloud pc = bumpyCloud(0.3, 0.0, 30, 0.03, 8);
  const std::vector<Eigen::Vector3f> truth = pc.normals;
  std::mt19937 rng(9);
  std::normal_distribution<float> jitter(0.0f, 0.05f);
  for (auto& n : pc.normals) n = (n + Eigen::Vector3f(jitter(rng), jitter(rng), jitter(rng))).normalized();
  auto meanAngle = [&] {
    double s = 0;
    for (std::size_t i = 0; i < pc.size(); ++i) s += std::acos(std::min(1.0f, pc.normals[i].dot(truth[i])));
    return s / double(pc.size()) / kDeg;
  };
  const double before = meanAngle();
  estimateNormals(pc, {.radiusPx = 3});
  const double after = meanAngle();
  std::printf("normals: mean error %.3f deg -> %.3f deg\n", before, after);
  EXPECT_LT(after, 0.5 * before);
  for (std::size_t i = 0; i < pc.size(); ++i) ASSERT_GT(pc.normals[i].dot(truth[i]), 0.0f);  // orientation kept
}

// Signed distance grid of a sphere (negative inside).
DenseGrid sphereGrid(int n, double spacing, double radius) {
  DenseGrid g;
  g.nx = g.ny = g.nz = n;
  g.spacing = spacing;
  g.origin = Eigen::Vector3d::Constant(-0.5 * (n - 1) * spacing);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        g.values.push_back(float((g.origin + spacing * Eigen::Vector3d(i, j, k)).norm() - radius));
  return g;
}

TEST(MarchingCubes, SphereIsAClosedOutwardManifoldOfGenusZero) {
  const Mesh m = marchingCubes(sphereGrid(40, 1.0, 15.0));
  const MeshTopology t = topology(m);
  EXPECT_TRUE(t.closedManifold());
  EXPECT_EQ(long(m.V.rows()) - long(t.edges) + long(m.F.rows()), 2);  // Euler characteristic of a sphere
  double worst = 0, outward = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) worst = std::max(worst, std::abs(m.V.row(v).norm() - 15.0));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    outward += (b - a).cross(c - a).dot(a + b + c);
  }
  EXPECT_LT(worst, 0.05);   // linear interpolation of an exact distance field, 1 mm voxels, r = 15 mm
  EXPECT_GT(outward, 0.0);  // counter-clockwise seen from the positive (outside) side
}

TEST(MarchingCubes, EveryCaseOfARandomFieldChainsIntoAClosedManifold) {
  // Random values inside, positive on the border: all 256 cases occur, and ambiguous faces must be cut alike by
  // both cells sharing them, else edges would be left with one face.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  DenseGrid g;
  g.nx = g.ny = g.nz = 24;
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        const bool border = i == 0 || j == 0 || k == 0 || i == 23 || j == 23 || k == 23;
        g.values.push_back(border ? 1.0f : u(rng));
      }
  const Mesh m = marchingCubes(g);
  const MeshTopology t = topology(m);
  EXPECT_GT(m.F.rows(), 10000);
  EXPECT_EQ(t.boundaryEdges, 0u);
  EXPECT_EQ(t.nonManifoldEdges, 0u);
  EXPECT_EQ(t.inconsistentEdges, 0u);
}

TEST(MarchingCubes, BadGridIsRejected) {
  DenseGrid g = sphereGrid(4, 1.0, 1.0);
  g.values.pop_back();
  EXPECT_THROW(marchingCubes(g), InvalidInputError);
  g = sphereGrid(4, 1.0, 1.0);
  g.spacing = 0;
  EXPECT_THROW(marchingCubes(g), InvalidInputError);
}

// A regular grid mesh of the plane z = 0 over [0, n]², without the faces whose centre lies within holeRadius of
// (cx, cy).
Mesh gridMesh(int n, double holeRadius, double cx, double cy) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.V.row(j * (n + 1) + i) << i, j, 0;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (std::hypot(i + 0.5 - cx, j + 0.5 - cy) < holeRadius) continue;
      const int a = j * (n + 1) + i;
      f.emplace_back(a, a + 1, a + n + 2);
      f.emplace_back(a, a + n + 2, a + n + 1);
    }
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) = f[i].transpose();
  return m;
}

TEST(HoleFilling, FillsASmallHoleAndKeepsTheOuterBoundary) {
  Mesh m = gridMesh(30, 3.0, 15, 15);
  ASSERT_EQ(boundaryLoops(m).size(), 2u);
  const double before = surfaceArea(m);
  std::size_t open = 0;
  EXPECT_EQ(fillHoles(m, 12.0, 30, &open), 1u);
  EXPECT_EQ(open, 1u);
  const MeshTopology t = topology(m);
  EXPECT_EQ(t.boundaryLoops, 1u);
  EXPECT_EQ(t.nonManifoldEdges + t.inconsistentEdges + t.nonManifoldVertices, 0u);
  EXPECT_NEAR(surfaceArea(m), 900.0, 1e-6);  // the patch lies in the plane: exactly the missing area
  EXPECT_GT(surfaceArea(m), before + 20.0);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) ASSERT_NEAR(m.V(v, 2), 0.0, 1e-9);
}

TEST(HoleFilling, LeavesAHoleLargerThanTheLimitOpen) {
  Mesh m = gridMesh(40, 9.0, 20, 20);  // about 18 mm across
  std::size_t open = 0;
  EXPECT_EQ(fillHoles(m, 12.0, 30, &open), 0u);
  EXPECT_EQ(open, 2u);
  EXPECT_EQ(boundaryLoops(m).size(), 2u);
}

TEST(Components, KeepsTheLargestAndSplitsBowTies) {
  Mesh a = gridMesh(10, 0, 0, 0), b = gridMesh(3, 0, 0, 0);
  Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, (b.V.rowwise() + Eigen::RowVector3d(50, 0, 0));
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + int(a.V.rows())).matrix();
  EXPECT_EQ(keepLargestComponents(m), 1u);
  EXPECT_EQ(m.F.rows(), a.F.rows());
  EXPECT_EQ(m.V.rows(), a.V.rows());

  // Two triangles touching at one vertex: one vertex, two fans.
  Mesh bow;
  bow.V.resize(5, 3);
  bow.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0;
  bow.F.resize(2, 3);
  bow.F << 0, 1, 2, 0, 3, 4;
  EXPECT_EQ(topology(bow).nonManifoldVertices, 1u);
  EXPECT_EQ(splitNonManifoldVertices(bow), 1u);
  EXPECT_EQ(bow.V.rows(), 6);
  EXPECT_EQ(topology(bow).nonManifoldVertices, 0u);
}

// Points of the sphere |x - c| = r seen from `camera`: rays on an angular grid of `stepRad`, depth noise along the
// ray, analytic normals (toward the camera side, i.e. outward).
sl::PointCloud sphereView(const Eigen::Vector3d& camera, const Eigen::Vector3d& c, double r, double stepRad,
                          double noiseMm, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noiseMm);
  sl::PointCloud pc;
  const Eigen::Vector3d axis = (c - camera).normalized();
  const Eigen::Vector3d ux = axis.cross(Eigen::Vector3d::UnitY()).normalized(), uy = axis.cross(ux);
  const double half = std::asin(r / (c - camera).norm());
  const int n = int(half / stepRad);
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const Eigen::Vector3d d = (axis + std::tan(i * stepRad) * ux + std::tan(j * stepRad) * uy).normalized();
      const Eigen::Vector3d oc = camera - c;
      const double b = d.dot(oc), disc = b * b - (oc.squaredNorm() - r * r);
      if (disc <= 0) continue;
      const double s = -b - std::sqrt(disc);
      const Eigen::Vector3d p = camera + s * d, nrm = (p - c) / r;
      if (nrm.dot(-d) < 0.26) continue;  // beyond 75° from the view: the triangulation drops such points
      pc.points.push_back((p + noise(rng) * d).cast<float>());
      pc.normals.push_back(nrm.cast<float>());
      pc.confidence.push_back(1.0f);
      pc.pixel.emplace_back(float(i + n), float(j + n));
    }
  return pc;
}

// The sphere of the Surface tests (centre, radius) seen by three cameras, 0.05 mm of noise per view.
const Eigen::Vector3d kSphereCentre(0, 0, 500);
constexpr double kSphereRadius = 60;
std::vector<Eigen::Vector3d> sphereCameras() { return {{-280, 0, 90}, {0, 0, 0}, {280, 0, 90}}; }
std::vector<sl::PointCloud> sphereClouds(const std::vector<Eigen::Vector3d>& cams) {
  std::vector<sl::PointCloud> clouds;
  for (std::size_t i = 0; i < cams.size(); ++i)
    clouds.push_back(sphereView(cams[i], kSphereCentre, kSphereRadius, 0.0008, 0.05, 20 + unsigned(i)));
  return clouds;
}

TEST(Surface, SphereSeenByThreeCamerasIsAccurateAndManifold) {
  const Eigen::Vector3d c = kSphereCentre;
  const double r = kSphereRadius;
  const std::vector<Eigen::Vector3d> cams = sphereCameras();
  const std::vector<sl::PointCloud> clouds = sphereClouds(cams);
  SurfaceParams sp;
  sp.voxelMm = 1.0;
  SurfaceReport rep;
  const Mesh m = fuseSurface(clouds, cams, sp, &rep);
  double sq = 0, worst = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    const double e = (m.V.row(v).transpose() - c).norm() - r;
    sq += e * e;
    worst = std::max(worst, std::abs(e));
  }
  const double rms = std::sqrt(sq / double(m.V.rows()));
  const MeshTopology t = topology(m);
  std::printf("sphere: %ld vertices, radial RMS %.4f mm, max %.3f mm, %zu open loops, %.0f/%.0f/%.0f ms\n",
              long(m.V.rows()), rms, worst, t.boundaryLoops, rep.integrateMs, rep.extractMs, rep.cleanupMs);
  EXPECT_LT(rms, 0.05);
  EXPECT_LT(worst, 0.5);
  EXPECT_EQ(t.nonManifoldEdges, 0u);
  EXPECT_EQ(t.inconsistentEdges, 0u);
  EXPECT_EQ(t.nonManifoldVertices, 0u);
  EXPECT_EQ(t.boundaryLoops, 1u);  // the back of the sphere, unseen, stays open
  ASSERT_TRUE(m.hasNormals());
  std::size_t outward = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) outward += m.N.row(v).dot(m.V.row(v) - c.transpose()) > 0;
  EXPECT_GT(
      double(outward),
      0.995 *
          double(m.V.rows()));  // all but the curled rim at the silhouette  // CCW seen from outside = from the cameras
}

// RMS of the vertices' radial distance to the fixture sphere (mm).
double sphereRms(const Mesh& m) {
  double sq = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v)
    sq += std::pow((m.V.row(v).transpose() - kSphereCentre).norm() - kSphereRadius, 2);
  return std::sqrt(sq / double(m.V.rows()));
}

// Needles: triangles whose 2·area is below 0.1 of their longest edge squared.
std::size_t needleCount(const Mesh& m) {
  std::size_t n = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    n += (b - a).cross(c - a).norm() < 0.1 * longest2;
  }
  return n;
}

TEST(Surface, SnappingRemovesTheNeedlesAndKeepsTheSurfaceAndItsTopology) {
  const std::vector<Eigen::Vector3d> cams = sphereCameras();
  const std::vector<sl::PointCloud> clouds = sphereClouds(cams);
  SurfaceParams plain;
  plain.voxelMm = 1.0;
  plain.snapFraction = 0;
  plain.relaxIterations = 0;  // snapping alone (the relaxation: below)
  SurfaceParams snapped = plain;
  snapped.snapFraction = 0.2;
  SurfaceReport rp, rs;
  const Mesh a = fuseSurface(clouds, cams, plain, &rp);
  const Mesh b = fuseSurface(clouds, cams, snapped, &rs);
  std::printf("plain: %ld vertices, %zu needles, RMS %.4f mm; snapped: %ld vertices (%zu merged), %zu needles, "
              "RMS %.4f mm\n",
              long(a.V.rows()), needleCount(a), sphereRms(a), long(b.V.rows()), rs.snappedVertices, needleCount(b), sphereRms(b));
  EXPECT_EQ(rp.snappedVertices, 0u);
  EXPECT_GT(rs.snappedVertices, 0u);
  EXPECT_LT(double(needleCount(b)), 0.25 * double(needleCount(a)));
  EXPECT_LT(sphereRms(b), 0.05);
  const MeshTopology t = topology(b);
  EXPECT_EQ(t.nonManifoldEdges, 0u);
  EXPECT_EQ(t.inconsistentEdges, 0u);
  EXPECT_EQ(t.nonManifoldVertices, 0u);
  EXPECT_EQ(t.boundaryLoops, 1u);
  SurfaceParams bad = snapped;
  bad.snapFraction = 0.5;  // a vertex could be claimed by both ends of its edge
  EXPECT_THROW(fuseSurface(clouds, cams, bad), InvalidInputError);
}

// The smallest angle of each triangle, degrees.
std::vector<double> minAngles(const Mesh& m) {
  std::vector<double> out;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    double best = 180;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = m.V.row(m.F(f, k)), b = m.V.row(m.F(f, (k + 1) % 3)), c = m.V.row(m.F(f, (k + 2) % 3));
      const double cosA = (b - a).normalized().dot((c - a).normalized());
      best = std::min(best, std::acos(std::clamp(cosA, -1.0, 1.0)) * 180 / std::numbers::pi);
    }
    out.push_back(best);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Tangential relaxation after the snapping: rounder triangles (fewer thin ones, a larger 1st percentile of the
// smallest angle), the same topology and open border, the surface where it was.
TEST(Surface, RelaxationRoundsTheTrianglesAndKeepsTheSurface) {
  const std::vector<Eigen::Vector3d> cams = sphereCameras();
  const std::vector<sl::PointCloud> clouds = sphereClouds(cams);
  SurfaceParams off;
  off.voxelMm = 1.0;
  off.relaxIterations = 0;
  SurfaceParams on = off;
  on.relaxIterations = 3;
  const Mesh a = fuseSurface(clouds, cams, off), b = fuseSurface(clouds, cams, on);
  ASSERT_EQ(a.V.rows(), b.V.rows());
  ASSERT_TRUE(a.F == b.F);
  const std::vector<double> ma = minAngles(a), mb = minAngles(b);
  const double p1a = ma[ma.size() / 100], p1b = mb[mb.size() / 100];
  std::printf("relaxation: needles %zu -> %zu, smallest angle p1 %.1f -> %.1f deg, median %.1f -> %.1f deg, RMS %.4f -> "
              "%.4f mm\n", needleCount(a), needleCount(b), p1a, p1b, ma[ma.size() / 2], mb[mb.size() / 2], sphereRms(a), sphereRms(b));
  EXPECT_LT(double(needleCount(b)), 0.5 * double(needleCount(a)) + 1);
  EXPECT_GT(p1b, p1a + 3.0);
  EXPECT_LT(sphereRms(b), sphereRms(a) + 0.003);
  // The open border stays exactly where it was.
  for (const auto& loop : boundaryLoops(a))
    for (int v : loop) ASSERT_TRUE(a.V.row(v) == b.V.row(v)) << v;
  Mesh m = a;
  EXPECT_THROW(relaxTangentially(m, 1, 0.0), InvalidInputError);
  EXPECT_THROW(relaxTangentially(m, -1), InvalidInputError);
}

// The scan's outer border smoothed as a curve: a disc of rings (radii 10-30 mm) whose border runs in teeth (every
// other vertex 0.3 mm out, the rest 0.3 mm in) comes out round at its radius; the displacement is carried into the
// three rings inside, falling off (3/4 of the border's next to it), and the rest stays.
TEST(Surface, BorderSmoothingRemovesTheTeethAndKeepsTheBordersSize) {
  constexpr int n = 60, rings = 5;
  constexpr double r = 30.0;
  Mesh m;
  m.V.resize(1 + rings * n, 3);
  m.F.resize(n + 2 * (rings - 1) * n, 3);
  m.V.row(0) << 0, 0, 500;
  auto at = [](int ringIndex, int i) { return 1 + ringIndex * n + (i % n); };  // ringIndex 0 = radius 10
  for (int k = 0; k < rings; ++k)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * std::numbers::pi * i / n;
      const double ri = 10.0 + 5.0 * k + (k == rings - 1 ? (i % 2 ? 0.3 : -0.3) : 0.0);
      m.V.row(at(k, i)) << ri * std::cos(a), ri * std::sin(a), 500;
    }
  int f = 0;
  for (int i = 0; i < n; ++i) m.F.row(f++) << 0, at(0, i), at(0, i + 1);
  for (int k = 0; k + 1 < rings; ++k)
    for (int i = 0; i < n; ++i) {
      m.F.row(f++) << at(k, i), at(k + 1, i), at(k + 1, i + 1);
      m.F.row(f++) << at(k, i), at(k + 1, i + 1), at(k, i + 1);
    }
  const Mesh before = m;
  smoothOuterBorder(m, 0);
  EXPECT_TRUE(m.V == before.V);
  smoothOuterBorder(m, 20);
  std::vector<double> rs;
  for (int i = 0; i < n; ++i) rs.push_back(m.V.row(at(rings - 1, i)).head<2>().norm());
  const double mean = std::accumulate(rs.begin(), rs.end(), 0.0) / n;
  double worst = 0;
  for (double x : rs) worst = std::max(worst, std::abs(x - mean));
  std::printf("border smoothing: teeth +-0.300 -> +-%.4f mm, mean radius %.4f mm (of %.1f)\n", worst, mean, r);
  EXPECT_LT(worst, 0.03);
  EXPECT_NEAR(mean, r, 0.01 * r);
  EXPECT_TRUE(m.F == before.F);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) EXPECT_DOUBLE_EQ(m.V(v, 2), 500.0);
  // Ring 1 inside the border (radius 25) moves by 3/4 of its border neighbours' mean displacement; ring 4 (radius 10)
  // and the centre stay.
  const MatX3d d = m.V - before.V;
  for (int i = 0; i < n; ++i) {
    // (its border neighbours: the vertices at i and i + 1 of the border ring)
    const Eigen::RowVector3d expected = 0.75 * 0.5 * (d.row(at(rings - 1, i)) + d.row(at(rings - 1, i + 1)));
    EXPECT_LT((d.row(at(rings - 2, i)) - expected).norm(), 1e-12) << i;
    EXPECT_TRUE(d.row(at(0, i)).isZero()) << i;
  }
  EXPECT_TRUE(d.row(0).isZero());
  EXPECT_THROW(smoothOuterBorder(m, 1, 0.5, -0.4), InvalidInputError);
  EXPECT_THROW(smoothOuterBorder(m, 1, 1.0), InvalidInputError);
  EXPECT_THROW(smoothOuterBorder(m, -1), InvalidInputError);
  EXPECT_THROW(smoothOuterBorder(m, 1, 0.5, -0.53, -1), InvalidInputError);
}

// A border vertex whose smoothing would turn a triangle over does not get that far: a spike 3 mm out of a square's
// edge, with the vertex below it inside the spike, 1.5 mm past the edge's line, keeps every triangle facing the same
// way (unguarded, the spike's tip comes down to 1.2 mm past the line and passes that vertex).
TEST(Surface, BorderSmoothingTurnsNoTriangleOver) {
  // A 6 x 6 grid of 1 mm with its top-middle border vertex pulled 3 mm up (a spike) and the vertex below it 2.5 mm up.
  constexpr int g = 6;
  Mesh m;
  m.V.resize(g * g, 3);
  for (int y = 0; y < g; ++y)
    for (int x = 0; x < g; ++x) m.V.row(y * g + x) << x, y, 0;
  m.V(5 * g + 3, 1) += 3.0;
  m.V(4 * g + 3, 1) += 2.5;
  m.F.resize(2 * (g - 1) * (g - 1), 3);
  int f = 0;
  for (int y = 0; y + 1 < g; ++y)
    for (int x = 0; x + 1 < g; ++x) {
      const int a = y * g + x;
      m.F.row(f++) << a, a + 1, a + g + 1;
      m.F.row(f++) << a, a + g + 1, a + g;
    }
  const Mesh before = m;
  smoothOuterBorder(m, 20, 0.5, -0.53, 0);  // nothing carried inside: the guard alone keeps the triangles
  double moved = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) moved = std::max(moved, (m.V.row(v) - before.V.row(v)).norm());
  EXPECT_GT(moved, 0.5);  // the spike did come down
  for (Eigen::Index k = 0; k < m.F.rows(); ++k) {
    const Eigen::Vector3d a = m.V.row(m.F(k, 0)), b = m.V.row(m.F(k, 1)), c = m.V.row(m.F(k, 2));
    EXPECT_GT((b - a).cross(c - a).z(), 0.0) << "face " << k;
  }
}

// Points of the plane z = 500 from a camera at `camera` on a grid of `step` mm, without the disc of `holeRadius`
// around (hx, hy), with a 0.1 % sprinkle of lone outliers 20-60 mm in front of the plane and five specks (40 points
// within 1 mm, dust or a fly) 30 mm in front of it.
sl::PointCloud planeView(const Eigen::Vector3d& camera, double step, double holeRadius, double hx, double hy,
                         unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.04);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  sl::PointCloud pc;
  int row = 0;
  for (double y = -60; y <= 60; y += step, ++row) {
    int col = 0;
    for (double x = -60; x <= 60; x += step, ++col) {
      if (std::hypot(x - hx, y - hy) < holeRadius) continue;
      Eigen::Vector3d p(x, y, 500 + noise(rng));
      if (u(rng) < 0.001) p.z() -= 20 + 40 * u(rng);
      pc.points.push_back(p.cast<float>());
      pc.normals.push_back(Eigen::Vector3f(0, 0, -1));
      pc.confidence.push_back(0.8f);
      pc.pixel.emplace_back(float(col), float(row));
    }
  }
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d p = Eigen::Vector3d(-40 + 20 * k, 30, 470) + Eigen::Vector3d(u(rng), u(rng), u(rng));
      pc.points.push_back(p.cast<float>());
      pc.normals.push_back((p - camera).normalized().cast<float>() * -1.0f);
      pc.confidence.push_back(0.8f);
      pc.pixel.emplace_back(float(k), float(i));
    }
  return pc;
}

TEST(Surface, PlaneWithAGapGetsItFilledButKeepsItsBorderAndDropsOutliers) {
  const std::vector<Eigen::Vector3d> cams = {{-150, 0, 0}, {150, 0, 0}};
  std::vector<sl::PointCloud> clouds;
  for (std::size_t i = 0; i < cams.size(); ++i)
    clouds.push_back(planeView(cams[i], 0.25, 4.0, 10, -5, 30 + unsigned(i)));  // an 8 mm gap in both views
  SurfaceParams sp;
  sp.voxelMm = 0.8;
  SurfaceReport rep;
  const Mesh m = fuseSurface(clouds, cams, sp, &rep);
  const MeshTopology t = topology(m);
  double sq = 0, worst = 0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    sq += (m.V(v, 2) - 500) * (m.V(v, 2) - 500);
    worst = std::max(worst, std::abs(m.V(v, 2) - 500));
  }
  std::printf("plane: %ld vertices, RMS %.4f mm, max %.3f, filled %zu, open %zu, dropped %zu components\n",
              long(m.V.rows()), std::sqrt(sq / double(m.V.rows())), worst, rep.filledHoles, rep.openBoundaries,
              rep.removedComponents);
  EXPECT_EQ(rep.filledHoles, 1u);
  EXPECT_EQ(rep.openBoundaries, 1u);
  EXPECT_EQ(t.boundaryLoops, 1u);
  EXPECT_GT(rep.removedComponents, 0u);  // the outliers' specks
  EXPECT_LT(std::sqrt(sq / double(m.V.rows())), 0.03);
  EXPECT_LT(worst, 0.3);  // no outlier speck is left, the filled patch is flat
  EXPECT_EQ(t.nonManifoldEdges + t.inconsistentEdges + t.nonManifoldVertices, 0u);
  // The outer border stays where the data ends (within a voxel or two), it is not closed or shrunk.
  const Aabb box = bounds(m);
  EXPECT_NEAR(box.min.x(), -60, 1.6);
  EXPECT_NEAR(box.max.y(), 60, 1.6);
}

TEST(Surface, VoxelSizeFollowsTheTargetVertexCount) {
  const std::vector<Eigen::Vector3d> cams = {{0, 0, 0}};
  const std::vector<sl::PointCloud> clouds = {planeView(cams[0], 0.25, 0, 0, 0, 40)};
  SurfaceParams sp;
  sp.targetVertices = 20000;
  SurfaceReport rep;
  const Mesh m = fuseSurface(clouds, cams, sp, &rep);
  std::printf("target 20000 vertices: voxel %.3f mm, %ld vertices\n", rep.voxelMm, long(m.V.rows()));
  EXPECT_GT(m.V.rows(), 15000);
  EXPECT_LT(m.V.rows(), 25000);
}

TEST(Surface, BadInputIsRejected) {
  const std::vector<Eigen::Vector3d> cams = {{0, 0, 0}, {100, 0, 0}};
  const std::vector<sl::PointCloud> two = {planeView(cams[0], 2.0, 0, 0, 0, 1), planeView(cams[1], 2.0, 0, 0, 0, 2)};
  EXPECT_THROW(fuseSurface({}, {}), InvalidInputError);
  EXPECT_THROW(fuseSurface(two, std::span(cams).first(1)), InvalidInputError);
  std::vector<sl::PointCloud> broken = two;
  broken[1].confidence.pop_back();
  EXPECT_THROW(fuseSurface(broken, cams), InvalidInputError);
  const std::vector<sl::PointCloud> empty(2);
  EXPECT_THROW(fuseSurface(empty, cams), InvalidInputError);
  SurfaceParams bad;
  bad.voxelMm = -1;
  EXPECT_THROW(fuseSurface(two, cams, bad), InvalidInputError);
  bad.voxelMm = 0.01;  // finer than any point spacing: refused rather than allocating blocks per point
  EXPECT_THROW(fuseSurface(two, cams, bad), InvalidInputError);
  // Non-finite and absurdly far points are ignored, not hashed into overflowing keys.
  std::vector<sl::PointCloud> wild = two;
  wild[0].points[0] = Eigen::Vector3f(std::nanf(""), 0, 0);
  wild[0].points[1] = Eigen::Vector3f(1e12f, -1e12f, 1e12f);
  SurfaceParams coarse;
  coarse.voxelMm = 2.0;
  SurfaceReport rep;
  const Mesh m = fuseSurface(wild, cams, coarse, &rep);
  EXPECT_EQ(rep.points, two[0].size() + two[1].size() - 2);
  EXPECT_LT(bounds(m).extent().maxCoeff(), 200.0);
  sl::PointCloud nan = two[0];
  for (auto& p : nan.points) p = Eigen::Vector3f::Constant(std::nanf(""));
  EXPECT_THROW(alignPointToPlane(nan, two[1]), InvalidInputError);
}

}  // namespace
}  // namespace facebooth::fusion
