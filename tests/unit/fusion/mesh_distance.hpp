// Exact point-to-triangle distances to a mesh (test/measurement helper): a nanoflann tree of triangle centroids
// gives candidates, each checked exactly (Ericson, Real-Time Collision Detection, 5.1.5).
#pragma once

#include "facebooth/core/mesh.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

namespace facebooth::fusion::testing {

inline Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                         const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Distances from points to a triangle mesh. Exact when the nearest triangle is among the `candidates` triangles
// with the nearest centroids (true for meshes whose triangles are small against the distances measured).
class MeshDistance {
 public:
  explicit MeshDistance(const Mesh& mesh, int candidates = 24) : mesh_(mesh), k_(candidates) {
    cloud_.c.resize(std::size_t(mesh.F.rows()));
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
      cloud_.c[std::size_t(f)] =
          (mesh.V.row(mesh.F(f, 0)) + mesh.V.row(mesh.F(f, 1)) + mesh.V.row(mesh.F(f, 2))).transpose() / 3.0;
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  }
  double operator()(const Eigen::Vector3d& p) const {
    std::vector<std::uint32_t> idx(static_cast<std::size_t>(k_));
    std::vector<double> d2(static_cast<std::size_t>(k_));
    const std::size_t n = tree_->knnSearch(p.data(), std::size_t(k_), idx.data(), d2.data());
    double best = 1e300;
    for (std::size_t i = 0; i < n; ++i) {
      const auto f = Eigen::Index(idx[i]);
      const Eigen::Vector3d q =
          closestOnTriangle(p, mesh_.V.row(mesh_.F(f, 0)).transpose(), mesh_.V.row(mesh_.F(f, 1)).transpose(),
                            mesh_.V.row(mesh_.F(f, 2)).transpose());
      best = std::min(best, (q - p).norm());
    }
    return best;
  }

 private:
  struct Centroids {
    std::vector<Eigen::Vector3d> c;
    std::size_t kdtree_get_point_count() const { return c.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return c[i][Eigen::Index(d)]; }
    template <class B>
    bool kdtree_get_bbox(B&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Centroids>, Centroids, 3>;
  const Mesh& mesh_;
  int k_;
  Centroids cloud_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace facebooth::fusion::testing
