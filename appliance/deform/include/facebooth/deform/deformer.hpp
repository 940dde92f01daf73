// Deformer: Laplacian (harmonic / biharmonic / triharmonic) mesh deformation restricted to a transition band,
// factored once per region partition (CHOLMOD's AMD ordering and supernodal analysis, our supernodal numeric
// Cholesky on Eigen's dense kernels) and re-solved per slider tick. Paper §3, item 5 of its
// method: the core of a region is moved by the part's operator, the band follows smoothly, the rest stays fixed.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/SparseCore>

#include <cstddef>
#include <list>
#include <memory>
#include <vector>

namespace facebooth::deform {

struct DeformParams {
  // 1 = harmonic (L d = 0 on the band: C0 at the borders), 2 = biharmonic (L M^-1 L d = 0: C1 at both borders),
  // 3 = triharmonic (L M^-1 L M^-1 L d = 0). Any other value → InvalidInputError.
  int order = 2;
  // Weight of the energy's rows at the vertices of the mesh's borders (its open-edge loops at least half as long as
  // the longest: a scan's edge, not the rims of its holes) relative to the others (order >= 2). Such a row is the
  // vertex's one-sided Laplacian, the flux of the displacement through the edge, so weighting it pulls the
  // displacement's normal derivative at the border towards zero: the field leaves the border flat (a Neumann
  // condition) rather than bending where the scan stops. 1 is the plain L M^-1 L; > 0 (README "Method").
  double openEdgeWeight = 10.0;
  // Length l (mesh units, mm) of an elastic foundation under the band: the energy gains sum_i m_i |d_i|^2 / l^(2k),
  // as if every vertex were tied to its rest position by a spring (skin held by what lies under it). Where the band
  // is held by fixed vertices within a few l, it changes next to nothing; where a stretch of the band hangs off the
  // core along the mesh's border with its fixed vertices far off, the plain order-k solution is free to extrapolate
  // the core's slope along it (a cantilever: a 1.5 mm push swung a strip of fran360's neck by 28 mm), and the
  // foundation lets it decay over about l instead (README "Method"). 0 = none (the plain order-k energy); >= 0.
  double foundationMm = 0.0;
  // Factorizations kept for setPartition (least recently used dropped first); >= 1.
  int cacheSize = 4;
};

// Vertex roles: core = displacement prescribed; band = solved; every other vertex fixed (displacement exactly 0).
struct Partition {
  std::vector<int> core;  // sorted, unique (rows of Mesh::V)
  std::vector<int> band;  // sorted, unique, disjoint from core

  friend bool operator==(const Partition&, const Partition&) = default;
};

// Precompute / solve deformer over one mesh (units: those of the mesh, mm in this project; displacements in the same
// unit and frame as Mesh::V).
//
// The band displacements d_B minimise the order-k Laplacian energy with the core displacements d_C prescribed and
// d = 0 on every other vertex: A_BB d_B = -A_BC d_C, with A_1 = L, A_2 = L M^-1 L, A_3 = L M^-1 L M^-1 L, L the
// (positive semi-definite) cotangent stiffness matrix and M the mixed-Voronoi lumped mass matrix of the WHOLE mesh,
// restricted to band rows/columns, plus the foundation's M / l^(2k) on the band's diagonal when
// DeformParams::foundationMm = l > 0 (README "Method"). The same 3-column system is solved for x, y and z.
//
// Thread-compatibility: setPartition mutates, everything else is const and safe to call from several threads at
// once (solveBand's scratch memory is per thread).
class Deformer {
 public:
  // Precomputes the cotangent stiffness and the mass of the whole mesh. Robustness to bad triangles: each corner's
  // cotangent is clamped to [0, cot 1°] (obtuse corners contribute 0, so every element matrix is a non-negative
  // weighted graph Laplacian and L stays positive semi-definite; needles cannot blow weights up), faces of zero area
  // (relative to their squared longest edge) are skipped, non-manifold edges simply sum their faces' weights, and each
  // vertex mass is floored at 1e-3 of the mean vertex mass (isolated vertices, zero-area fans).
  // \throw InvalidInputError when facebooth::validate(mesh) fails, the mesh has no faces, or params are out of range.
  explicit Deformer(const Mesh& mesh, DeformParams params = {});
  ~Deformer();
  Deformer(Deformer&&) noexcept;
  Deformer& operator=(Deformer&&) noexcept;
  Deformer(const Deformer&) = delete;
  Deformer& operator=(const Deformer&) = delete;

  // Factors the band system for this partition. The same partition again does no work (an LRU of the last
  // DeformParams::cacheSize factorizations, so toggling between regions is cheap).
  // \throw InvalidInputError for indices out of range, not sorted / not unique, or core and band overlapping.
  // \throw SolverError when the band system is singular: a connected band component that touches no core or fixed
  //        vertex (named by one of its vertices and its size), or CHOLMOD finds the matrix not positive definite.
  // On any throw the previous partition stays in effect.
  void setPartition(const Partition& partition);
  // The partition in effect (empty core and band before the first setPartition).
  const Partition& partition() const;

  // Band displacements, one row per partition().band entry, for core displacements with one row per
  // partition().core entry. Linear in the input; zero input gives exactly +0.0 everywhere (bit for bit).
  // Cost: one sparse product for the right-hand side (only band rows within k rings of the core) and one supernodal
  // forward/back substitution with the 3 right-hand sides interleaved; no allocation but the result. \throw
  // InvalidInputError when coreDisplacement has the wrong row count or a non-finite value.
  MatX3d solveBand(const MatX3d& coreDisplacement) const;
  // Positions V + d for the whole mesh: core rows V + coreDisplacement, band rows V + solveBand(coreDisplacement),
  // every other row COPIED from the original (bit-identical). A zero displacement leaves its row bit-identical too.
  // \throw InvalidInputError as solveBand.
  MatX3d apply(const MatX3d& coreDisplacement) const;

  // Wall time (ms) of the last real factorization by setPartition (0 when it came from the cache).
  double lastFactorMs() const;
  const DeformParams& params() const;
  // The whole mesh's cotangent stiffness L (symmetric, positive semi-definite, rows sum to 0) and lumped mass
  // (area units) as precomputed by the constructor.
  const Eigen::SparseMatrix<double>& stiffness() const;
  const Eigen::VectorXd& mass() const;

  struct Factorization;  // one partition's factored band system (src/deformer.cpp)

 private:
  MatX3d V_;
  DeformParams params_;
  Eigen::SparseMatrix<double> L_;  // column-major, symmetric
  Eigen::VectorXd mass_;
  Eigen::VectorXd energyWeight_;  // M^-1 (the energy's row weights), times openEdgeWeight at the border's vertices
  std::list<std::shared_ptr<const Factorization>> cache_;  // front = current
  Partition empty_;
  double lastFactorMs_ = 0;
};

}  // namespace facebooth::deform
