// Deformer: cotangent stiffness and mixed-Voronoi mass of the whole mesh; per partition the order-k operator's band
// rows, factored by CHOLMOD (supernodal LL^T) and solved by our own supernodal substitution with 3 right-hand sides.
#include "facebooth/deform/deformer.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <cholmod.h>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <string>

namespace facebooth::deform {

namespace {

// Largest cotangent a corner may contribute: cot(1°). Needle corners would otherwise give unbounded weights.
const double kCotMax = 1.0 / std::tan(1.0 * std::numbers::pi / 180.0);
// A face whose doubled area is below this fraction of its squared longest edge counts as zero-area.
constexpr double kZeroAreaRel = 1e-12;
// Vertex masses are floored at this fraction of the mean vertex mass.
constexpr double kMassFloorRel = 1e-3;

// Open-edge loops at least this fraction of the longest one are the mesh's borders (DeformParams::openEdgeWeight);
// shorter ones are holes. On the shared scans the borders are 850-3139 mm long, the holes at most 0.2 of the longest
// (nostrils 40-60 mm, the ICT head's eye sockets 250 mm of 1286, fran360's nose shadow 464 of 3139).
constexpr double kBorderLoopFraction = 0.5;

enum class Role : unsigned char { Fixed, Core, Band };

void checkSortedUnique(const std::vector<int>& idx, Eigen::Index n, const char* what) {
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0 || idx[i] >= n)
      throw InvalidInputError("deform: partition " + std::string(what) + "[" + std::to_string(i) +
                              "] = " + std::to_string(idx[i]) + " is out of range (mesh has " + std::to_string(n) +
                              " vertices)");
    if (i > 0 && idx[i] <= idx[i - 1])
      throw InvalidInputError("deform: partition " + std::string(what) + " is not sorted and unique (index " +
                              std::to_string(i) + ": " + std::to_string(idx[i - 1]) + " then " +
                              std::to_string(idx[i]) + ")");
  }
}

// RAII for one cholmod_common.
struct CholmodCommon {
  cholmod_common c;
  CholmodCommon() { cholmod_start(&c); }
  ~CholmodCommon() { cholmod_finish(&c); }
  CholmodCommon(const CholmodCommon&) = delete;
  CholmodCommon& operator=(const CholmodCommon&) = delete;
};

// Per-thread scratch memory of solveBand (the permuted 3-column system), so the const solve shares nothing between
// threads and allocates only when a larger band than before is solved on this thread.
std::vector<double>& scratch() {
  thread_local std::vector<double> y;
  return y;
}

}  // namespace

// One partition's factored band system. The factor is CHOLMOD's supernodal L of P A_BB P^T = L L^T, copied out of
// CHOLMOD's structures so that solving needs no cholmod_common (which is not safe to share between threads).
struct Deformer::Factorization {
  Partition partition;
  int n = 0;              // band size
  std::vector<int> perm;  // perm[k] = band index of the k-th pivot
  // Right-hand side in pivot order: rhs row k = sum over e in [rhsPtr[k], rhsPtr[k+1]) of rhsVal[e] *
  // d_core[rhsCore[e]]
  // (= -A_BC d_C); only rows with entries are listed (rhsRow).
  std::vector<int> rhsRow, rhsPtr, rhsCore;
  std::vector<double> rhsVal;
  // Supernodal factor (CHOLMOD layout): supernode s spans columns super[s]..super[s+1]-1, its row indices are
  // rows[pi[s]..pi[s+1]) (the first ones are its own columns), its values a column-major block at x[px[s]] with
  // leading dimension pi[s+1]-pi[s].
  std::vector<int> super, pi, rows;
  std::vector<std::size_t> px;
  std::vector<double> x;

  void solve(double* y) const;
};

void Deformer::Factorization::solve(double* y) const {
  // Column by column inside each supernode: the supernode's row list (its own columns first) is shared by all of its
  // columns, so the loops run over the factor's values once each way with one index load per value; x, y and z of a
  // row are adjacent in memory. (Faster here than dense kernels on the supernodes' small blocks: ~11 columns each.)
  const int nsuper = static_cast<int>(super.size()) - 1;
  for (int s = 0; s < nsuper; ++s) {
    const int k1 = super[s], nscol = super[s + 1] - k1;
    const int nsrow = pi[s + 1] - pi[s];
    const int* r = rows.data() + pi[s];
    for (int c = 0; c < nscol; ++c) {
      const double* Lc = x.data() + px[s] + static_cast<std::size_t>(c) * static_cast<std::size_t>(nsrow);
      double* yk = y + 3 * (k1 + c);
      const double inv = 1.0 / Lc[c];
      const double x0 = yk[0] * inv, x1 = yk[1] * inv, x2 = yk[2] * inv;
      yk[0] = x0;
      yk[1] = x1;
      yk[2] = x2;
      for (int i = c + 1; i < nsrow; ++i) {
        double* yr = y + 3 * r[i];
        const double l = Lc[i];
        yr[0] -= l * x0;
        yr[1] -= l * x1;
        yr[2] -= l * x2;
      }
    }
  }
  for (int s = nsuper - 1; s >= 0; --s) {
    const int k1 = super[s], nscol = super[s + 1] - k1;
    const int nsrow = pi[s + 1] - pi[s];
    const int* r = rows.data() + pi[s];
    for (int c = nscol - 1; c >= 0; --c) {
      const double* Lc = x.data() + px[s] + static_cast<std::size_t>(c) * static_cast<std::size_t>(nsrow);
      double* yk = y + 3 * (k1 + c);
      double s0 = yk[0], s1 = yk[1], s2 = yk[2];
      for (int i = c + 1; i < nsrow; ++i) {
        const double* yr = y + 3 * r[i];
        const double l = Lc[i];
        s0 -= l * yr[0];
        s1 -= l * yr[1];
        s2 -= l * yr[2];
      }
      const double inv = 1.0 / Lc[c];
      yk[0] = s0 * inv;
      yk[1] = s1 * inv;
      yk[2] = s2 * inv;
    }
  }
}

namespace {

// Supernodal left-looking Cholesky P A P^T = L L^T on CHOLMOD's symbolic structure (fac.super, pi, px, rows, perm;
// the numeric part is ours: Debian's default BLAS, which CHOLMOD's numeric factorization calls, is the unoptimised
// reference one, while Eigen's dense kernels are blocked and vectorised). A is the band matrix's lower triangle in
// CSC (original band order). \throw SolverError when a pivot is not positive.
void numericFactor(Deformer::Factorization& fac, int n, const std::vector<int>& Ap, const std::vector<int>& Ai,
                   const std::vector<double>& Ax) {
  const int nsuper = static_cast<int>(fac.super.size()) - 1;
  // P A P^T lower triangle by (permuted) column.
  std::vector<int> iperm(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) iperm[fac.perm[k]] = k;
  std::vector<int> Pp(static_cast<std::size_t>(n) + 1, 0);
  for (int j = 0; j < n; ++j)
    for (int e = Ap[j]; e < Ap[j + 1]; ++e) ++Pp[std::min(iperm[j], iperm[Ai[e]]) + 1];
  for (int k = 0; k < n; ++k) Pp[k + 1] += Pp[k];
  std::vector<int> Pi(Ai.size()), fill(Pp.begin(), Pp.end() - 1);
  std::vector<double> Px(Ai.size());
  for (int j = 0; j < n; ++j)
    for (int e = Ap[j]; e < Ap[j + 1]; ++e) {
      const int a = iperm[j], b = iperm[Ai[e]];
      const int pos = fill[std::min(a, b)]++;
      Pi[pos] = std::max(a, b);
      Px[pos] = Ax[e];
    }

  std::vector<int> superOf(static_cast<std::size_t>(n));
  for (int s = 0; s < nsuper; ++s)
    for (int k = fac.super[s]; k < fac.super[s + 1]; ++k) superOf[k] = s;
  fac.x.assign(fac.px[nsuper], 0.0);
  std::vector<int> head(static_cast<std::size_t>(nsuper), -1), next(static_cast<std::size_t>(nsuper), -1),
      lpos(static_cast<std::size_t>(nsuper), 0), map(static_cast<std::size_t>(n), -1);
  Eigen::MatrixXd C;
  using Block = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  for (int s = 0; s < nsuper; ++s) {
    const int k1 = fac.super[s], k2 = fac.super[s + 1], nscol = k2 - k1;
    const int psi = fac.pi[s], nsrow = fac.pi[s + 1] - psi;
    Block Ls(fac.x.data() + fac.px[s], nsrow, nscol, Eigen::OuterStride<>(nsrow));
    for (int i = 0; i < nsrow; ++i) map[fac.rows[psi + i]] = i;
    for (int k = k1; k < k2; ++k)
      for (int e = Pp[k]; e < Pp[k + 1]; ++e) Ls(map[Pi[e]], k - k1) += Px[e];
    // Updates from every descendant supernode d with rows in [k1, k2).
    for (int d = head[s]; d != -1;) {
      const int dnext = next[d];
      const int pdi = fac.pi[d], pdend = fac.pi[d + 1], ndrow = pdend - pdi, ndcol = fac.super[d + 1] - fac.super[d];
      const int pdi1 = pdi + lpos[d];
      int pdi2 = pdi1;
      while (pdi2 < pdend && fac.rows[pdi2] < k2) ++pdi2;
      const int ndrow1 = pdi2 - pdi1, ndrow2 = pdend - pdi1;
      const Block Ld(fac.x.data() + fac.px[d], ndrow, ndcol, Eigen::OuterStride<>(ndrow));
      C.noalias() = Ld.middleRows(pdi1 - pdi, ndrow2) * Ld.middleRows(pdi1 - pdi, ndrow1).transpose();
      for (int j = 0; j < ndrow1; ++j) {
        const int col = fac.rows[pdi1 + j] - k1;
        for (int i = j; i < ndrow2; ++i) Ls(map[fac.rows[pdi1 + i]], col) -= C(i, j);
      }
      lpos[d] = pdi2 - pdi;
      if (pdi2 < pdend) {
        const int t = superOf[fac.rows[pdi2]];
        next[d] = head[t];
        head[t] = d;
      }
      d = dnext;
    }
    Eigen::Ref<Eigen::MatrixXd, 0, Eigen::OuterStride<>> L11(Ls.topRows(nscol));
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd, 0, Eigen::OuterStride<>>> llt(L11);
    if (llt.info() != Eigen::Success)
      throw SolverError("deform: the band system is not positive definite (at pivot block " + std::to_string(k1) +
                        ".." + std::to_string(k2 - 1) + " of " + std::to_string(n) + ")");
    const int noff = nsrow - nscol;
    if (noff > 0) {
      L11.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(Ls.bottomRows(noff));
      lpos[s] = nscol;
      const int t = superOf[fac.rows[psi + nscol]];
      next[s] = head[t];
      head[t] = s;
    }
  }
}

}  // namespace

Deformer::Deformer(const Mesh& mesh, DeformParams params) : V_(mesh.V), params_(params) {
  validate(mesh);
  if (mesh.faceCount() == 0) throw InvalidInputError("deform: the mesh has no faces");
  if (params.order < 1 || params.order > 3)
    throw InvalidInputError("deform: DeformParams::order must be 1, 2 or 3 (got " + std::to_string(params.order) + ")");
  if (!(params.openEdgeWeight > 0) || !std::isfinite(params.openEdgeWeight))
    throw InvalidInputError("deform: DeformParams::openEdgeWeight must be a positive number (got " +
                            std::to_string(params.openEdgeWeight) + ")");
  if (!(params.foundationMm >= 0) || !std::isfinite(params.foundationMm))
    throw InvalidInputError("deform: DeformParams::foundationMm must be a number >= 0 (got " +
                            std::to_string(params.foundationMm) + ")");
  if (params.cacheSize < 1)
    throw InvalidInputError("deform: DeformParams::cacheSize must be >= 1 (got " + std::to_string(params.cacheSize) +
                            ")");
  const Eigen::Index nv = mesh.vertexCount();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(mesh.faceCount()) * 12);
  mass_ = Eigen::VectorXd::Zero(nv);
  for (Eigen::Index f = 0; f < mesh.faceCount(); ++f) {
    const int v[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    const Eigen::Vector3d p[3] = {mesh.V.row(v[0]).transpose(), mesh.V.row(v[1]).transpose(),
                                  mesh.V.row(v[2]).transpose()};
    // Edge i is opposite corner i.
    const Eigen::Vector3d e[3] = {p[2] - p[1], p[0] - p[2], p[1] - p[0]};
    const double l2[3] = {e[0].squaredNorm(), e[1].squaredNorm(), e[2].squaredNorm()};
    const double area2 = e[1].cross(e[2]).norm();  // twice the area
    const double lmax2 = std::max({l2[0], l2[1], l2[2]});
    if (!(area2 > kZeroAreaRel * lmax2)) continue;  // zero-area face: no stiffness, no mass
    double cot[3];
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& a = e[(i + 1) % 3];  // the two edges meeting at corner i, pointing away from it
      const Eigen::Vector3d& b = e[(i + 2) % 3];
      cot[i] = -a.dot(b) / area2;
    }
    for (int i = 0; i < 3; ++i) {
      const double w = 0.5 * std::clamp(cot[i], 0.0, kCotMax);
      if (w == 0) continue;
      const int a = v[(i + 1) % 3], b = v[(i + 2) % 3];
      trip.emplace_back(a, b, -w);
      trip.emplace_back(b, a, -w);
      trip.emplace_back(a, a, w);
      trip.emplace_back(b, b, w);
    }
    // Mixed Voronoi area (Meyer et al. 2003) with the unclamped cotangents.
    const double area = 0.5 * area2;
    const int obtuse = cot[0] < 0 ? 0 : cot[1] < 0 ? 1 : cot[2] < 0 ? 2 : -1;
    for (int i = 0; i < 3; ++i) {
      double m;
      if (obtuse < 0)
        m = (l2[(i + 1) % 3] * cot[(i + 1) % 3] + l2[(i + 2) % 3] * cot[(i + 2) % 3]) / 8.0;
      else
        m = obtuse == i ? area / 2 : area / 4;
      mass_[v[i]] += m;
    }
  }
  L_.resize(nv, nv);
  L_.setFromTriplets(trip.begin(), trip.end());
  L_.makeCompressed();
  const double floor = kMassFloorRel * mass_.mean();
  if (!(floor > 0)) throw InvalidInputError("deform: every face of the mesh has zero area");
  mass_ = mass_.cwiseMax(floor);
  // The energy's row weights: M^-1, times DeformParams::openEdgeWeight at the mesh's border.
  energyWeight_ = mass_.cwiseInverse();
  if (params.openEdgeWeight != 1.0) {
    const std::vector<double> loop = openEdgeLoopLengths(mesh);
    const double longest = *std::max_element(loop.begin(), loop.end());
    for (Eigen::Index v = 0; v < nv; ++v) {
      const double l = loop[static_cast<std::size_t>(v)];
      if (l > 0 && l >= kBorderLoopFraction * longest) energyWeight_[v] *= params.openEdgeWeight;
    }
  }
}

Deformer::~Deformer() = default;
Deformer::Deformer(Deformer&&) noexcept = default;
Deformer& Deformer::operator=(Deformer&&) noexcept = default;

void Deformer::setPartition(const Partition& partition) {
  for (auto it = cache_.begin(); it != cache_.end(); ++it) {
    if ((*it)->partition == partition) {
      cache_.splice(cache_.begin(), cache_, it);
      lastFactorMs_ = 0;
      return;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index nv = V_.rows();
  checkSortedUnique(partition.core, nv, "core");
  checkSortedUnique(partition.band, nv, "band");
  std::vector<Role> role(static_cast<std::size_t>(nv), Role::Fixed);
  std::vector<int> local(static_cast<std::size_t>(nv), -1);
  for (std::size_t i = 0; i < partition.core.size(); ++i) {
    role[partition.core[i]] = Role::Core;
    local[partition.core[i]] = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < partition.band.size(); ++i) {
    const int v = partition.band[i];
    if (role[v] == Role::Core)
      throw InvalidInputError("deform: vertex " + std::to_string(v) + " is in both the core and the band");
    role[v] = Role::Band;
    local[v] = static_cast<int>(i);
  }

  auto fac = std::make_shared<Factorization>();
  fac->partition = partition;
  const int nb = static_cast<int>(partition.band.size());
  fac->n = nb;
  fac->super = {0};
  fac->pi = {0};
  if (nb > 0) {
    // Every band component must reach a core or fixed vertex through a non-zero stiffness weight, else the band
    // system is singular (the component floats: any constant displacement costs nothing).
    std::vector<int> comp(static_cast<std::size_t>(nb), -1), stack;
    for (int seed = 0; seed < nb; ++seed) {
      if (comp[seed] >= 0) continue;
      comp[seed] = seed;
      stack.assign(1, seed);
      bool anchored = false;
      int size = 0;
      while (!stack.empty()) {
        const int b = stack.back();
        stack.pop_back();
        ++size;
        for (Eigen::SparseMatrix<double>::InnerIterator it(L_, partition.band[b]); it; ++it) {
          if (it.row() == it.col() || it.value() == 0) continue;
          const auto r = static_cast<std::size_t>(it.row());
          if (role[r] != Role::Band) {
            anchored = true;
          } else if (comp[local[r]] < 0) {
            comp[local[r]] = seed;
            stack.push_back(local[r]);
          }
        }
      }
      if (!anchored)
        throw SolverError("deform: singular band system: the band component of vertex " +
                          std::to_string(partition.band[seed]) + " (" + std::to_string(size) +
                          " vertices) touches no core or fixed vertex");
    }

    // Column b of A_k restricted to band and core rows: L's column of band[b], then (L M^-1) applied k-1 times, each
    // a sparse column times L with a dense accumulator (only the band's k-ring is touched). Rows in the band give
    // A_BB (lower triangle, for CHOLMOD), rows in the core -A_BC (by symmetry A(b, c) = A(c, b)).
    std::vector<double> acc(static_cast<std::size_t>(nv), 0.0);
    std::vector<int> stamp(static_cast<std::size_t>(nv), -1);
    std::vector<int> touched;
    std::vector<std::pair<int, double>> cur, lower;
    std::vector<int> Ap(static_cast<std::size_t>(nb) + 1, 0), Ai;
    std::vector<double> Ax;
    std::vector<std::vector<std::pair<int, double>>> bc(static_cast<std::size_t>(nb));
    int pass = 0;
    // The foundation's spring constant: its energy m |d|^2 / l^(2k) matches the order-k energy of a wave of length
    // about l (README "Method").
    const double foundation = params_.foundationMm > 0 ? std::pow(params_.foundationMm, -2.0 * params_.order) : 0.0;
    for (int b = 0; b < nb; ++b) {
      cur.clear();
      for (Eigen::SparseMatrix<double>::InnerIterator it(L_, partition.band[b]); it; ++it)
        cur.emplace_back(static_cast<int>(it.row()), it.value());
      for (int k = 1; k < params_.order; ++k, ++pass) {
        touched.clear();
        for (const auto& [l, val] : cur) {
          const double w = val * energyWeight_[l];
          for (Eigen::SparseMatrix<double>::InnerIterator it(L_, l); it; ++it) {
            const auto i = static_cast<std::size_t>(it.row());
            if (stamp[i] != pass) {
              stamp[i] = pass;
              acc[i] = 0;
              touched.push_back(static_cast<int>(i));
            }
            acc[i] += it.value() * w;
          }
        }
        cur.clear();
        for (const int i : touched) cur.emplace_back(i, acc[static_cast<std::size_t>(i)]);
      }
      lower.clear();
      for (const auto& [i, val] : cur) {
        const auto r = static_cast<std::size_t>(i);
        if (role[r] == Role::Band) {
          if (local[r] > b) lower.emplace_back(local[r], val);
          if (local[r] == b) lower.emplace_back(b, val + foundation * mass_[i]);
        } else if (role[r] == Role::Core) {
          bc[b].emplace_back(local[r], -val);
        }
      }
      std::sort(lower.begin(), lower.end());
      for (const auto& [i, val] : lower) {
        Ai.push_back(i);
        Ax.push_back(val);
      }
      Ap[static_cast<std::size_t>(b) + 1] = static_cast<int>(Ai.size());
    }

    CholmodCommon cc;
    cc.c.supernodal = CHOLMOD_SUPERNODAL;
    cc.c.final_ll = 1;
    // AMD only (METIS's nested dissection saves ~17 % of the flops here but costs more than that to compute).
    cc.c.nmethods = 1;
    cc.c.method[0].ordering = CHOLMOD_AMD;
    cc.c.postorder = 1;
    cholmod_sparse A{};
    A.nrow = A.ncol = static_cast<std::size_t>(nb);
    A.nzmax = Ai.size();
    A.p = Ap.data();
    A.i = Ai.data();
    A.x = Ax.data();
    A.stype = -1;  // lower triangle stored
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    cholmod_factor* L = cholmod_analyze(&A, &cc.c);
    if (L == nullptr)
      throw SolverError("deform: CHOLMOD analysis of the band system failed (status " + std::to_string(cc.c.status) +
                        ")");
    if (!L->is_super) {
      cholmod_free_factor(&L, &cc.c);
      throw SolverError("deform: CHOLMOD's analysis of the band system is not supernodal");
    }
    const auto* perm = static_cast<const int*>(L->Perm);
    fac->perm.assign(perm, perm + nb);
    const std::size_t nsuper = L->nsuper;
    const auto* sup = static_cast<const int*>(L->super);
    const auto* lpi = static_cast<const int*>(L->pi);
    const auto* lpx = static_cast<const int*>(L->px);
    const auto* ls = static_cast<const int*>(L->s);
    fac->super.assign(sup, sup + nsuper + 1);
    fac->pi.assign(lpi, lpi + nsuper + 1);
    fac->px.assign(lpx, lpx + nsuper + 1);
    fac->rows.assign(ls, ls + lpi[nsuper]);
    cholmod_free_factor(&L, &cc.c);
    // The band system is positive definite (every band component is anchored, above), but a sliver's tiny mass
    // weighs its energy row thousands of times a typical one, raised to the operator's order: on fran360's seed-9
    // scan two dangling ears on the scan's edge (mass 0.0015 mm² against a mean of 0.42) made the triharmonic band's
    // diagonal range from 28 to 4.8e12, and round-off turned a pivot non-positive. Then each diagonal entry is raised
    // by a relative 1e-12 (then 1e-10, 1e-8, 1e-6) and the factorization retried: a spring of that fraction of each
    // vertex's own stiffness, far below anything the field shows. A system that fails even so is reported.
    try {
      numericFactor(*fac, nb, Ap, Ai, Ax);
    } catch (const SolverError& plain) {
      bool factored = false;
      for (const double shift : {1e-12, 1e-10, 1e-8, 1e-6}) {
        std::vector<double> shifted = Ax;
        for (int b = 0; b < nb; ++b)
          if (Ap[b] < Ap[b + 1] && Ai[Ap[b]] == b) shifted[Ap[b]] *= 1.0 + shift;  // the diagonal comes first
        try {
          numericFactor(*fac, nb, Ap, Ai, shifted);
        } catch (const SolverError&) {
          continue;
        }
        logger("deform")->info("band system factored with a relative diagonal shift of {:g} ({} band vertices)", shift,
                               nb);
        factored = true;
        break;
      }
      if (!factored) throw plain;
    }

    fac->rhsPtr.push_back(0);
    for (int k = 0; k < nb; ++k) {
      const auto& row = bc[fac->perm[k]];
      if (row.empty()) continue;
      fac->rhsRow.push_back(k);
      for (const auto& [c, v] : row) {
        fac->rhsCore.push_back(c);
        fac->rhsVal.push_back(v);
      }
      fac->rhsPtr.push_back(static_cast<int>(fac->rhsCore.size()));
    }
  }

  cache_.push_front(std::move(fac));
  while (cache_.size() > static_cast<std::size_t>(params_.cacheSize)) cache_.pop_back();
  lastFactorMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

const Partition& Deformer::partition() const { return cache_.empty() ? empty_ : cache_.front()->partition; }

MatX3d Deformer::solveBand(const MatX3d& coreDisplacement) const {
  const Partition& part = partition();
  if (coreDisplacement.rows() != static_cast<Eigen::Index>(part.core.size()))
    throw InvalidInputError("deform: core displacement has " + std::to_string(coreDisplacement.rows()) +
                            " rows, the partition's core has " + std::to_string(part.core.size()) + " vertices");
  if (!coreDisplacement.allFinite()) throw InvalidInputError("deform: core displacement has a non-finite value");
  MatX3d out(static_cast<Eigen::Index>(part.band.size()), 3);
  if (cache_.empty() || part.band.empty()) return out;
  const Factorization& fac = *cache_.front();
  std::vector<double>& y = scratch();
  y.assign(3 * static_cast<std::size_t>(fac.n), 0.0);
  const double* d = coreDisplacement.data();
  for (std::size_t r = 0; r < fac.rhsRow.size(); ++r) {
    double s0 = 0, s1 = 0, s2 = 0;
    for (int e = fac.rhsPtr[r]; e < fac.rhsPtr[r + 1]; ++e) {
      const double* dc = d + 3 * fac.rhsCore[e];
      const double w = fac.rhsVal[e];
      s0 += w * dc[0];
      s1 += w * dc[1];
      s2 += w * dc[2];
    }
    double* yr = y.data() + 3 * fac.rhsRow[r];
    yr[0] = s0;
    yr[1] = s1;
    yr[2] = s2;
  }
  fac.solve(y.data());
  for (int k = 0; k < fac.n; ++k) {
    const double* yk = y.data() + 3 * k;
    // + 0.0 turns a -0.0 into +0.0, so a zero input gives +0.0 bit for bit.
    out(fac.perm[k], 0) = yk[0] + 0.0;
    out(fac.perm[k], 1) = yk[1] + 0.0;
    out(fac.perm[k], 2) = yk[2] + 0.0;
  }
  return out;
}

MatX3d Deformer::apply(const MatX3d& coreDisplacement) const {
  const MatX3d band = solveBand(coreDisplacement);
  const Partition& part = partition();
  MatX3d P = V_;
  auto add = [&P](int v, const auto& row) {
    for (int k = 0; k < 3; ++k)
      if (row(k) != 0) P(v, k) += row(k);
  };
  for (std::size_t i = 0; i < part.core.size(); ++i)
    add(part.core[i], coreDisplacement.row(static_cast<Eigen::Index>(i)));
  for (std::size_t i = 0; i < part.band.size(); ++i) add(part.band[i], band.row(static_cast<Eigen::Index>(i)));
  return P;
}

double Deformer::lastFactorMs() const { return lastFactorMs_; }
const DeformParams& Deformer::params() const { return params_; }
const Eigen::SparseMatrix<double>& Deformer::stiffness() const { return L_; }
const Eigen::VectorXd& Deformer::mass() const { return mass_; }

}  // namespace facebooth::deform
