// Deformer: cotangent stiffness and mixed-Voronoi mass of the whole mesh; per partition the order-k operator's band
// rows, factored by CHOLMOD (supernodal LL^T) and solved by our own supernodal substitution with 3 right-hand sides.
#include "facebooth/deform/deformer.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cholmod.h>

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

// Per-thread scratch memory of solveBand (so the const solve shares nothing between threads).
struct Scratch {
  std::vector<double> y;    // the permuted 3-column system
  std::vector<double> off;  // one supernode's off-diagonal rows
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

using RowBlock = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>;
using ColBlock = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

}  // namespace

// One partition's factored band system. The factor is CHOLMOD's supernodal L of P A_BB P^T = L L^T, copied out of
// CHOLMOD's structures so that solving needs no cholmod_common (which is not safe to share between threads).
struct Deformer::Factorization {
  Partition partition;
  int n = 0;                    // band size
  std::vector<int> perm;        // perm[k] = band index of the k-th pivot
  // Right-hand side in pivot order: rhs row k = sum over e in [rhsPtr[k], rhsPtr[k+1]) of rhsVal[e] * d_core[rhsCore[e]]
  // (= -A_BC d_C); only rows with entries are listed (rhsRow).
  std::vector<int> rhsRow, rhsPtr, rhsCore;
  std::vector<double> rhsVal;
  // Supernodal factor (CHOLMOD layout): supernode s spans columns super[s]..super[s+1]-1, its row indices are
  // rows[pi[s]..pi[s+1]) (the first ones are its own columns), its values a column-major block at x[px[s]] with
  // leading dimension pi[s+1]-pi[s].
  std::vector<int> super, pi, rows;
  std::vector<std::size_t> px;
  std::vector<double> x;
  std::size_t maxOffRows = 0;

  void solve(double* y) const;
};

void Deformer::Factorization::solve(double* y) const {
  const int nsuper = static_cast<int>(super.size()) - 1;
  std::vector<double>& off = scratch().off;
  if (off.size() < 3 * maxOffRows) off.resize(3 * maxOffRows);
  // Forward: L z = b.
  for (int s = 0; s < nsuper; ++s) {
    const int k1 = super[s], nscol = super[s + 1] - k1;
    const int nsrow = pi[s + 1] - pi[s], noff = nsrow - nscol;
    const ColBlock Ls(x.data() + px[s], nsrow, nscol, Eigen::OuterStride<>(nsrow));
    RowBlock xs(y + 3 * k1, nscol, 3);
    Ls.topRows(nscol).triangularView<Eigen::Lower>().solveInPlace(xs);
    if (noff > 0) {
      RowBlock t(off.data(), noff, 3);
      t.noalias() = Ls.bottomRows(noff) * xs;
      const int* r = rows.data() + pi[s] + nscol;
      for (int i = 0; i < noff; ++i) {
        double* yr = y + 3 * r[i];
        yr[0] -= t(i, 0);
        yr[1] -= t(i, 1);
        yr[2] -= t(i, 2);
      }
    }
  }
  // Backward: L^T x = z.
  for (int s = nsuper - 1; s >= 0; --s) {
    const int k1 = super[s], nscol = super[s + 1] - k1;
    const int nsrow = pi[s + 1] - pi[s], noff = nsrow - nscol;
    const ColBlock Ls(x.data() + px[s], nsrow, nscol, Eigen::OuterStride<>(nsrow));
    RowBlock xs(y + 3 * k1, nscol, 3);
    if (noff > 0) {
      RowBlock g(off.data(), noff, 3);
      const int* r = rows.data() + pi[s] + nscol;
      for (int i = 0; i < noff; ++i) {
        const double* yr = y + 3 * r[i];
        g(i, 0) = yr[0];
        g(i, 1) = yr[1];
        g(i, 2) = yr[2];
      }
      xs.noalias() -= Ls.bottomRows(noff).transpose() * g;
    }
    Ls.topRows(nscol).triangularView<Eigen::Lower>().transpose().solveInPlace(xs);
  }
}

Deformer::Deformer(const Mesh& mesh, DeformParams params) : V_(mesh.V), params_(params) {
  validate(mesh);
  if (mesh.faceCount() == 0) throw InvalidInputError("deform: the mesh has no faces");
  if (params.order < 1 || params.order > 3)
    throw InvalidInputError("deform: DeformParams::order must be 1, 2 or 3 (got " + std::to_string(params.order) +
                            ")");
  if (params.cacheSize < 1)
    throw InvalidInputError("deform: DeformParams::cacheSize must be >= 1 (got " +
                            std::to_string(params.cacheSize) + ")");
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
  invMass_ = mass_.cwiseInverse();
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

    // X = A_k[:, band]: L's band columns, then (L M^-1) applied k-1 times.
    Eigen::SparseMatrix<double> X(nv, nb);
    {
      std::size_t nnz = 0;
      for (int b = 0; b < nb; ++b) nnz += static_cast<std::size_t>(L_.col(partition.band[b]).nonZeros());
      X.reserve(static_cast<Eigen::Index>(nnz));
      for (int b = 0; b < nb; ++b) {
        X.startVec(b);
        for (Eigen::SparseMatrix<double>::InnerIterator it(L_, partition.band[b]); it; ++it)
          X.insertBack(it.row(), b) = it.value();
      }
      X.finalize();
    }
    for (int k = 1; k < params_.order; ++k) {
      Eigen::SparseMatrix<double> Y = invMass_.asDiagonal() * X;
      X = (L_ * Y).pruned(0.0);
    }

    // A_BB (lower triangle, for CHOLMOD) and -A_BC (by symmetry, A(b, c) = X(c, b)).
    std::vector<Eigen::Triplet<double>> abb;
    std::vector<std::vector<std::pair<int, double>>> bc(static_cast<std::size_t>(nb));
    abb.reserve(static_cast<std::size_t>(X.nonZeros()));
    for (int b = 0; b < nb; ++b) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(X, b); it; ++it) {
        const auto r = static_cast<std::size_t>(it.row());
        if (role[r] == Role::Band) {
          if (local[r] >= b) abb.emplace_back(local[r], b, it.value());
        } else if (role[r] == Role::Core) {
          bc[b].emplace_back(local[r], -it.value());
        }
      }
    }
    Eigen::SparseMatrix<double> Abb(nb, nb);
    Abb.setFromTriplets(abb.begin(), abb.end());
    Abb.makeCompressed();

    CholmodCommon cc;
    cc.c.supernodal = CHOLMOD_SUPERNODAL;
    cc.c.final_ll = 1;
    cholmod_sparse A{};
    A.nrow = A.ncol = static_cast<std::size_t>(nb);
    A.nzmax = static_cast<std::size_t>(Abb.nonZeros());
    A.p = Abb.outerIndexPtr();
    A.i = Abb.innerIndexPtr();
    A.x = Abb.valuePtr();
    A.stype = -1;  // lower triangle stored
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    cholmod_factor* L = cholmod_analyze(&A, &cc.c);
    if (L == nullptr) throw SolverError("deform: CHOLMOD analysis of the band system failed (status " +
                                        std::to_string(cc.c.status) + ")");
    cholmod_factorize(&A, L, &cc.c);
    if (cc.c.status == CHOLMOD_NOT_POSDEF || L->minor < L->n) {
      const std::size_t minor = L->minor;
      cholmod_free_factor(&L, &cc.c);
      throw SolverError("deform: the band system is not positive definite (CHOLMOD stopped at pivot " +
                        std::to_string(minor) + " of " + std::to_string(nb) + ")");
    }
    if (cc.c.status < CHOLMOD_OK || !L->is_super || !L->is_ll) {
      const int status = cc.c.status;
      cholmod_free_factor(&L, &cc.c);
      throw SolverError("deform: CHOLMOD supernodal factorization of the band system failed (status " +
                        std::to_string(status) + ")");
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
    const auto* lx = static_cast<const double*>(L->x);
    fac->x.assign(lx, lx + lpx[nsuper]);
    for (std::size_t s = 0; s < nsuper; ++s)
      fac->maxOffRows = std::max<std::size_t>(
          fac->maxOffRows, static_cast<std::size_t>((lpi[s + 1] - lpi[s]) - (sup[s + 1] - sup[s])));
    cholmod_free_factor(&L, &cc.c);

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
  std::vector<double>& y = scratch().y;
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
  for (std::size_t i = 0; i < part.core.size(); ++i) add(part.core[i], coreDisplacement.row(static_cast<Eigen::Index>(i)));
  for (std::size_t i = 0; i < part.band.size(); ++i) add(part.band[i], band.row(static_cast<Eigen::Index>(i)));
  return P;
}

double Deformer::lastFactorMs() const { return lastFactorMs_; }
const DeformParams& Deformer::params() const { return params_; }
const Eigen::SparseMatrix<double>& Deformer::stiffness() const { return L_; }
const Eigen::VectorXd& Deformer::mass() const { return mass_; }

}  // namespace facebooth::deform
