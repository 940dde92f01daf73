// The deformer on procedural meshes (flat grid, icosphere), against closed-form annulus solutions, and the quality
// checks on hand-made cases.
#include "facebooth/core/error.hpp"
#include "facebooth/deform/deformer.hpp"
#include "facebooth/deform/quality.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <numbers>
#include <random>
#include <thread>

namespace {
using namespace facebooth;
using deform::Deformer;
using deform::DeformParams;
using deform::Partition;

// nx×ny vertices, spacing h, centred at the origin, in the z = 0 plane (normals +z).
Mesh grid(int nx, int ny, double h) {
  Mesh m;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) m.V.row(j * nx + i) << (i - (nx - 1) / 2.0) * h, (j - (ny - 1) / 2.0) * h, 0.0;
  m.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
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
Mesh grid(int n, double h) { return grid(n, n, h); }

// Core = radius < a, band = a <= radius < b (in the xy plane).
Partition discPartition(const Mesh& m, double a, double b) {
  Partition p;
  for (int v = 0; v < m.V.rows(); ++v) {
    const double r = m.V.row(v).head<2>().norm();
    if (r < a)
      p.core.push_back(v);
    else if (r < b)
      p.band.push_back(v);
  }
  return p;
}

MatX3d constantDisplacement(std::size_t rows, const Eigen::RowVector3d& d) {
  MatX3d out(static_cast<Eigen::Index>(rows), 3);
  out.rowwise() = d;
  return out;
}

std::vector<int> seam(const Mesh& m, const Partition& p) {
  std::vector<int> roi = p.core;
  roi.insert(roi.end(), p.band.begin(), p.band.end());
  std::sort(roi.begin(), roi.end());
  std::vector<int> s;
  for (const auto& part : {deform::innerBorder(m, p.core), deform::outerBorder(m, p.core), deform::innerBorder(m, roi),
                           deform::outerBorder(m, roi)})
    s.insert(s.end(), part.begin(), part.end());
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

// Radial biharmonic u = A + B r² + C ln r + D r² ln r with u(a) = 1, u'(a) = 0, u(b) = 0, u'(b) = 0.
double biharmonicAnnulus(double r, double a, double b) {
  auto row = [](double x) { return Eigen::RowVector4d(1, x * x, std::log(x), x * x * std::log(x)); };
  auto drow = [](double x) { return Eigen::RowVector4d(0, 2 * x, 1 / x, 2 * x * std::log(x) + x); };
  Eigen::Matrix4d A;
  A << row(a), drow(a), row(b), drow(b);
  const Eigen::Vector4d c = A.partialPivLu().solve(Eigen::Vector4d(1, 0, 0, 0));
  return row(r).dot(c);
}

class GridDeform : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new Mesh(grid(81, 0.5));  // 40 × 40 mm, 6561 vertices
    part_ = new Partition(discPartition(*mesh_, 6.0, 16.0));
  }
  static void TearDownTestSuite() {
    delete mesh_;
    delete part_;
  }
  static Mesh* mesh_;
  static Partition* part_;
};
Mesh* GridDeform::mesh_ = nullptr;
Partition* GridDeform::part_ = nullptr;

TEST_F(GridDeform, LiftedDiscMatchesTheAnnulusSolutionsAndKeepsFixedRowsBitIdentical) {
  const Mesh& m = *mesh_;
  const Partition& p = *part_;
  for (const int order : {1, 2}) {
    Deformer def(m, DeformParams{.order = order});
    def.setPartition(p);
    EXPECT_GT(def.lastFactorMs(), 0.0);
    const MatX3d dc = constantDisplacement(p.core.size(), {0, 0, 1});
    const MatX3d band = def.solveBand(dc);
    ASSERT_EQ(band.rows(), static_cast<Eigen::Index>(p.band.size()));
    double worst = 0, sq = 0;
    for (std::size_t i = 0; i < p.band.size(); ++i) {
      const double r = m.V.row(p.band[i]).head<2>().norm();
      const double expected = order == 1 ? std::log(16.0 / r) / std::log(16.0 / 6.0) : biharmonicAnnulus(r, 6, 16);
      const double err = band(static_cast<Eigen::Index>(i), 2) - expected;
      worst = std::max(worst, std::abs(err));
      sq += err * err;
      // In-plane components have a zero right-hand side: exactly zero.
      EXPECT_EQ(band(static_cast<Eigen::Index>(i), 0), 0.0);
      EXPECT_EQ(band(static_cast<Eigen::Index>(i), 1), 0.0);
      if (order == 1) {  // maximum principle (non-negative weights)
        EXPECT_GE(band(static_cast<Eigen::Index>(i), 2), 0.0);
        EXPECT_LE(band(static_cast<Eigen::Index>(i), 2), 1.0);
      }
    }
    // The discrete borders are staircases (0.5 mm spacing): a band vertex next to the core sits up to h/2 from the
    // circle r = 6 where the harmonic slope is 1 / (6 ln(16/6)) = 0.17 / mm.
    const double rms = std::sqrt(sq / static_cast<double>(p.band.size()));
    std::printf("order %d: annulus error max %.4f rms %.4f\n", order, worst, rms);
    EXPECT_LT(worst, 0.1) << "order " << order;
    EXPECT_LT(rms, 0.03) << "order " << order;

    const MatX3d P = def.apply(dc);
    std::vector<char> role(m.V.rows(), 0);
    for (int v : p.core) role[v] = 1;
    for (int v : p.band) role[v] = 2;
    int fixed = 0;
    for (int v = 0; v < m.V.rows(); ++v) {
      if (role[v] == 0) {
        ++fixed;
        ASSERT_EQ(std::memcmp(P.row(v).data(), m.V.row(v).data(), 3 * sizeof(double)), 0) << "vertex " << v;
      }
      if (role[v] == 1) {
        EXPECT_EQ(P(v, 2), 1.0);
      }
    }
    EXPECT_GT(fixed, 3000);
    EXPECT_TRUE(deform::foldedFaces(m, P).empty());
  }
}

TEST_F(GridDeform, ZeroInputIsTheIdentityBitForBit) {
  Deformer def(*mesh_);
  def.setPartition(*part_);
  const MatX3d zero = MatX3d::Zero(static_cast<Eigen::Index>(part_->core.size()), 3);
  const MatX3d band = def.solveBand(zero);
  for (Eigen::Index i = 0; i < band.size(); ++i) {
    ASSERT_EQ(band.data()[i], 0.0);
    ASSERT_FALSE(std::signbit(band.data()[i]));
  }
  // Including a -0.0 coordinate in the original.
  Mesh m = *mesh_;
  m.V(part_->band[0], 2) = -0.0;
  m.V(part_->core[0], 2) = -0.0;
  Deformer def2(m);
  def2.setPartition(*part_);
  const MatX3d P = def2.apply(zero);
  ASSERT_EQ(std::memcmp(P.data(), m.V.data(), sizeof(double) * m.V.size()), 0);
}

TEST_F(GridDeform, SolveIsLinear) {
  Deformer def(*mesh_);
  def.setPartition(*part_);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto n = static_cast<Eigen::Index>(part_->core.size());
  MatX3d a(n, 3), b(n, 3);
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    a.data()[i] = u(rng);
    b.data()[i] = u(rng);
  }
  const MatX3d sa = def.solveBand(a), sb = def.solveBand(b), sab = def.solveBand(a + b);
  EXPECT_GT(sa.cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((sab - sa - sb).cwiseAbs().maxCoeff(), 1e-12);
  const MatX3d s3 = def.solveBand(2.5 * a);
  EXPECT_LT((s3 - 2.5 * sa).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(GridDeform, BiharmonicSeamsAreSmootherThanHarmonic) {
  double seamDeg[4] = {};
  for (const int order : {1, 2, 3}) {
    Deformer def(*mesh_, DeformParams{.order = order});
    def.setPartition(*part_);
    const MatX3d P = def.apply(constantDisplacement(part_->core.size(), {0, 0, 2}));
    seamDeg[order] = deform::maxDihedralChangeDeg(*mesh_, P, seam(*mesh_, *part_));
  }
  std::printf("seam dihedral change: harmonic %.2f°, biharmonic %.2f°, triharmonic %.2f°\n", seamDeg[1], seamDeg[2],
              seamDeg[3]);
  // Harmonic has a kink at both borders (slope ~ 2 mm / (r ln(b/a)) = 0.34 at the core: ~19°); biharmonic is C1.
  EXPECT_GT(seamDeg[1], 10.0);
  EXPECT_LT(seamDeg[2], 0.35 * seamDeg[1]) << "harmonic " << seamDeg[1] << "° biharmonic " << seamDeg[2] << "°";
  EXPECT_LT(seamDeg[3], seamDeg[1]);
}

TEST_F(GridDeform, FactorizationCacheIsAnLru) {
  Deformer def(*mesh_, DeformParams{.order = 2, .cacheSize = 4});
  std::vector<Partition> parts;
  for (int k = 0; k < 5; ++k) parts.push_back(discPartition(*mesh_, 3.0 + k, 9.0 + k));
  def.setPartition(parts[0]);
  EXPECT_GT(def.lastFactorMs(), 0.0);
  def.setPartition(parts[0]);
  EXPECT_EQ(def.lastFactorMs(), 0.0);
  for (int k = 1; k < 4; ++k) {
    def.setPartition(parts[k]);
    EXPECT_GT(def.lastFactorMs(), 0.0);
  }
  def.setPartition(parts[0]);  // still cached, now the most recent
  EXPECT_EQ(def.lastFactorMs(), 0.0);
  EXPECT_EQ(def.partition(), parts[0]);
  def.setPartition(parts[4]);  // evicts parts[1], the least recently used
  EXPECT_GT(def.lastFactorMs(), 0.0);
  def.setPartition(parts[2]);
  EXPECT_EQ(def.lastFactorMs(), 0.0);
  def.setPartition(parts[1]);
  EXPECT_GT(def.lastFactorMs(), 0.0);
  // A cached factorization gives the same answer as a fresh one.
  Deformer fresh(*mesh_);
  fresh.setPartition(parts[1]);
  const MatX3d dc = constantDisplacement(parts[1].core.size(), {0.3, -0.2, 1});
  EXPECT_EQ(def.solveBand(dc), fresh.solveBand(dc));
}

TEST_F(GridDeform, BadPartitionsAreRejectedAndTheOldOneStays) {
  Deformer def(*mesh_);
  def.setPartition(*part_);
  const int n = static_cast<int>(mesh_->V.rows());
  Partition unsorted = *part_;
  std::swap(unsorted.band[0], unsorted.band[1]);
  Partition duplicate = *part_;
  duplicate.core[1] = duplicate.core[0];
  Partition outOfRange = *part_;
  outOfRange.band.push_back(n);
  Partition negative = *part_;
  negative.core.insert(negative.core.begin(), -1);
  Partition overlap = *part_;
  overlap.band.push_back(part_->core.back());
  std::sort(overlap.band.begin(), overlap.band.end());
  for (const Partition* bad : {&unsorted, &duplicate, &outOfRange, &negative, &overlap})
    EXPECT_THROW(def.setPartition(*bad), InvalidInputError);
  EXPECT_EQ(def.partition(), *part_);
  EXPECT_THROW(def.solveBand(MatX3d::Zero(3, 3)), InvalidInputError);
  MatX3d nan = MatX3d::Zero(static_cast<Eigen::Index>(part_->core.size()), 3);
  nan(0, 0) = std::nan("");
  EXPECT_THROW(def.solveBand(nan), InvalidInputError);
  EXPECT_THROW(Deformer(*mesh_, DeformParams{.order = 4}), InvalidInputError);
}

TEST(Deform, FloatingBandComponentIsSingular) {
  // Two grids side by side, disconnected; the second one entirely band.
  const Mesh a = grid(6, 1.0);
  Mesh m;
  m.V.resize(2 * a.V.rows(), 3);
  m.V << a.V, (a.V.rowwise() + Eigen::RowVector3d(20, 0, 0));
  m.F.resize(2 * a.F.rows(), 3);
  m.F << a.F, (a.F.array() + static_cast<int>(a.V.rows())).matrix();
  Partition p;
  p.core = {14};
  for (int v = 0; v < static_cast<int>(a.V.rows()); ++v)
    if (v != 14 && m.V.row(v).head<2>().norm() < 2.5) p.band.push_back(v);
  for (int v = static_cast<int>(a.V.rows()); v < static_cast<int>(m.V.rows()); ++v) p.band.push_back(v);
  Deformer def(m);
  try {
    def.setPartition(p);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("touches no core or fixed vertex"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("36 vertices"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(def.partition().band.empty());
  p.band.resize(p.band.size() - a.V.rows());  // the first component alone is fine
  def.setPartition(p);
  EXPECT_EQ(def.partition(), p);
}

TEST(Deform, DegenerateTrianglesStayFinite) {
  Mesh m = grid(21, 1.0);
  // Collapse a vertex onto its neighbour (zero-area faces) and squash another into a needle fan.
  m.V.row(10 * 21 + 12) = m.V.row(10 * 21 + 13);
  m.V(8 * 21 + 9, 1) = m.V(7 * 21 + 9, 1) + 1e-9;
  Partition p = discPartition(m, 2.5, 8.0);
  Deformer def(m);
  EXPECT_TRUE(def.mass().allFinite());
  EXPECT_GT(def.mass().minCoeff(), 0.0);
  const Eigen::VectorXd rowSums = def.stiffness() * Eigen::VectorXd::Ones(m.V.rows());
  EXPECT_LT(rowSums.cwiseAbs().maxCoeff(), 1e-9);
  def.setPartition(p);
  const MatX3d band = def.solveBand(constantDisplacement(p.core.size(), {0, 0, 1}));
  EXPECT_TRUE(band.allFinite());
  EXPECT_LT(band.col(2).maxCoeff(), 1.2);
}

// Icosphere of radius r (subdivided `levels` times).
Mesh icosphere(int levels, double r) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> V = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> F = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& v : V) v.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      return mid[key] = static_cast<int>(V.size()) - 1;
    };
    std::vector<Eigen::Vector3i> G;
    for (const auto& f : F) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      G.insert(G.end(), {{f[0], a, c}, {f[1], b, a}, {f[2], c, b}, {a, b, c}});
    }
    F = G;
  }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = r * V[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = F[i].transpose();
  return m;
}

// A band that reaches the mesh's border: a core disc near the top edge of a 20 x 20 mm grid, fixed beyond 9 mm of
// it. With the border rows weighted (the default openEdgeWeight) the border vertices' one-sided Laplacian (L d)_b,
// the displacement's discrete flux through the border, is several times smaller than with the plain L M^-1 L, and
// the field changes little elsewhere. A hole's rim (a short loop) keeps the plain rows.
TEST(Deform, TheBorderRowsPullTheFluxThroughTheBorderToZero) {
  const int n = 41;
  const Mesh m = grid(n, 0.5);  // x, y in [-10, 10]; the top edge is y = 10
  const Eigen::Vector2d centre(0.0, 6.0);
  Partition p;
  for (int v = 0; v < m.V.rows(); ++v) {
    const double r = (m.V.row(v).head<2>().transpose() - centre).norm();
    if (r < 3.0) p.core.push_back(v);
    else if (r < 9.0) p.band.push_back(v);
  }
  const MatX3d d = constantDisplacement(p.core.size(), Eigen::RowVector3d(0, 0, 1));
  // Mean |(L z)_b| over the band's vertices on the top edge.
  const auto topFlux = [&](const Deformer& def, const MatX3d& V) {
    const Eigen::VectorXd z = V.col(2) - m.V.col(2);
    const Eigen::VectorXd lz = def.stiffness() * z;
    double sum = 0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const int top = (n - 1) * n + i;
      if (!std::binary_search(p.band.begin(), p.band.end(), top)) continue;
      sum += std::abs(lz[top]);
      ++count;
    }
    EXPECT_GT(count, 10);
    return sum / count;
  };
  DeformParams plain;
  plain.openEdgeWeight = 1.0;
  Deformer a(m, plain), b(m);
  EXPECT_EQ(b.params().openEdgeWeight, 10.0);
  a.setPartition(p);
  b.setPartition(p);
  const MatX3d Va = a.apply(d), Vb = b.apply(d);
  const double fa = topFlux(a, Va), fb = topFlux(b, Vb);
  EXPECT_GT(fa, 1e-3);
  EXPECT_LT(fb, 0.25 * fa);
  EXPECT_LT((Va - Vb).cwiseAbs().maxCoeff(), 0.1);
  // The same grid with a 2 x 2 mm hole in the band (a loop of 8 mm beside the border's 80): its rim is no border.
  Mesh holed = m;
  std::vector<int> keep;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d c = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3.0;
    if (!(std::abs(c.x() - 5.0) < 1.0 && std::abs(c.y() - 4.0) < 1.0)) keep.push_back(f);
  }
  holed.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t k = 0; k < keep.size(); ++k) holed.F.row(static_cast<Eigen::Index>(k)) = m.F.row(keep[k]);
  const std::vector<double> loops = openEdgeLoopLengths(holed);
  const int rim = 28 * n + 28;  // (4, 4): on the hole's rim
  EXPECT_NEAR(*std::max_element(loops.begin(), loops.end()), 80.0, 1e-9);
  EXPECT_NEAR(loops[static_cast<std::size_t>(rim)], 8.0, 1e-9);
  EXPECT_EQ(loops[static_cast<std::size_t>(20 * n + 20)], 0.0) << "an inner vertex";
  std::vector<char> used(static_cast<std::size_t>(m.V.rows()), 0);
  for (Eigen::Index f = 0; f < holed.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(holed.F(f, k))] = 1;
  Partition ph = p;
  std::erase_if(ph.band, [&](int v) { return !used[static_cast<std::size_t>(v)]; });  // the hole's inner vertex
  Deformer c(holed, plain), e(holed);
  c.setPartition(ph);
  e.setPartition(ph);
  const MatX3d Vc = c.apply(d), Ve = e.apply(d);
  const Eigen::VectorXd lc = c.stiffness() * (Vc.col(2) - m.V.col(2)), le = e.stiffness() * (Ve.col(2) - m.V.col(2));
  EXPECT_GT(std::abs(le[rim]), 0.5 * std::abs(lc[rim])) << "the rim keeps the plain rows";
  EXPECT_LT(topFlux(e, Ve), 0.25 * topFlux(c, Vc)) << "the border is weighted with the hole too";
  DeformParams bad;
  bad.openEdgeWeight = 0;
  EXPECT_THROW(Deformer(m, bad), InvalidInputError);
}

// A band with a stretch hanging off along the mesh's border: a 60 x 4 mm strip, its core the first 2 mm, held only
// by a 2 mm window of its lower edge at x = 10..12 mm, the 48 mm beyond free on every side. The plain triharmonic
// solution carries the core's push on past the window, half of it still 40 mm further on; the foundation (10 mm)
// lets it die away, and beside the core, where the window holds the band, changes the solution by less than 1 %.
TEST(Deform, TheFoundationStopsAFreeStretchOfTheBandCarryingThePushOn) {
  const Mesh m = grid(121, 9, 0.5);                            // centred: x in [-30, 30], y in [-2, 2]
  const auto along = [&](int v) { return m.V(v, 0) + 30.0; };  // from the strip's end
  Partition p;
  for (int v = 0; v < m.V.rows(); ++v) {
    const double x = along(v), y = m.V(v, 1) + 2.0;
    if (x < 2.0 - 1e-9)
      p.core.push_back(v);
    else if (!(y < 1e-9 && x > 10.0 - 1e-9 && x < 12.0 + 1e-9))
      p.band.push_back(v);
  }
  const MatX3d d = constantDisplacement(p.core.size(), Eigen::RowVector3d(0, 0, 1));
  const auto reach = [&](double foundationMm) {
    DeformParams params;
    params.order = 3;
    params.foundationMm = foundationMm;
    Deformer def(m, params);
    def.setPartition(p);
    const MatX3d V = def.apply(d);
    double free = 0, near = 0;  // the largest |dz| beyond x = 20 mm, and at x = 4 mm
    for (int v = 0; v < m.V.rows(); ++v) {
      const double dz = std::abs(V(v, 2) - m.V(v, 2));
      if (along(v) > 20.0) free = std::max(free, dz);
      if (std::abs(along(v) - 4.0) < 1e-9) near = std::max(near, dz);
    }
    return std::pair{free, near};
  };
  const auto [plainFree, plainNear] = reach(0.0);
  const auto [heldFree, heldNear] = reach(10.0);
  EXPECT_GT(plainFree, 0.4) << "the plain solution carries the push on past the window (0.49 of it)";
  EXPECT_LT(heldFree, 0.1) << "the foundation lets it die away (0.08)";
  EXPECT_NEAR(heldNear, plainNear, 0.01 * plainNear) << "beside the core, held by the window, next to nothing changes";
  DeformParams bad;
  bad.foundationMm = -1;
  EXPECT_THROW(Deformer(m, bad), InvalidInputError);
}

TEST(Deform, SpherePatchPushedOutDecaysSmoothlyAndSymmetrically) {
  const double R = 50, delta = 2;
  const Mesh m = icosphere(5, R);  // 10242 vertices, ~1.2 mm edges
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 0.4, 1).normalized();
  const double a = 12 * std::numbers::pi / 180, b = 36 * std::numbers::pi / 180;  // polar angles of the borders
  Partition p;
  std::vector<double> theta(m.V.rows());
  for (int v = 0; v < m.V.rows(); ++v) {
    theta[v] = std::acos(std::clamp(m.V.row(v).normalized().dot(axis.transpose()), -1.0, 1.0));
    if (theta[v] < a)
      p.core.push_back(v);
    else if (theta[v] < b)
      p.band.push_back(v);
  }
  MatX3d dc(static_cast<Eigen::Index>(p.core.size()), 3);
  for (std::size_t i = 0; i < p.core.size(); ++i)
    dc.row(static_cast<Eigen::Index>(i)) = delta * m.V.row(p.core[i]).normalized();
  Deformer def(m);
  def.setPartition(p);
  const MatX3d band = def.solveBand(dc);
  // Bin the radial displacement by polar angle: it falls from ~delta to ~0 monotonically, the same all around
  // (axial symmetry), with a small tangential part and no folds.
  constexpr int kBins = 8;
  std::vector<double> sum(kBins, 0), sum2(kBins, 0);
  std::vector<int> count(kBins, 0);
  double maxTangential = 0;
  for (std::size_t i = 0; i < p.band.size(); ++i) {
    const Eigen::Vector3d n = m.V.row(p.band[i]).normalized();
    const Eigen::Vector3d d = band.row(static_cast<Eigen::Index>(i)).transpose();
    const double radial = d.dot(n);
    maxTangential = std::max(maxTangential, (d - radial * n).norm());
    const int bin = std::min(kBins - 1, static_cast<int>((theta[p.band[i]] - a) / (b - a) * kBins));
    sum[bin] += radial;
    sum2[bin] += radial * radial;
    ++count[bin];
  }
  for (int k = 0; k < kBins; ++k) {
    ASSERT_GT(count[k], 10);
    const double mean = sum[k] / count[k];
    const double sd = std::sqrt(std::max(0.0, sum2[k] / count[k] - mean * mean));
    EXPECT_LT(sd, 0.1 * delta) << "bin " << k;
    if (k > 0) {
      EXPECT_LT(mean, sum[k - 1] / count[k - 1]) << "bin " << k;
    }
  }
  EXPECT_GT(sum[0] / count[0], 0.8 * delta);
  EXPECT_LT(sum[kBins - 1] / count[kBins - 1], 0.05 * delta);
  // Compared with the flat biharmonic annulus of the same geodesic radii, within the curvature's effect.
  for (int k = 0; k < kBins; ++k) {
    const double r = R * (a + (k + 0.5) / kBins * (b - a));
    EXPECT_NEAR(sum[k] / count[k], delta * biharmonicAnnulus(r, R * a, R * b), 0.12 * delta) << "bin " << k;
  }
  EXPECT_LT(maxTangential, 0.25 * delta);
  EXPECT_TRUE(deform::foldedFaces(m, def.apply(dc)).empty());
}

TEST_F(GridDeform, ConcurrentSolvesAgreeWithSerial) {
  Deformer def(*mesh_);
  def.setPartition(*part_);
  const MatX3d d1 = constantDisplacement(part_->core.size(), {0, 0, 1});
  const MatX3d d2 = constantDisplacement(part_->core.size(), {1, 0.5, -1});
  const MatX3d s1 = def.solveBand(d1), s2 = def.solveBand(d2);
  MatX3d t1, t2;
  std::thread th1([&] {
    for (int i = 0; i < 20; ++i) t1 = def.solveBand(d1);
  });
  std::thread th2([&] {
    for (int i = 0; i < 20; ++i) t2 = def.solveBand(d2);
  });
  th1.join();
  th2.join();
  EXPECT_EQ(t1, s1);
  EXPECT_EQ(t2, s2);
}

// Two triangles sharing edge (0, 1) in the z = 0 plane.
Mesh hinge() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 1, 0, 3;
  return m;
}

TEST(DeformQuality, FoldedFacesOnHandMadeCases) {
  const Mesh m = hinge();
  EXPECT_TRUE(deform::foldedFaces(m, m.V).empty());
  MatX3d flipped = m.V;
  flipped(2, 1) = -0.5;  // vertex 2 through the shared edge: face 0 flips
  EXPECT_EQ(deform::foldedFaces(m, flipped), std::vector<int>{0});
  MatX3d squashed = m.V;
  squashed(3, 1) = -0.02;  // face 1 keeps its orientation but 2 % of its area
  EXPECT_EQ(deform::foldedFaces(m, squashed), std::vector<int>{1});
  EXPECT_TRUE(deform::foldedFaces(m, squashed, 0.01).empty());
  EXPECT_THROW(deform::foldedFaces(m, MatX3d::Zero(3, 3)), InvalidInputError);
}

TEST(DeformQuality, DihedralChangeOnAHinge) {
  const Mesh m = hinge();
  MatX3d bent = m.V;
  const double ang = 30 * std::numbers::pi / 180;
  bent.row(3) << 0.5, -std::cos(ang), std::sin(ang);  // rotate the second wing 30° about the shared edge
  EXPECT_NEAR(deform::maxDihedralChangeDeg(m, bent, {0}), 30.0, 1e-9);
  EXPECT_NEAR(deform::maxDihedralChangeDeg(m, bent, {1, 3}), 30.0, 1e-9);
  EXPECT_EQ(deform::maxDihedralChangeDeg(m, bent, {2}), 0.0);  // no interior edge touches vertex 2
  bent.row(3) << 0.5, -std::cos(ang), -std::sin(ang);          // the other way: same magnitude
  EXPECT_NEAR(deform::maxDihedralChangeDeg(m, bent, {0}), 30.0, 1e-9);
  // A translation of everything changes nothing.
  const MatX3d moved = m.V.rowwise() + Eigen::RowVector3d(3, -2, 7);
  EXPECT_LT(deform::maxDihedralChangeDeg(m, moved, {0, 1, 2, 3}), 1e-9);
  EXPECT_THROW(deform::maxDihedralChangeDeg(m, bent, {4}), InvalidInputError);
}

TEST(DeformQuality, BorderRingsOfASquare) {
  const Mesh m = grid(7, 1.0);
  std::vector<int> set;  // the centre 3×3 block
  for (int j = 2; j <= 4; ++j)
    for (int i = 2; i <= 4; ++i) set.push_back(j * 7 + i);
  const std::vector<int> inner = deform::innerBorder(m, set);
  std::vector<int> expectedInner = set;
  expectedInner.erase(std::find(expectedInner.begin(), expectedInner.end(), 3 * 7 + 3));
  EXPECT_EQ(inner, expectedInner);
  const std::vector<int> outer = deform::outerBorder(m, set);
  EXPECT_EQ(outer.size(), 16u);  // the 5×5 ring around it (diagonal edges reach every ring vertex)
  for (int v : outer) {
    const int i = v % 7, j = v / 7;
    EXPECT_TRUE((i == 1 || i == 5 || j == 1 || j == 5) && i >= 1 && i <= 5 && j >= 1 && j <= 5) << v;
  }
  EXPECT_THROW(deform::innerBorder(m, {49}), InvalidInputError);
}

}  // namespace
