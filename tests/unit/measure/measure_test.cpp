// measure_test: the AABB tree's closest points and ray casts against brute force; scan-vs-reference distances and
// completeness on analytic scenes with exact answers; the frontal face region on a real scan seated in the booth.
#include "facebooth/core/error.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/measure/surface_comparison.hpp"
#include "facebooth/simulator/placement.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace facebooth::measure {
namespace {

// Brute force, written apart from Ericson's region tests: the projection onto the plane if it falls inside,
// else the nearest of the three edges.
double bruteDistance(const Mesh& m, const Eigen::Vector3d& p, int* faceOut = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    double d = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.squaredNorm() > 0) {
      const Eigen::Vector3d q = p - n.dot(p - a) / n.squaredNorm() * n;
      const double s0 = (b - a).cross(q - a).dot(n), s1 = (c - b).cross(q - b).dot(n), s2 = (a - c).cross(q - c).dot(n);
      if (s0 >= 0 && s1 >= 0 && s2 >= 0) d = (p - q).norm();
    }
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const double l2 = (v - u).squaredNorm();
      const double t = l2 > 0 ? std::clamp((p - u).dot(v - u) / l2, 0.0, 1.0) : 0.0;
      d = std::min(d, (p - (u + t * (v - u))).norm());
    }
    if (d < best) {
      best = d;
      if (faceOut) *faceOut = f;
    }
  }
  return best;
}

// A grid of (n × n) squares, 2 triangles each, in the plane z = zMm, x and y in [-half, half], normals toward -z
// (the camera). Squares for which skip(xCentre, yCentre) is true are left out (a hole).
template <class Skip>
Mesh planeGrid(double half, int n, double zMm, Skip skip) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.V.row(i * (n + 1) + j) << -half + 2 * half * j / n, -half + 2 * half * i / n, zMm;
  std::vector<Eigen::Vector3i> faces;
  const double h = 2 * half / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (skip(-half + (j + 0.5) * h, -half + (i + 0.5) * h)) continue;
      const int v00 = i * (n + 1) + j, v01 = v00 + 1, v10 = v00 + n + 1, v11 = v10 + 1;
      // Counter-clockwise seen from the camera (from -z): normal (b-a)×(c-a) points to -z.
      faces.emplace_back(v00, v10, v01);
      faces.emplace_back(v01, v10, v11);
    }
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

Mesh planeGrid(double half, int n, double zMm) {
  return planeGrid(half, n, zMm, [](double, double) { return false; });
}

// A UV sphere with outward normals, vertices on the sphere (an inscribed polyhedron).
Mesh uvSphere(const Eigen::Vector3d& c, double r, int seg) {
  Mesh m;
  const int rings = seg / 2;
  m.V.resize((rings - 1) * seg + 2, 3);
  m.V.row(0) = (c + Eigen::Vector3d(0, -r, 0)).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const double th = std::numbers::pi * i / rings, ph = 2 * std::numbers::pi * j / seg;
      m.V.row(1 + (i - 1) * seg + j) =
          (c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), -std::cos(th), std::sin(th) * std::sin(ph)))
              .transpose();
    }
  const int south = static_cast<int>(m.V.rows()) - 1;
  m.V.row(south) = (c + Eigen::Vector3d(0, r, 0)).transpose();
  std::vector<Eigen::Vector3i> faces;
  auto at = [seg](int i, int j) { return 1 + (i - 1) * seg + (j % seg); };
  for (int j = 0; j < seg; ++j) faces.emplace_back(0, at(1, j + 1), at(1, j));
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < seg; ++j) {
      faces.emplace_back(at(i, j), at(i, j + 1), at(i + 1, j));
      faces.emplace_back(at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
    }
  for (int j = 0; j < seg; ++j) faces.emplace_back(south, at(rings - 1, j), at(rings - 1, j + 1));
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  // Outward normals: a positive enclosed volume (divergence theorem about the centre).
  double volume = 0;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)).transpose() - c, b = m.V.row(m.F(f, 1)).transpose() - c,
                          d = m.V.row(m.F(f, 2)).transpose() - c;
    volume += a.dot(b.cross(d)) / 6;
  }
  if (volume < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

// The Lee Perry-Smith head from the shared data, in mm, seated in the booth by the simulator (nose tip at
// (0, 0, 500) of the rig frame): loaded once for the suite.
const Mesh& seatedLee() {
  static const Mesh mesh = [] {
    io::ReadOptions ro;
    ro.units = io::Units::Auto;
    ro.loadTexture = false;
    return sim::placeAtSeat(io::readMesh(std::string(FACEBOOTH_DATA_DIR) + "/scans/lee_perry_smith/LeePerrySmith.obj",
                                         ro),
                            sim::SeatParams{});
  }();
  return mesh;
}

TEST(ClosestPointQuery, MatchesBruteForceOnARealScan) {
  const Mesh& lee = seatedLee();
  const ClosestPointQuery tree(lee);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> vertex(0, static_cast<int>(lee.V.rows()) - 1);
  std::normal_distribution<double> offset(0.0, 5.0);
  const Aabb box = bounds(lee);
  std::uniform_real_distribution<double> ux(box.min.x() - 50, box.max.x() + 50), uy(box.min.y() - 50, box.max.y() + 50),
      uz(box.min.z() - 50, box.max.z() + 50);
  for (int i = 0; i < 400; ++i) {
    // Half near the surface (the hard case: many candidate triangles), half anywhere around the head.
    const Eigen::Vector3d p = i % 2 == 0 ? Eigen::Vector3d(lee.V.row(vertex(rng)).transpose() +
                                                           Eigen::Vector3d(offset(rng), offset(rng), offset(rng)))
                                         : Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
    const auto hit = tree.closest(p);
    const double expected = bruteDistance(lee, p);
    ASSERT_NEAR(hit.distance, expected, 1e-9) << "point " << p.transpose();
    // The hit is consistent: point = barycentric combination of its face's corners, at the reported distance.
    const Eigen::Vector3d q = hit.barycentric[0] * lee.V.row(lee.F(hit.face, 0)).transpose() +
                              hit.barycentric[1] * lee.V.row(lee.F(hit.face, 1)).transpose() +
                              hit.barycentric[2] * lee.V.row(lee.F(hit.face, 2)).transpose();
    EXPECT_LT((q - hit.point).norm(), 1e-9);
    EXPECT_NEAR((p - hit.point).norm(), hit.distance, 1e-9);
    EXPECT_GE(hit.barycentric.minCoeff(), -1e-12);
    EXPECT_NEAR(hit.barycentric.sum(), 1.0, 1e-12);
  }
}

TEST(ClosestPointQuery, MatchesBruteForceOnRandomTriangles) {
  // A triangle soup with slivers and zero-area triangles (collinear corners, a repeated corner).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-10, 10);
  Mesh soup;
  const int n = 300;
  soup.V.resize(3 * n, 3);
  soup.F.resize(n, 3);
  for (int f = 0; f < n; ++f) {
    Eigen::Vector3d a(u(rng), u(rng), u(rng)), b = a + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                               c = a + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    if (f % 50 == 0) c = a + 0.4 * (b - a);  // collinear
    if (f % 50 == 1) c = b;                  // repeated corner
    soup.V.row(3 * f) = a.transpose();
    soup.V.row(3 * f + 1) = b.transpose();
    soup.V.row(3 * f + 2) = c.transpose();
    soup.F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  const ClosestPointQuery tree(soup);
  MatX3d points(500, 3);
  for (int i = 0; i < points.rows(); ++i) points.row(i) << 1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng);
  const auto hits = tree.closestPoints(points);  // the parallel batch
  ASSERT_EQ(hits.size(), 500u);
  for (int i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    ASSERT_NEAR(hits[i].distance, bruteDistance(soup, p), 1e-9) << "point " << i;
    // Any hint face gives the same exact answer.
    EXPECT_DOUBLE_EQ(tree.closest(p, std::numeric_limits<double>::infinity(), (7 * i) % n).distance, hits[i].distance);
    // maxDistance: the same answer when it is larger, nothing when it is smaller.
    EXPECT_EQ(tree.closest(p, hits[i].distance * 1.01 + 1e-9).face, hits[i].face);
    const auto none = tree.closest(p, hits[i].distance * 0.99);
    EXPECT_EQ(none.face, -1);
    EXPECT_TRUE(std::isinf(none.distance));
  }
}

TEST(ClosestPointQuery, RayCastFindsTheFirstTriangle) {
  // Two parallel planes: the ray from the origin hits the nearer one first, then (from beyond it) the farther one.
  Mesh two = planeGrid(100, 20, 400);
  const Mesh back = planeGrid(100, 20, 600);
  const Eigen::Index nv = two.V.rows(), nf = two.F.rows();
  two.V.conservativeResize(nv + back.V.rows(), 3);
  two.V.bottomRows(back.V.rows()) = back.V;
  two.F.conservativeResize(nf + back.F.rows(), 3);
  two.F.bottomRows(back.F.rows()) = back.F.array() + static_cast<int>(nv);
  const ClosestPointQuery tree(two);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.15, 0.15);  // within both planes (±100 mm at z = 600)
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), 1).normalized();
    const auto front = tree.firstHit(Eigen::Vector3d::Zero(), dir);
    ASSERT_GE(front.face, 0);
    EXPECT_LT(front.face, nf);
    EXPECT_NEAR(front.t, 400 / dir.z(), 1e-9);
    EXPECT_NEAR(front.point.z(), 400, 1e-9);
    const auto behind = tree.firstHit(Eigen::Vector3d::Zero(), dir, front.t + 1e-6);
    ASSERT_GE(behind.face, nf);
    EXPECT_NEAR(behind.t, 600 / dir.z(), 1e-9);
    EXPECT_EQ(tree.firstHit(Eigen::Vector3d::Zero(), dir, 0, 399).face, -1);  // tMax before the first plane
  }
  // A ray away from the planes, one parallel to them (a zero direction component), one that misses beside them.
  EXPECT_EQ(tree.firstHit(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -1)).face, -1);
  EXPECT_EQ(tree.firstHit(Eigen::Vector3d(0, 0, 500), Eigen::Vector3d(1, 0, 0)).face, -1);
  EXPECT_EQ(tree.firstHit(Eigen::Vector3d(150, 0, 0), Eigen::Vector3d(0, 0, 1)).face, -1);
  EXPECT_THROW(tree.firstHit(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), InvalidInputError);
}

TEST(ClosestPointQuery, RejectsAnEmptyOrInvalidMesh) {
  EXPECT_THROW(ClosestPointQuery{Mesh{}}, InvalidInputError);
  Mesh bad = planeGrid(10, 2, 100);
  bad.F(0, 1) = 1000;  // index out of range
  EXPECT_THROW(ClosestPointQuery{bad}, InvalidInputError);
  const ClosestPointQuery tree(planeGrid(10, 2, 100));
  EXPECT_THROW(tree.closest(Eigen::Vector3d(std::nan(""), 0, 0)), InvalidInputError);
}

TEST(SignedDistanceQuery, SignMatchesInsideOutsideNearEdgesAndVertices) {
  // A convex polyhedron (a coarse UV sphere): p is inside iff it lies behind every face plane. Points near its
  // vertices and edges are where a face-normal sign goes wrong; the pseudo-normals must not.
  const Eigen::Vector3d c(0, 0, 600);
  const Mesh sphere = uvSphere(c, 50, 16);
  const SignedDistanceQuery sdf(sphere);
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> vertex(0, static_cast<int>(sphere.V.rows()) - 1);
  std::normal_distribution<double> offset(0.0, 2.0);
  MatX3d points(2000, 3);
  for (int i = 0; i < points.rows(); ++i)
    points.row(i) = sphere.V.row(vertex(rng)) + Eigen::RowVector3d(offset(rng), offset(rng), offset(rng));
  const std::vector<double> d = sdf.signedDistances(points);
  int inside = 0;
  for (int i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    bool in = true;
    for (int f = 0; f < sphere.F.rows(); ++f)
      in = in && (p - sphere.V.row(sphere.F(f, 0)).transpose()).dot(sdf.tree().faceNormal(f)) <= 0;
    inside += in;
    ASSERT_EQ(d[i] < 0, in) << "point " << p.transpose() << " signed distance " << d[i];
    EXPECT_NEAR(std::abs(d[i]), sdf.tree().closest(p).distance, 1e-12);
  }
  EXPECT_GT(inside, 400);  // both sides were exercised
  EXPECT_LT(inside, 1600);
  // A plane facing the camera (normals toward -z): in front of it is +.
  const SignedDistanceQuery plane(planeGrid(100, 10, 500));
  EXPECT_NEAR(plane.signedDistance(Eigen::Vector3d(3, 4, 498)), 2.0, 1e-12);
  EXPECT_NEAR(plane.signedDistance(Eigen::Vector3d(20, 0, 503)), -3.0, 1e-12);  // on a grid line (an edge)
}

TEST(CompareSurfaces, OffsetSphereGivesTheExactOffset) {
  // Scan = the reference polyhedron scaled about the centre so that every vertex lies 0.5 mm outside the sphere.
  // The reference is inscribed in its sphere (|q - c| <= r on it), so |p - q| >= (r + d) - r = d, with equality at
  // the reference vertex: every scan vertex is exactly d from the reference surface.
  const Eigen::Vector3d c(0, 0, 600);
  const double r = 100, d = 0.5;
  const Mesh ref = uvSphere(c, r, 120);
  Mesh scan = ref;
  for (int i = 0; i < scan.V.rows(); ++i) scan.V.row(i) = (c + (scan.V.row(i).transpose() - c) * (r + d) / r).transpose();
  ComparisonParams all;
  all.region = CompareRegion::All;
  const SurfaceComparison s = compareSurfaces(ref, scan, all);
  EXPECT_EQ(s.scanPoints, static_cast<std::size_t>(scan.V.rows()));
  EXPECT_NEAR(s.rmsMm, d, 1e-9);
  EXPECT_NEAR(s.meanMm, d, 1e-9);
  EXPECT_NEAR(s.p95Mm, d, 1e-9);
  EXPECT_NEAR(s.maxMm, d, 1e-9);
  EXPECT_DOUBLE_EQ(s.completeness, 1.0);  // every visible sample within 0.5 mm + the chord sag (< 0.04 mm) ≤ 1 mm
  // The centre camera sees the near cap of the sphere, up to the tangent cone: area 2πr²(1 - sin α), sin α = r/|c|.
  const double visibleCap = 2 * std::numbers::pi * r * r * (1 - r / c.norm());
  EXPECT_NEAR(s.regionAreaMm2, visibleCap, 0.02 * visibleCap);
  EXPECT_NEAR(s.noseTipMm.z(), 500, 1e-9);

  // 1.5 mm out: beyond the 1 mm tolerance everywhere, nothing is complete.
  for (int i = 0; i < scan.V.rows(); ++i)
    scan.V.row(i) = (c + (ref.V.row(i).transpose() - c) * (r + 1.5) / r).transpose();
  const SurfaceComparison far = compareSurfaces(ref, scan, all);
  EXPECT_NEAR(far.rmsMm, 1.5, 1e-9);
  EXPECT_EQ(far.completeness, 0.0);
}

TEST(CompareSurfaces, PlaneWithAHoleHasTheKnownAreaFraction) {
  // Reference: a 200 × 200 mm plane at z = 500 facing the camera; scan: the same with a 40 × 40 mm square hole.
  const Mesh ref = planeGrid(100, 100, 500);
  const Mesh holed = planeGrid(100, 100, 500, [](double x, double y) { return std::abs(x - 20) < 20 && std::abs(y) < 20; });
  ComparisonParams p;
  p.region = CompareRegion::All;
  // A tolerance far below the sample spacing: the uncovered area is exactly the hole's 1600 mm² of 40000 mm².
  p.completenessToleranceMm = 0.01;
  SurfaceComparison s = compareSurfaces(ref, holed, p);
  EXPECT_NEAR(s.regionAreaMm2, 40000, 1e-6);
  EXPECT_NEAR(s.completeness, 1 - 1600.0 / 40000, 1e-12);
  EXPECT_GE(static_cast<double>(s.referenceSamples), 4 * 40000.0);
  EXPECT_EQ(s.rmsMm, 0.0);
  EXPECT_EQ(s.maxMm, 0.0);
  // With the 1 mm tolerance the hole's rim is covered: the uncovered part is the 38 × 38 mm inner square.
  p.completenessToleranceMm = 1.0;
  s = compareSurfaces(ref, holed, p);
  EXPECT_NEAR(s.completeness, 1 - 38.0 * 38.0 / 40000, 0.002);
  // Face region on a plane: the disc of 70 mm radius about the axis (the hole lies inside it).
  p.region = CompareRegion::Face;
  p.completenessToleranceMm = 0.01;
  s = compareSurfaces(ref, holed, p);
  EXPECT_NEAR(s.regionAreaMm2, std::numbers::pi * 70 * 70, 0.01 * std::numbers::pi * 70 * 70);
  EXPECT_NEAR(s.completeness, 1 - 1600.0 / s.regionAreaMm2, 1e-9);
  EXPECT_NEAR(s.noseTipMm.norm(), 500, 1e-9);
}

TEST(CompareSurfaces, FarScanPointsAreMeasuredNotDropped) {
  // Outliers 3 mm in front of a plane (where a bad scan puts spikes) count in max and p95.
  const Mesh ref = planeGrid(100, 50, 500);
  Mesh scan = planeGrid(60, 60, 500);
  for (int i = 0; i < scan.V.rows(); i += 10) scan.V(i, 2) -= 3;
  ComparisonParams all;
  all.region = CompareRegion::All;
  const SurfaceComparison s = compareSurfaces(ref, scan, all);
  EXPECT_NEAR(s.maxMm, 3.0, 1e-9);
  EXPECT_NEAR(s.p95Mm, 3.0, 1e-9);  // 10 % of the vertices are 3 mm off
  const double fraction = static_cast<double>((scan.V.rows() + 9) / 10) / scan.V.rows();
  EXPECT_NEAR(s.rmsMm, std::sqrt(9 * fraction), 1e-9);
  EXPECT_NEAR(s.meanMm, 3 * fraction, 1e-9);
}

TEST(CompareSurfaces, RealScanAgainstItselfIsExact) {
  const Mesh& lee = seatedLee();
  const SurfaceComparison s = compareSurfaces(lee, lee);
  EXPECT_EQ(s.rmsMm, 0.0);
  EXPECT_EQ(s.maxMm, 0.0);
  EXPECT_EQ(s.completeness, 1.0);
  EXPECT_GT(s.scanPoints, 1000u);
  // The simulator seats the nose tip at (0, 0, 500).
  EXPECT_LT((s.noseTipMm - Eigen::Vector3d(0, 0, 500)).norm(), 2.0) << s.noseTipMm.transpose();
  // An adult face seen from the front: between 100 and 250 cm² in the cylinder of 70 mm radius.
  EXPECT_GT(s.regionAreaMm2, 10000);
  EXPECT_LT(s.regionAreaMm2, 25000);
}

TEST(CompareSurfaces, NormalOffsetOfARealScanIsBoundedByTheOffset) {
  // Every scan vertex moved 0.2 mm along its normal: its distance to the reference is at most 0.2 mm (the original
  // vertex lies on the reference) and close to it where the surface is smooth.
  const Mesh& lee = seatedLee();
  Mesh scan = lee;
  scan.V += 0.2 * vertexNormals(lee);
  const SurfaceComparison s = compareSurfaces(lee, scan);
  EXPECT_LE(s.maxMm, 0.2 + 1e-9);
  EXPECT_GT(s.rmsMm, 0.18);
  EXPECT_EQ(s.completeness, 1.0);
}

TEST(FrontalFaceRegion, CoversTheFaceNotTheEarsOrTheBack) {
  const Mesh& lee = seatedLee();
  const std::vector<bool> region = frontalFaceRegion(lee);
  ASSERT_EQ(region.size(), static_cast<std::size_t>(lee.F.rows()));
  const Eigen::Vector3d tip = noseTip(lee);
  const ClosestPointQuery tree(lee);
  double yMin = 1e9, yMax = -1e9, xMin = 1e9, xMax = -1e9;
  for (int f = 0; f < lee.F.rows(); ++f) {
    if (!region[f]) continue;
    const Eigen::Vector3d c = (lee.V.row(lee.F(f, 0)) + lee.V.row(lee.F(f, 1)) + lee.V.row(lee.F(f, 2))).transpose() / 3;
    // Nothing behind the face: the ears and the back of the head lie > 60 mm behind the nose tip.
    EXPECT_LT(c.z() - tip.z(), 60) << "face " << f;
    EXPECT_GT(tree.faceNormal(f).dot(-c.normalized()), std::cos(70.0 * std::numbers::pi / 180) - 1e-9);
    yMin = std::min(yMin, c.y() - tip.y());
    yMax = std::max(yMax, c.y() - tip.y());
    xMin = std::min(xMin, c.x() - tip.x());
    xMax = std::max(xMax, c.x() - tip.x());
  }
  // Forehead to chin (y down) beyond 55 mm of the nose tip; cheek to cheek beyond 50 mm (where the cheek turns past
  // the 70° facing limit).
  EXPECT_LT(yMin, -55);
  EXPECT_GT(yMax, 55);
  EXPECT_LT(xMin, -50);
  EXPECT_GT(xMax, 50);
}

TEST(CompareSurfaces, RejectsBadInput) {
  const Mesh plane = planeGrid(100, 10, 500);
  EXPECT_THROW(compareSurfaces(Mesh{}, plane), InvalidInputError);
  EXPECT_THROW(compareSurfaces(plane, Mesh{}), InvalidInputError);
  // A surface behind the camera: no face in front of it to find the region of.
  const Mesh behind = planeGrid(100, 10, -500);
  try {
    compareSurfaces(behind, behind);
    ADD_FAILURE() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("nose tip"), std::string::npos) << e.what();
  }
  // A surface in front of the camera but facing away from it (the mesh not turned into the rig frame).
  Mesh facingAway = planeGrid(100, 10, 500);
  facingAway.F.col(1).swap(facingAway.F.col(2));
  EXPECT_THROW(frontalFaceRegion(facingAway), InvalidInputError);
  // A scan far from the reference's face region: nothing to measure.
  Mesh away = planeGrid(10, 2, 500);
  away.V.col(0).array() += 400;
  EXPECT_THROW(compareSurfaces(planeGrid(100, 10, 500), away), InvalidInputError);
  ComparisonParams p;
  p.completenessToleranceMm = -1;
  EXPECT_THROW(compareSurfaces(plane, plane, p), InvalidInputError);
  EXPECT_THROW(parseCompareRegion("nose"), InvalidInputError);
  EXPECT_EQ(parseCompareRegion("all"), CompareRegion::All);
}

}  // namespace
}  // namespace facebooth::measure
