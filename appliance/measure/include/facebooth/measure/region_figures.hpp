// What an edit changed over one region of the face: area before/after, the signed volume between the original and
// the edited surface, and the displacements. The original and the edited mesh share one topology (only V differs).
#pragma once

#include "facebooth/core/mesh.hpp"

#include <span>

namespace facebooth::measure {

// DEFINITIONS (mm, cm², ml; any frame, both meshes in the same one; the region = a vertex list, e.g. an edit
// control's core + band):
//  * region faces: the triangles of original.F with all three corners in the region;
//  * areaBeforeCm2 / areaAfterCm2: the summed area of the region faces on the original / edited vertices (cm²);
//  * volumeMl: the signed volume between the two surfaces over the region faces (ml = cm³ = 1000 mm³): the sum over
//    region faces of the volume of the prism (a0,b0,c0) -> (a1,b1,c1) (0 = original, 1 = edited), split into the 3
//    tetrahedra (i0,j0,k0,i1), (j0,k0,i1,j1), (k0,i1,j1,k1) with i < j < k the corners' vertex indices, so every side
//    quad is cut along the same diagonal (bottom of the larger index to top of the smaller) by both prisms sharing
//    it: the inner walls cancel and the sum is the exact volume of the polyhedron bounded by the two region
//    surfaces and the ruled wall over the region's border. Sign: + where the surface moved along its outward
//    normal (the counter-clockwise side, see Mesh), so a filler adds volume and a reduction removes it; exactly
//    A·h for a flat patch of area A translated by h along its normal;
//  * maxDisplacementMm: the largest |v1 - v0| over the region's vertices;
//  * meanDisplacementMm: the mean of |v1 - v0| over the region's vertices, weighted by their barycentric area on
//    the original (a third of the area of each region face they are a corner of): the mean over the surface for a
//    uniform mesh; vertices in no region face weigh 0;
//  * meanNormalDisplacementMm: the same weighted mean of (v1 - v0)·n0, n0 = the original's area-weighted unit vertex
//    normal (+ outward);
//  * identical V gives exactly 0 for every difference (areaChange, volume, displacements), not just nearly.
struct RegionFigures {
  int vertexCount = 0;                 // distinct region vertices
  int faceCount = 0;                   // region faces
  double areaBeforeCm2 = 0;
  double areaAfterCm2 = 0;
  double areaChangeCm2 = 0;            // after - before
  double volumeMl = 0;                 // signed (+ outward)
  double maxDisplacementMm = 0;
  double meanDisplacementMm = 0;
  double meanNormalDisplacementMm = 0; // signed (+ outward)
};

// \throw InvalidInputError when editedV has not original.V's shape or is not finite, the original fails
// facebooth::validate, or the region names a vertex outside the mesh (duplicates are allowed and counted once).
// An empty region gives all zeros. O(V + F).
RegionFigures regionFigures(const Mesh& original, const MatX3d& editedV, std::span<const int> region);

// The signed volume (mm³) of one prism (a0,b0,c0) -> (a1,b1,c1) with vertex indices ia, ib, ic (distinct), by the
// decomposition above; (a0,b0,c0) counter-clockwise seen from outside.
double prismVolumeMm3(const Eigen::Vector3d& a0, const Eigen::Vector3d& b0, const Eigen::Vector3d& c0,
                      const Eigen::Vector3d& a1, const Eigen::Vector3d& b1, const Eigen::Vector3d& c1, int ia, int ib,
                      int ic);

}  // namespace facebooth::measure
