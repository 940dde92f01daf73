// Cleanup of a fused scan mesh: connected components, non-manifold vertices, boundary loops, hole filling.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <cstddef>
#include <vector>

namespace facebooth::fusion {

// Edge/orientation counts of a triangle mesh (undirected edges).
struct MeshTopology {
  std::size_t edges = 0;
  std::size_t boundaryEdges = 0;        // used by one face
  std::size_t nonManifoldEdges = 0;     // used by more than two faces
  std::size_t inconsistentEdges = 0;    // two faces traversing the edge in the same direction (flipped orientation)
  std::size_t nonManifoldVertices = 0;  // vertices whose faces form more than one fan
  std::size_t boundaryLoops = 0;
  bool closedManifold() const {
    return boundaryEdges == 0 && nonManifoldEdges == 0 && inconsistentEdges == 0 && nonManifoldVertices == 0;
  }
};
MeshTopology topology(const Mesh& mesh);

// Keeps the largest connected component (faces joined through shared vertices) and every component with at least
// minFraction of its face count; drops the vertices no kept face uses (V, C, N and TC rows follow). Returns the
// number of components removed.
std::size_t keepLargestComponents(Mesh& mesh, double minFraction = 1.0);

// Splits every vertex whose faces form k > 1 fans (two surface sheets touching at a point) into k vertices, one
// per fan, so that each vertex's neighbourhood is a disc or a half-disc. Edges must already be manifold (≤ 2
// faces each, as marching cubes makes them). Returns the number of vertices that were split.
// \throw InvalidInputError if an edge is used by more than two faces.
std::size_t splitNonManifoldVertices(Mesh& mesh);

// The closed loops of boundary edges, each as vertex indices in the direction the faces traverse them.
std::vector<std::vector<int>> boundaryLoops(const Mesh& mesh);

// Fills every boundary loop whose largest extent (maximum distance between two of its vertices, mm) is at most
// maxDiameterMm, except the loop with the longest perimeter (the open outer border of a scan is never closed).
// Each hole: ear cutting by smallest angle, then refinement (triangles split at their centroid until their edges
// are about the hole's border edge length, with Delaunay edge flips: Liepa 2003), then umbrella fairing of the
// new vertices only (fairingIterations steps); the original vertices do not move. Returns the holes filled;
// *openLoops (if given) = the loops left open. N is recomputed when present; TC/FTC are dropped when a hole is
// filled (texture coordinates are made after hole filling).
std::size_t fillHoles(Mesh& mesh, double maxDiameterMm, int fairingIterations = 30, std::size_t* openLoops = nullptr);

// Tangential relaxation (the smoothing step of isotropic remeshing, Botsch & Kobbelt 2004): each vertex not on an open
// edge moves by `lambda` toward the mean of its neighbours, with the component along its (area-weighted) normal
// removed, `iterations` times. The triangles get rounder — marching cubes leaves caps and chips whose normals turn
// through tens of degrees when their vertices move a hundredth of a millimetre apart (an edit's smooth displacement
// does that), so shape measures on them are noise — while the surface stays where it is to second order (a vertex
// moves by at most ~½ edge in its tangent plane: ½·(½ edge)²·curvature off the surface, ~0.002 mm on a face).
// Topology, the open edges and every other attribute row stay as they are; N is recomputed when present.
// \throw InvalidInputError for lambda outside (0, 1] or negative iterations.
void relaxTangentially(Mesh& mesh, int iterations, double lambda = 0.5);

}  // namespace facebooth::fusion
