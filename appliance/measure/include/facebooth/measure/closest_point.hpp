// Exact closest points, signed distances and ray casts on a triangle mesh, through an axis-aligned bounding-box tree.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <vector>

namespace facebooth::measure {

// AABB tree over a mesh's triangles. Built once (O(F log F): median splits of the triangle centroids along the
// longest axis, up to 4 triangles per leaf; ~70 ms CPU for 160k triangles), then queried any number of times from any number of threads (the
// queries are const and allocate nothing shared). The tree keeps its own copy of the triangles: the mesh may go
// away after construction. Units and frame: those of the mesh (mm, rig frame in this project).
class ClosestPointQuery {
 public:
  // \throw InvalidInputError when the mesh has no triangles, or facebooth::validate fails (index out of range,
  // non-finite coordinates).
  explicit ClosestPointQuery(const Mesh& mesh);

  struct Hit {
    double distance;               // |p - point| (mm); +inf when nothing lies within maxDistance
    int face;                      // row of mesh.F of the closest triangle; -1 when nothing lies within maxDistance
    Eigen::Vector3d point;         // the closest point on the surface (mm)
    Eigen::Vector3d barycentric;   // of `point` in triangle `face` (weights of F(face,0..2), sum 1)
  };

  // The exact closest point on the surface to p (point-to-triangle after Ericson, "Real-Time Collision
  // Detection" §5.1.5, on every triangle whose box is nearer than the best so far). Only points strictly within
  // maxDistance (mm) are searched: a small maxDistance makes a "is the surface within d?" test cheap.
  // Ties (p equidistant to several triangles) return one of them. Typical cost: O(log F).
  Hit closest(const Eigen::Vector3d& p, double maxDistance = std::numeric_limits<double>::infinity()) const;
  // The same answer, faster for coherent queries: hintFace (a row of mesh.F, e.g. the previous query's face) is
  // tried first, so the search starts with a tight bound. Any hintFace gives the exact result; -1 = no hint.
  Hit closest(const Eigen::Vector3d& p, double maxDistance, int hintFace) const;

  struct RayHit {
    double t;                      // ray parameter of the hit (mm along the unit direction); +inf when none
    int face;                      // row of mesh.F of the first triangle hit; -1 when none
    Eigen::Vector3d point;         // origin + t·direction (mm)
    Eigen::Vector3d barycentric;   // of `point` in triangle `face`
  };

  // The first triangle hit by the ray origin + t·direction with tMin < t < tMax (Möller–Trumbore, both triangle
  // sides count). direction need not be unit length; t is then in units of |direction|.
  RayHit firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double tMin = 0,
                  double tMax = std::numeric_limits<double>::infinity()) const;

  // Closest points of many points (rows of `points`), in parallel (cv::parallel_for_).
  std::vector<Hit> closestPoints(const MatX3d& points, double maxDistance = std::numeric_limits<double>::infinity()) const;

  // Unit normal of triangle `face` from its winding (counter-clockwise = outside, see Mesh); zero when degenerate.
  Eigen::Vector3d faceNormal(int face) const;
  double faceArea(int face) const;                 // mm²
  Eigen::Vector3d faceVertex(int face, int corner) const;  // corner 0..2 of triangle `face` (mm)
  int faceCount() const { return static_cast<int>(faceIndex_.size()); }

 private:
  struct Node {
    double lo[3], hi[3];
    int first;  // leaf: first slot in tri_; inner: index of the right child (the left child is this + 1)
    int count;  // leaf: number of triangles (> 0); inner: 0
  };
  struct Tri {
    Eigen::Vector3d a, b, c;
  };
  struct BuildItem;  // a triangle's centroid and face index, sorted in place by the build
  // Appends the subtree of items[begin, end) to `nodes` (child indices relative to the start of `nodes`; leaf
  // slots are item positions) and returns the index of its root.
  static int build(std::vector<Node>& nodes, BuildItem* items, int begin, int end, const std::vector<Tri>& tri,
                   int depth);

  std::vector<Node> nodes_;
  std::vector<Tri> tri_;         // in leaf order
  std::vector<int> faceIndex_;   // tri_[i] is mesh face faceIndex_[i]
  std::vector<int> slotOfFace_;  // inverse of faceIndex_
};

}  // namespace facebooth::measure

namespace facebooth::measure {

// Signed distance to an oriented surface (the heat-map building block of issue 6: "how far in front of / behind the
// original is this point"). Sign: + on the side the triangle normals point to (outside: counter-clockwise winding,
// see Mesh), - behind. Exact at every closest feature (face, edge or vertex) through the angle-weighted
// pseudo-normals of Bærentsen & Aanæs (2005), so a point near an edge or a vertex gets the right sign too.
class SignedDistanceQuery {
 public:
  // \throw InvalidInputError as ClosestPointQuery.
  explicit SignedDistanceQuery(const Mesh& mesh);

  // Signed distance (mm) of p to the surface; *hit (if not null) receives the closest point.
  double signedDistance(const Eigen::Vector3d& p, ClosestPointQuery::Hit* hit = nullptr) const;
  // Many points (rows), in parallel.
  std::vector<double> signedDistances(const MatX3d& points) const;

  const ClosestPointQuery& tree() const { return tree_; }

 private:
  ClosestPointQuery tree_;
  MatX3i F_;
  MatX3d vertexNormal_;  // angle-weighted sum of the incident face normals (not normalised: only the sign matters)
  MatX3d edgeNormal_;    // per face, edge opposite corner k (corners k+1, k+2): sum of the normals of its faces
};

}  // namespace facebooth::measure
