// Along-surface ("tape-measure") distance between two surface points: the shortest piece of the mesh's
// intersection with the plane through both points that contains their mean surface normal.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace facebooth::measure {

class ClosestPointQuery;

// THE METHOD (plane-cut path, the tape measure held in a plane; the "surface contour" distance of clinical 3D
// anthropometry). For surface points p and q (each snapped to the closest surface point first):
//  1. n̄ = normalize(n(p) + n(q)), n(.) = the area-weighted vertex normals interpolated barycentrically at the
//     point (or the caller's planeNormal when given);
//  2. the cutting plane contains p and q and the direction n̄: its normal m = normalize((q - p) × n̄);
//  3. every triangle whose corners lie on both sides of the plane (sign of m·(v - p), 0 counts as +, so a curve
//     through a vertex is handled without special cases) and has a corner within searchRadius of the chord's
//     midpoint contributes the straight segment between its two edge crossings; p and q join the crossings of
//     their own triangle (or of its corners' one-ring when they sit on an edge or vertex); with bridgeGapMm, the
//     cut's loose ends (at holes and the border) within that distance of each other are joined straight;
//  4. the length is the shortest path from p to q through those segments (Dijkstra), i.e. the shorter way round
//     when the cut is a closed loop, and the path never jumps between parts of the mesh that share no edge.
// Why this and not the heat method: the cut is exact where the geodesic is a plane curve — every great circle of a
// sphere, every straight line of a plane, the circles and rulings of a cylinder — up to the mesh's own chords
// (the polyline's corners lie on the mesh's edges), it needs no solve and no time-step parameter, and it gives the
// curve to draw in a report. Its limit: where the true geodesic is not a plane curve (a helix on a cylinder) it
// measures the plane section, which is longer (+0.10 % for a quarter turn of r = 40 mm rising 40 mm). Validated
// (tests/unit/measure/measure_face_test.cpp): sphere r = 50 mm, ~1.2 mm edges, arcs of 10-150°: relative error
// ≤ 5.1e-5 of r·θ; plane: the straight line to 1e-9 mm; cylinder: the circle arc (r·θ times the inscribed
// polygon's chord factor) and the ruling to 1e-6 mm.
struct SurfacePathOptions {
  Eigen::Vector3d planeNormal = Eigen::Vector3d::Zero();  // a direction the cutting plane must contain instead of
                                                          // the mean surface normal (zero = use n̄); any frame of
                                                          // the mesh; need not be unit length
  double searchRadiusMm = 0;  // only triangles with a corner within this distance of the chord midpoint take
                              // part (mm); 0 = |q - p| + 10 mm (enough for a half circle, the longest plane arc
                              // that starts and ends at the chord)
  double bridgeGapMm = 0;     // > 0: where the cut runs into a hole or the border (a crossing with one neighbour),
                              // it may jump straight (in the plane) to another such end within this distance, like
                              // a tape over a hole in the scan; SurfacePath::bridgedMm says how much was jumped.
                              // 0 = never (mm)
  double tapeStepMm = 0;      // > 0: the length is that of a tape laid along the path: the path resampled every
                              // tapeStepMm/8 of arc and smoothed by a Gaussian of σ = tapeStepMm/2 over its arc
                              // length (the ends kept in place), so that what is smaller than about tapeStepMm does
                              // not count: scan noise of 0.1 mm on ~1 mm triangles otherwise adds its roughness to
                              // the length. Costs about σ²/(2R²) of the length on a curve of radius R, and does not
                              // depend on where the path's nodes fall. 0 = the exact polyline (mm)
  Eigen::Vector3d tautOutward =
      Eigen::Vector3d::Zero();  // non-zero: the length is that of a string pulled taut
                                // over the path on this side (a direction of the mesh's frame; its part in the
                                // cutting plane across the chord must not vanish): the convex hull, in the plane, of
                                // the path's points between the ends, on that side. It follows the path where the
                                // path bulges out and bridges what dips in (a crease the tape cannot be pressed
                                // into: the mouth slit at the lips' corners); replaces tapeStepMm's smoothing
};

struct SurfacePath {
  double lengthMm = 0;                  // along the surface (mm; over the tape's points when tapeStepMm > 0, the
                                        // taut string's with tautOutward)
  double chordMm = 0;                   // |q - p| of the snapped points (mm)
  double bridgedMm = 0;                 // the part of the path that jumps holes (bridgeGapMm), mm
  std::vector<Eigen::Vector3d> points;  // the polyline from p to q (mm, the mesh's frame), first = p, last = q
};

// Precomputed edge structure and closest-point tree of one mesh (build once, query many; queries are const and
// thread-safe). Frame and units: the mesh's (mm).
class SurfacePathQuery {
 public:
  // \throw InvalidInputError when the mesh has no triangles or fails facebooth::validate.
  explicit SurfacePathQuery(const Mesh& mesh);
  ~SurfacePathQuery();
  SurfacePathQuery(SurfacePathQuery&&) noexcept;
  SurfacePathQuery& operator=(SurfacePathQuery&&) noexcept;

  // The tape-measure path from the surface point nearest p to the one nearest q (see THE METHOD above).
  // \throw InvalidInputError when p or q is not finite, or q - p is parallel to the plane direction (the plane is
  // undefined); SolverError when the cut does not connect the two points within the search radius (a hole, the
  // mesh border or another part of the mesh between them), naming the points.
  SurfacePath path(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const SurfacePathOptions& options = {}) const;

  // Barycentric interpolation of the normalised area-weighted vertex normals at a surface point (unit length).
  Eigen::Vector3d normalAt(int face, const Eigen::Vector3d& barycentric) const;
  const ClosestPointQuery& tree() const { return *tree_; }

 private:
  MatX3d V_;
  MatX3i F_;
  MatX3d vertexNormal_;
  std::vector<std::vector<int>> vertexFaces_;  // faces around each vertex
  std::unique_ptr<ClosestPointQuery> tree_;
};

// One-shot convenience: builds a SurfacePathQuery and returns path(p, q).lengthMm (mm). Prefer the class for more
// than one distance on the same mesh. \throw as SurfacePathQuery and path().
double surfaceDistance(const Mesh& mesh, const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                       const SurfacePathOptions& options = {});

}  // namespace facebooth::measure
