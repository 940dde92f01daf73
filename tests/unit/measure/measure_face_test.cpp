// measure_face on analytic shapes with exact answers: the prism volume (plane, cylinder, sphere), the plane-cut
// surface path (plane, sphere, cylinder), angles, the heat map's scale and colour bar, identity edits, bad input.
#include "facebooth/core/error.hpp"
#include "facebooth/measure/anthropometry.hpp"
#include "facebooth/measure/geodesic.hpp"
#include "facebooth/measure/heat_map.hpp"
#include "facebooth/measure/region_figures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>
#include <utility>
#include <vector>

namespace facebooth::measure {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A flat grid in z = 0 over [-half, half]² with the given step (mm), counter-clockwise seen from +z.
Mesh grid(double half, double step) {
  const int n = static_cast<int>(std::lround(2 * half / step));
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.V.row(j * (n + 1) + i) << -half + i * step, -half + j * step, 0;
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      // Alternate the diagonal so the grid has no preferred direction.
      if ((i + j) % 2 == 0) {
        m.F.row(f++) << a, b, d;
        m.F.row(f++) << a, d, c;
      } else {
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << b, d, c;
      }
    }
  return m;
}

// An icosphere of radius r about the origin (level subdivisions), outward winding.
Mesh icosphere(double r, int level) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    const auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = std::move(g);
  }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = r * v[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

// An open cylinder of radius r about the y axis, y in [0, length], nTheta around, nY rings of quads; outward.
Mesh cylinder(double r, double length, int nTheta, int nY) {
  Mesh m;
  m.V.resize(nTheta * (nY + 1), 3);
  for (int j = 0; j <= nY; ++j)
    for (int i = 0; i < nTheta; ++i) {
      const double a = 2 * kPi * i / nTheta;
      m.V.row(j * nTheta + i) << r * std::sin(a), length * j / nY, r * std::cos(a);
    }
  m.F.resize(2 * nTheta * nY, 3);
  int f = 0;
  for (int j = 0; j < nY; ++j)
    for (int i = 0; i < nTheta; ++i) {
      const int a = j * nTheta + i, b = j * nTheta + (i + 1) % nTheta, c = a + nTheta, d = b + nTheta;
      // Outward (+radial): at a = 0, a->b runs along +x and a->c along +y, (+x)×(+y) = +z = the outward radius.
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << b, d, c;
    }
  return m;
}

std::vector<int> allVertices(const Mesh& m) {
  std::vector<int> v(static_cast<std::size_t>(m.V.rows()));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

// ---------------------------------------------------------------- region figures

TEST(RegionFigures, FlatPatchTranslatedAlongItsNormalGivesAreaTimesHeightExactly) {
  const Mesh m = grid(50, 2);
  const double h = 1.5;
  MatX3d e = m.V;
  std::vector<int> region;
  for (int i = 0; i < m.V.rows(); ++i)
    if (std::abs(m.V(i, 0)) <= 30 + 1e-9 && std::abs(m.V(i, 1)) <= 30 + 1e-9) {
      region.push_back(i);
      e(i, 2) += h;
    }
  const RegionFigures r = regionFigures(m, e, region);
  // The region faces span exactly [-30, 30]²: A = 3600 mm² = 36 cm², V = A·h = 5400 mm³ = 5.4 ml.
  EXPECT_EQ(r.vertexCount, 31 * 31);
  EXPECT_EQ(r.faceCount, 2 * 30 * 30);
  EXPECT_NEAR(r.areaBeforeCm2, 36.0, 1e-9);
  EXPECT_NEAR(r.areaAfterCm2, 36.0, 1e-9);
  EXPECT_NEAR(r.volumeMl, 5.4, 1e-9);
  EXPECT_NEAR(r.maxDisplacementMm, h, 1e-12);
  EXPECT_NEAR(r.meanDisplacementMm, h, 1e-12);
  EXPECT_NEAR(r.meanNormalDisplacementMm, h, 1e-12);
  // Pushed the other way: the same volume with the opposite sign (inward = removed).
  MatX3d in = m.V;
  for (int i : region) in(i, 2) -= h;
  const RegionFigures q = regionFigures(m, in, region);
  EXPECT_NEAR(q.volumeMl, -5.4, 1e-9);
  EXPECT_NEAR(q.meanNormalDisplacementMm, -h, 1e-12);
  // A slide within the plane encloses no volume (every prism is flat).
  MatX3d slide = m.V;
  for (int i : region) slide(i, 0) += 0.7;
  EXPECT_NEAR(regionFigures(m, slide, region).volumeMl, 0.0, 1e-12);
}

TEST(RegionFigures, GaussianBumpOnAPlaneMatchesItsIntegral) {
  // z = h·exp(-ρ²/2σ²) inside the region (border fixed at ρ ≥ 30 mm, where the bump is < 1e-5 h):
  // V = ∫∫ h exp(-ρ²/2σ²) dA = 2πσ²h (the tail beyond 30 mm is h·2πσ²·exp(-450/σ²) = 1e-5 of it).
  const Mesh m = grid(50, 1);
  const double h = 2.0, sigma = 6.0;
  MatX3d e = m.V;
  std::vector<int> region;
  for (int i = 0; i < m.V.rows(); ++i) {
    const double rho2 = m.V(i, 0) * m.V(i, 0) + m.V(i, 1) * m.V(i, 1);
    if (rho2 > 30.0 * 30.0) continue;
    region.push_back(i);
    e(i, 2) = h * std::exp(-rho2 / (2 * sigma * sigma));
  }
  const RegionFigures r = regionFigures(m, e, region);
  const double expectedMl = 2 * kPi * sigma * sigma * h / 1000.0;
  EXPECT_NEAR(r.volumeMl, expectedMl, 0.002 * expectedMl);
  EXPECT_NEAR(r.maxDisplacementMm, h, 1e-12);
  EXPECT_GT(r.areaAfterCm2, r.areaBeforeCm2);
}

TEST(RegionFigures, SphereShellAndSmoothCapBumpMatchTheirAnalyticVolumes) {
  const double r = 50, h = 2;
  const Mesh m = icosphere(r, 6);  // 40,962 vertices, edges ≈ 1.2 mm
  // (a) the whole sphere pushed out radially by h: the shell 4π/3 ((r+h)³ - r³) = 65.4 ml.
  MatX3d shell = m.V * ((r + h) / r);
  const RegionFigures a = regionFigures(m, shell, allVertices(m));
  const double shellMl = 4 * kPi / 3 * (std::pow(r + h, 3) - std::pow(r, 3)) / 1000.0;
  EXPECT_NEAR(a.volumeMl, shellMl, 0.01 * shellMl);
  EXPECT_NEAR(a.volumeMl, shellMl, 0.001 * shellMl);  // measured: -0.014 % (the inscribed polyhedron)
  // (b) a cap θ < θ0 = 40° pushed out along the radius by δ(θ) = h (1 - (θ/θ0)²)² (a filler-like bump, zero with
  // zero slope at the cap's rim): V = 2π ∫0^θ0 ((r+δ)³ - r³)/3 sin θ dθ (Simpson, 2000 intervals).
  const double theta0 = 40 * kPi / 180;
  const auto delta = [&](double th) { return h * std::pow(1 - (th / theta0) * (th / theta0), 2); };
  MatX3d bump = m.V;
  std::vector<int> region;
  for (int i = 0; i < m.V.rows(); ++i) {
    const double th = std::acos(std::clamp(m.V(i, 2) / m.V.row(i).norm(), -1.0, 1.0));
    if (th >= theta0) continue;
    region.push_back(i);
    bump.row(i) = m.V.row(i) * ((r + delta(th)) / m.V.row(i).norm());
  }
  const int n = 2000;
  double integral = 0;
  for (int k = 0; k <= n; ++k) {
    const double th = theta0 * k / n;
    const double fk = (std::pow(r + delta(th), 3) - r * r * r) / 3 * std::sin(th);
    integral += fk * ((k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2));
  }
  const double capMl = 2 * kPi * integral * theta0 / n / 3 / 1000.0;
  const RegionFigures b = regionFigures(m, bump, region);
  EXPECT_NEAR(b.volumeMl, capMl, 0.01 * capMl);
  EXPECT_NEAR(b.maxDisplacementMm, h, 0.01);
  EXPECT_GT(b.meanNormalDisplacementMm, 0);
  RecordProperty("shell_ml", std::to_string(a.volumeMl) + " vs " + std::to_string(shellMl));
  RecordProperty("cap_ml", std::to_string(b.volumeMl) + " vs " + std::to_string(capMl));
}

TEST(RegionFigures, CylinderPatchPushedOutMatchesTheAnnularSector) {
  const double r = 40, h = 1.0, L = 100;
  const int nTheta = 360, nY = 100;
  const Mesh m = cylinder(r, L, nTheta, nY);
  // Region: 90° of arc (i = 0..90) over y in [20, 80] (rings 20..80), on grid lines, pushed out radially by h:
  // V = (φ/2)((r+h)² - r²)·(80 - 20) for the circle; the inscribed 360-gon's chords scale it by sin(Δ)/Δ.
  MatX3d e = m.V;
  std::vector<int> region;
  for (int j = 20; j <= 80; ++j)
    for (int i = 0; i <= 90; ++i) {
      const int v = j * nTheta + i;
      region.push_back(v);
      e(v, 0) *= (r + h) / r;
      e(v, 2) *= (r + h) / r;
    }
  const double dA = 2 * kPi / nTheta;
  const double polygon = std::sin(dA) / dA;
  const double expectedMl = (kPi / 2) / 2 * ((r + h) * (r + h) - r * r) * 60.0 * polygon / 1000.0;
  const RegionFigures q = regionFigures(m, e, region);
  EXPECT_NEAR(q.volumeMl, expectedMl, 1e-9 * expectedMl + 1e-12);
  EXPECT_NEAR(q.volumeMl, (kPi / 4) * ((r + h) * (r + h) - r * r) * 60.0 / 1000.0, 0.001 * expectedMl);
  EXPECT_NEAR(q.meanNormalDisplacementMm, h, 1e-3);
}

TEST(RegionFigures, IdentityEditGivesExactlyZero) {
  const Mesh m = icosphere(40, 4);
  const RegionFigures r = regionFigures(m, m.V, allVertices(m));
  EXPECT_EQ(r.volumeMl, 0.0);
  EXPECT_EQ(r.areaChangeCm2, 0.0);
  EXPECT_EQ(r.maxDisplacementMm, 0.0);
  EXPECT_EQ(r.meanDisplacementMm, 0.0);
  EXPECT_EQ(r.meanNormalDisplacementMm, 0.0);
  EXPECT_GT(r.areaBeforeCm2, 0.0);
  const Eigen::VectorXd d = normalDisplacement(m, m.V);
  EXPECT_EQ(d.cwiseAbs().maxCoeff(), 0.0);
}

TEST(RegionFigures, PrismVolumeDoesNotDependOnTheCornerOrderGiven) {
  const Eigen::Vector3d a(0, 0, 0), b(3, 0.2, 0.1), c(0.5, 2, -0.3);
  const Eigen::Vector3d a1 = a + Eigen::Vector3d(0.1, 0.2, 1.1), b1 = b + Eigen::Vector3d(-0.2, 0, 0.7),
                        c1 = c + Eigen::Vector3d(0, 0.3, 1.6);
  const double v = prismVolumeMm3(a, b, c, a1, b1, c1, 4, 9, 2);
  // The same prism with its corners listed in a rotated order (same winding) and other vertex indices.
  EXPECT_NEAR(prismVolumeMm3(b, c, a, b1, c1, a1, 9, 2, 4), v, 1e-12);
  // Uniform translation by t: |(b-a)×(c-a)|/2 · (t·n), exact.
  const Eigen::Vector3d t(0.3, -0.2, 2.0);
  const Eigen::Vector3d n2 = (b - a).cross(c - a);
  EXPECT_NEAR(prismVolumeMm3(a, b, c, a + t, b + t, c + t, 7, 1, 5), n2.dot(t) / 2, 1e-12);
  EXPECT_NEAR(prismVolumeMm3(a, b, c, a + t, b + t, c + t, 1, 5, 7), n2.dot(t) / 2, 1e-12);
}

TEST(RegionFigures, BadInputIsNamed) {
  const Mesh m = grid(5, 1);
  MatX3d shortV = m.V.topRows(3);
  EXPECT_THROW(regionFigures(m, shortV, allVertices(m)), InvalidInputError);
  const std::vector<int> bad = {0, static_cast<int>(m.V.rows())};
  EXPECT_THROW(regionFigures(m, m.V, bad), InvalidInputError);
  MatX3d nan = m.V;
  nan(2, 1) = std::nan("");
  EXPECT_THROW(regionFigures(m, nan, allVertices(m)), InvalidInputError);
  const RegionFigures empty = regionFigures(m, m.V, std::vector<int>{});
  EXPECT_EQ(empty.faceCount, 0);
  EXPECT_EQ(empty.areaBeforeCm2, 0.0);
}

// ---------------------------------------------------------------- surface path

TEST(SurfacePath, OnAPlaneItIsTheStraightLine) {
  const Mesh m = grid(50, 1.7);
  const SurfacePathQuery q(m);
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs = {
      {{-30, -20, 0}, {25, 31, 0}}, {{0.33, 0.1, 0}, {0.9, 0.2, 0}}, {{-40, 0, 0}, {40, 0.0, 0}}, {{5, 5, 0}, {5, 5, 0}}};
  for (const auto& [a, b] : pairs) {
    const SurfacePath p = q.path(a, b);
    EXPECT_NEAR(p.lengthMm, (b - a).norm(), 1e-9);
    EXPECT_NEAR(p.chordMm, (b - a).norm(), 1e-12);
    ASSERT_GE(p.points.size(), 2u);
    EXPECT_NEAR((p.points.front() - a).norm(), 0, 1e-12);
    EXPECT_NEAR((p.points.back() - b).norm(), 0, 1e-12);
  }
  // Points above the plane are snapped to it first.
  EXPECT_NEAR(q.path({-10, 0, 4}, {10, 0, -3}).lengthMm, 20.0, 1e-9);
}

TEST(SurfacePath, OnASphereItIsTheGreatCircleArc) {
  const double r = 50;
  const Mesh m = icosphere(r, 6);
  const SurfacePathQuery q(m);
  double worst = 0;
  for (double deg : {10.0, 30.0, 60.0, 90.0, 120.0, 150.0}) {
    for (double tilt : {0.0, 0.7, 2.1}) {
      const double th = deg * kPi / 180;
      // Two points th apart on a great circle tilted by `tilt` about the x axis, started off a vertex.
      const Eigen::Vector3d u(std::cos(0.3), std::sin(0.3) * std::cos(tilt), std::sin(0.3) * std::sin(tilt));
      Eigen::Vector3d w = Eigen::Vector3d(0.2, -std::sin(tilt), std::cos(tilt));
      w = (w - w.dot(u) * u).normalized();
      const Eigen::Vector3d a = r * u, b = r * (std::cos(th) * u + std::sin(th) * w);
      const double expected = r * th;
      const double got = q.path(a, b).lengthMm;
      worst = std::max(worst, std::abs(got - expected) / expected);
      EXPECT_NEAR(got, expected, 0.002 * expected) << deg << " deg, tilt " << tilt;
    }
  }
  RecordProperty("sphere_worst_relative_error", std::to_string(worst));
  // The tape of 2 mm (the curve smoothed by a Gaussian of σ = 1 mm over its arc): a circle of radius R shrinks by
  // about σ²/(2R²) = 2e-4 of its length, on top of the mesh's chords.
  SurfacePathOptions tape;
  tape.tapeStepMm = 2.0;
  const Eigen::Vector3d a = r * Eigen::Vector3d(0.6, 0.0, 0.8), b = r * Eigen::Vector3d(0.0, 0.8, 0.6);
  const double expected = r * std::acos(a.dot(b) / (r * r));
  const double shrink = 1.0 / (2.0 * r * r);
  EXPECT_NEAR(q.path(a, b, tape).lengthMm, expected * (1.0 - shrink), 1e-4 * expected);
}

// Ridges 3 mm apart and 0.15 mm high (a scan's regular roughness): the tape lies over them, and reads nearly the
// same wherever along them it starts (what is left is the ends' own height on the ridges: 0.027 mm). The 2 mm chords
// of the tape before session 14 sampled the ridges at a phase set by where the path's nodes fell: 40.026-40.081 mm.
TEST(SurfacePath, TheTapeDoesNotDependOnWhereItStartsAlongTheRoughness) {
  Mesh m = grid(30, 0.125);
  for (int i = 0; i < m.V.rows(); ++i) m.V(i, 2) = 0.15 * std::abs(std::sin(kPi * m.V(i, 0) / 3.0));
  const SurfacePathQuery q(m);
  SurfacePathOptions tape;
  tape.tapeStepMm = 2.0;
  double lo = 1e9, hi = -1e9;
  for (double x0 = -20.0; x0 < -19.0; x0 += 0.15) {
    const double len = q.path({x0, 0.3, 0.0}, {x0 + 40.0, 0.3, 0.0}, tape).lengthMm;
    lo = std::min(lo, len);
    hi = std::max(hi, len);
  }
  const double exact = q.path({-20.0, 0.3, 0.0}, {20.0, 0.3, 0.0}).lengthMm;
  EXPECT_GT(exact - 40.0, 0.2);  // the ridges lengthen the exact section by 0.26 mm
  EXPECT_LT(hi - lo, 0.04) << lo << " " << hi;
  EXPECT_NEAR(0.5 * (lo + hi), 40.0, 0.03);
  RecordProperty("ridged_plane_tape_spread", std::to_string(hi - lo));
}

TEST(SurfacePath, TheTapeBridgesScanNoise) {
  // A plane with 0.1 mm of noise on its 1 mm grid: the exact polyline picks up the roughness, the 2 mm tape little.
  Mesh m = grid(40, 1);
  std::uint32_t state = 12345;
  for (int i = 0; i < m.V.rows(); ++i) {
    state = state * 1664525u + 1013904223u;
    m.V(i, 2) = 0.1 * std::sqrt(3.0) * (2.0 * (state >> 8) / double(1u << 24) - 1.0);  // uniform, SD 0.1 mm
  }
  const SurfacePathQuery q(m);
  SurfacePathOptions tape;
  tape.tapeStepMm = 2.0;
  const Eigen::Vector3d a(-30, 0.3, 0), b(30, 0.3, 0);
  const double exact = q.path(a, b).lengthMm, taped = q.path(a, b, tape).lengthMm;
  EXPECT_GT(exact - 60.0, 2 * (taped - 60.0));
  EXPECT_LT(std::abs(taped - 60.0), 0.15);
  RecordProperty("noisy_plane_excess", std::to_string(exact - 60.0) + " vs tape " + std::to_string(taped - 60.0));
}

// A cylindrical bulge (radius 30 mm over x in [-20, 20]) with a crease 1.5 mm deep and 2 mm wide at x = 5 (the
// mouth slit the mouth's tape runs along near the corners): the exact section dips into the crease, the taut string
// bridges it and reads the bulge's arc; where there is no crease the two agree.
TEST(SurfacePath, TheTautStringBridgesACreaseAndFollowsABulge) {
  const double R = 30, base = std::sqrt(R * R - 400.0);
  const auto bulge = [&](double x) { return std::sqrt(R * R - std::min(x * x, 400.0)) - base; };
  Mesh plain = grid(30, 0.25);
  for (int i = 0; i < plain.V.rows(); ++i) plain.V(i, 2) = bulge(plain.V(i, 0));
  Mesh creased = plain;
  for (int i = 0; i < creased.V.rows(); ++i)
    creased.V(i, 2) -= 1.5 * std::max(0.0, 1.0 - std::abs(creased.V(i, 0) - 5.0));
  const Eigen::Vector3d a(-20, 0.3, 0), b(20, 0.3, 0);
  SurfacePathOptions taut;
  taut.planeNormal = Eigen::Vector3d::UnitZ();
  taut.tautOutward = Eigen::Vector3d::UnitZ();
  SurfacePathOptions exact;
  exact.planeNormal = Eigen::Vector3d::UnitZ();
  const double arc = 2.0 * R * std::asin(20.0 / R);
  const SurfacePathQuery qp(plain), qc(creased);
  EXPECT_NEAR(qp.path(a, b, taut).lengthMm, arc, 0.01);
  EXPECT_NEAR(qp.path(a, b, exact).lengthMm, arc, 0.01);
  EXPECT_GT(qc.path(a, b, exact).lengthMm, arc + 1.0);  // down into the crease and out: +1.6 mm
  EXPECT_NEAR(qc.path(a, b, taut).lengthMm, arc, 0.01);
  // Pulled taut from the other side, the string lies on the chord (a bulge is a dip seen from behind).
  taut.tautOutward = -Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(qp.path(a, b, taut).lengthMm, 40.0, 1e-6);
  // No side is outward when the direction is the cutting plane's normal.
  taut.tautOutward = Eigen::Vector3d::UnitY();
  EXPECT_THROW(qp.path(a, b, taut), InvalidInputError);
  taut.tautOutward = {std::nan(""), 0, 1};
  EXPECT_THROW(qp.path(a, b, taut), InvalidInputError);
}

TEST(SurfacePath, OnACylinderItIsTheUnrolledDistanceAlongCirclesAndRulings) {
  const double r = 40;
  const int nTheta = 360;
  const Mesh m = cylinder(r, 100, nTheta, 100);
  const SurfacePathQuery q(m);
  const auto at = [&](double deg, double y) {
    const double a = deg * kPi / 180;
    return Eigen::Vector3d(r * std::sin(a), y, r * std::cos(a));
  };
  // Around (a circle): r·θ for the circle, × sin(Δ/2)/(Δ/2) for the inscribed 360-gon.
  const double dA = 2 * kPi / nTheta;
  const double polygon = std::sin(dA / 2) / (dA / 2);
  EXPECT_NEAR(q.path(at(-40.25, 50.5), at(59.75, 50.5)).lengthMm, r * 100 * kPi / 180 * polygon, 1e-6);
  // Along a ruling (a straight line): the axial distance.
  EXPECT_NEAR(q.path(at(10.5, 12), at(10.5, 88)).lengthMm, 76.0, 1e-6);
  // A helix (not a plane curve): the plane section is an ellipse arc, longer than the unrolled distance.
  const double unrolled = std::hypot(r * kPi / 2, 40.0);
  const double helix = q.path(at(-45, 30), at(45, 70)).lengthMm;
  EXPECT_GT(helix, unrolled);
  EXPECT_LT(helix, 1.02 * unrolled);
  RecordProperty("helix_excess", std::to_string(helix / unrolled - 1));
}

TEST(SurfacePath, DisconnectedPartsAndBadInputAreReported) {
  // Two separate plates: the cut cannot cross the gap.
  Mesh a = grid(10, 1), b = grid(10, 1);
  b.V.col(0).array() += 25;
  Mesh two;
  two.V.resize(a.V.rows() + b.V.rows(), 3);
  two.V << a.V, b.V;
  two.F.resize(a.F.rows() + b.F.rows(), 3);
  two.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  const SurfacePathQuery q(two);
  EXPECT_THROW(q.path({0, 0, 0}, {25, 0, 0}), SolverError);
  // A tape over the 5 mm gap (plate a ends at x = 10, b starts at 15) when bridges that long are allowed.
  SurfacePathOptions bridge;
  bridge.bridgeGapMm = 6;
  const SurfacePath over = q.path({0, 0, 0}, {25, 0, 0}, bridge);
  EXPECT_NEAR(over.lengthMm, 25.0, 1e-9);
  EXPECT_NEAR(over.bridgedMm, 5.0, 1e-9);
  EXPECT_EQ(q.path({-5, 0, 0}, {5, 0, 0}, bridge).bridgedMm, 0.0);
  bridge.bridgeGapMm = 4;
  EXPECT_THROW(q.path({0, 0, 0}, {25, 0, 0}, bridge), SolverError);
  EXPECT_THROW(q.path({0, 0, 0}, {std::nan(""), 0, 0}), InvalidInputError);
  SurfacePathOptions o;
  o.planeNormal = {1, 0, 0};  // parallel to the chord: no plane
  EXPECT_THROW(q.path({-5, 0, 0}, {5, 0, 0}, o), InvalidInputError);
  EXPECT_THROW(SurfacePathQuery(Mesh{}), InvalidInputError);
}

// ---------------------------------------------------------------- angles

TEST(Angles, KnownPlanesAndProfileAngles) {
  // Two planes through the x axis at 20° and 135° from the xy plane: their normals are 115° apart.
  const auto normalAt = [](double deg) {
    const double a = deg * kPi / 180;
    return Eigen::Vector3d(0, -std::sin(a), std::cos(a));
  };
  EXPECT_NEAR(angleBetweenDeg(normalAt(20), normalAt(135)), 115.0, 1e-10);
  EXPECT_NEAR(angleBetweenDeg({1, 0, 0}, {-1, 1e-9, 0}), 180.0, 1e-6);
  EXPECT_NEAR(angleBetweenDeg({1, 0, 0}, {1, 1e-9, 0}), 0.0, 1e-6);
  // A nasofrontal-type profile: glabella up-and-forward at 80° from the down direction... measured at the nasion.
  const Eigen::Vector3d n(0, 0, 0);
  const auto ray = [](double deg, double len, double x) {  // deg from +y toward +z, in the (y, z) plane
    const double a = deg * kPi / 180;
    return Eigen::Vector3d(x, len * std::cos(a), len * std::sin(a));
  };
  const Eigen::Vector3d g = ray(15, 12, 0), prn = ray(145, 50, 0);
  EXPECT_NEAR(angleDeg(g, n, prn), 130.0, 1e-10);
  // Off-midline x components change the 3D angle but not the profile (sagittal) angle.
  const Eigen::Vector3d gx = ray(15, 12, 4.0), prnx = ray(145, 50, -3.0);
  EXPECT_NEAR(sagittalAngleDeg(gx, n, prnx), 130.0, 1e-10);
  EXPECT_GT(std::abs(angleDeg(gx, n, prnx) - 130.0), 0.5);
  // A nasolabial-type angle: columella 100° from the upper lip line.
  EXPECT_NEAR(sagittalAngleDeg(ray(70, 10, 1), n, ray(170, 15, -2)), 100.0, 1e-10);
  EXPECT_THROW(angleDeg(n, n, prn), InvalidInputError);
}

// ---------------------------------------------------------------- heat map

TEST(HeatMap, ColourScaleEndsMiddleAndClamping) {
  using C = std::array<std::uint8_t, 3>;
  EXPECT_EQ(divergingColour(0, 2), (C{0xf7, 0xf7, 0xf7}));
  EXPECT_EQ(divergingColour(-2, 2), (C{0x05, 0x30, 0x61}));
  EXPECT_EQ(divergingColour(2, 2), (C{0x67, 0x00, 0x1f}));
  EXPECT_EQ(divergingColour(-9, 2), divergingColour(-2, 2));
  EXPECT_EQ(divergingColour(9, 2), divergingColour(2, 2));
  EXPECT_EQ(divergingColour(0.8, 2), (C{0xf4, 0xa5, 0x82}));  // a stop: 0.8/2 = 0.4 -> index 7
  // Outward is red-dominant, inward blue-dominant, and the blue channel grows monotonically toward inward.
  for (double d = 0.05; d <= 2; d += 0.05) {
    const C out = divergingColour(d, 2), in = divergingColour(-d, 2);
    EXPECT_GT(out[0], out[2]);
    EXPECT_GT(in[2], in[0]);
  }
  EXPECT_THROW(divergingColour(0, 0), InvalidInputError);
  EXPECT_NEAR(niceRange(Eigen::VectorXd::Constant(3, -0.37)), 0.5, 1e-12);
  EXPECT_NEAR(niceRange(Eigen::Vector3d(0.2, 1.2, -0.3)), 2.0, 1e-12);
  EXPECT_NEAR(niceRange(Eigen::Vector3d(7, 0, 0)), 10.0, 1e-12);
  EXPECT_NEAR(niceRange(Eigen::Vector3d(5, 0, 0)), 5.0, 1e-12);
  EXPECT_NEAR(niceRange(Eigen::VectorXd::Zero(4)), 0.1, 1e-12);
}

TEST(HeatMap, SphereShellDisplacementAndColours) {
  const double r = 30, h = 0.8;
  const Mesh m = icosphere(r, 4);
  const MatX3d e = m.V * ((r + h) / r);
  const Eigen::VectorXd d = normalDisplacement(m, e);
  EXPECT_NEAR(d.minCoeff(), h, 1e-3 * h);  // the area-weighted normals of an icosphere are radial to 1e-3
  EXPECT_LE(d.maxCoeff(), h + 1e-12);
  const MatX3u8 C = heatMapColours(d);  // range niceRange = 1 mm: 0.8 -> between stops 9 and 10
  ASSERT_EQ(C.rows(), m.V.rows());
  const auto c = divergingColour(d[0], 1.0);
  EXPECT_EQ(C(0, 0), c[0]);
  EXPECT_EQ(C(0, 2), c[2]);
  EXPECT_GT(C(0, 0), 150);
  EXPECT_LT(C(0, 2), 60);
  const MatX3u8 inward = heatMapColours(-d, 1.0);
  EXPECT_GT(inward(0, 2), inward(0, 0));
}

TEST(HeatMap, ColourBarImage) {
  ColourBarOptions o;
  const cv::Mat bar = colourBar(2.0, o);
  ASSERT_EQ(bar.type(), CV_8UC3);
  ASSERT_EQ(bar.cols, o.widthPx);
  ASSERT_EQ(bar.rows, o.heightPx);
  // Sample the bar's middle row: blue at the left end, near white in the middle, red at the right end.
  const int margin = std::max(20, o.widthPx / 14);
  const int y = 28 + (o.heightPx - 28) / 6;
  const cv::Vec3b left = bar.at<cv::Vec3b>(y, margin + 3), mid = bar.at<cv::Vec3b>(y, o.widthPx / 2),
                  right = bar.at<cv::Vec3b>(y, o.widthPx - margin - 3);
  EXPECT_GT(left[2], left[0]);    // RGB: blue > red
  EXPECT_GT(right[0], right[2]);  // red > blue
  EXPECT_GT(mid[0], 230);
  EXPECT_GT(mid[1], 230);
  EXPECT_GT(mid[2], 230);
  // Tick labels drawn below the bar: dark pixels there.
  int dark = 0;
  for (int yy = y + (o.heightPx - 28) / 3; yy < bar.rows; ++yy)
    for (int x = 0; x < bar.cols; ++x)
      if (bar.at<cv::Vec3b>(yy, x)[0] < 100) ++dark;
  EXPECT_GT(dark, 50);
  EXPECT_THROW(colourBar(-1.0), InvalidInputError);
  o.ticks = 4;
  EXPECT_THROW(colourBar(1.0, o), InvalidInputError);
}

// ---------------------------------------------------------------- landmarks carried by an edit, spread

TEST(MoveLandmarks, CarriedByTheSurfaceAndExactWhereNothingMoved) {
  const Mesh m = grid(20, 1);
  landmarks::LandmarkSet set;
  set.hasFrame = true;
  set[0].rigMm = {-10.3, 4.2, 0};  // in the moved area
  set[0].source = landmarks::Source::Detected;
  set[0].confidence = 1;
  set[1].rigMm = {12.7, -8.1, 0};  // outside it
  set[1].source = landmarks::Source::Detected;
  set[1].confidence = 0.8;
  // An earlobe from proportions beyond the scan's edge (flag "off-scan"), above the moved area: it stays.
  set[landmarks::pt::kEarlobeRight].rigMm = {-25.0, 4.0, -30.0};
  set[landmarks::pt::kEarlobeRight].source = landmarks::Source::Estimated;
  set[landmarks::pt::kEarlobeRight].confidence = 0.15;
  set[landmarks::pt::kEarlobeRight].flags = {"ear-not-found", "proportions", "off-scan"};
  MatX3d e = m.V;
  for (int i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 0) < 0) e(i, 2) += 2.5;
  const landmarks::LandmarkSet moved = moveLandmarks(set, m, e);
  EXPECT_NEAR((moved[0].rigMm - Eigen::Vector3d(-10.3, 4.2, 2.5)).norm(), 0, 1e-12);
  EXPECT_EQ(moved[landmarks::pt::kEarlobeRight].rigMm, set[landmarks::pt::kEarlobeRight].rigMm);
  EXPECT_EQ(moved[1].rigMm, set[1].rigMm);  // bit for bit
  EXPECT_EQ(moved[1].confidence, 0.8);
  EXPECT_FALSE(moved[2].usable());
  EXPECT_FALSE(moved[2].rigMm.allFinite());
  EXPECT_THROW(moveLandmarks(set, m, e.topRows(4)), InvalidInputError);
}

TEST(MeasurementSpread, MeanAndSampleSdPerRow) {
  std::vector<std::vector<Measurement>> scans(3, anthropometryTable());
  const double v[3] = {30.0, 30.2, 30.4};
  for (int s = 0; s < 3; ++s) {
    scans[s][0].value = v[s];
    scans[s][0].valid = true;
  }
  scans[0][1].value = 5;
  scans[0][1].valid = true;  // valid in one scan only
  const std::vector<Measurement> r = measurementSpread(scans);
  EXPECT_TRUE(r[0].valid);
  EXPECT_NEAR(r[0].value, 30.2, 1e-12);
  EXPECT_NEAR(r[0].uncertainty, 0.2, 1e-12);
  EXPECT_FALSE(r[1].valid);
  EXPECT_FALSE(r[1].reason.empty());
  EXPECT_THROW(measurementSpread({scans[0]}), InvalidInputError);
  scans[2].pop_back();
  EXPECT_THROW(measurementSpread(scans), InvalidInputError);
}

TEST(Anthropometry, TableRowsAreNamedDefinedAndReferenced) {
  const std::vector<Measurement> t = anthropometryTable();
  EXPECT_GE(t.size(), 40u);
  std::map<std::string, int> seen;
  for (const Measurement& m : t) {
    EXPECT_FALSE(m.name.empty());
    EXPECT_TRUE(m.unit == "mm" || m.unit == "deg" || m.unit == "ratio") << m.name;
    EXPECT_FALSE(m.definition.empty()) << m.name;
    EXPECT_FALSE(m.reference.empty()) << m.name;
    EXPECT_FALSE(m.points.empty()) << m.name;
    EXPECT_FALSE(m.valid);
    EXPECT_EQ(++seen[m.name], 1) << m.name << " twice";
  }
  landmarks::LandmarkSet noFrame;
  EXPECT_THROW(measureFace(grid(5, 1), noFrame), InvalidInputError);
}

}  // namespace
}  // namespace facebooth::measure
