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

// Smooths the open outer border of a scan (the boundary loop with the longest perimeter, the one fillHoles leaves
// open) as a curve: Taubin's λ|μ smoothing (1995), each border vertex moving by lambda and then by mu toward the mean
// of its two neighbours along the loop, `iterations` times. The border is where the data ends (the last grid nodes
// with enough weight), so it runs in voxel-sized teeth whose layout changes with the noise; a silhouette point read
// off it (the jaw contour) jumps between teeth. Not part of fuseSurface (the scan keeps its border as measured: the
// editor's bands that reach it move with its course); the landmark stage lifts onto a smoothed copy
// (reconstruct::landmarkSurface). The μ step undoes the λ step's shrinkage (over 20 iterations a circle
// of 60 border edges grows by 0.3 %, with λ alone it shrinks by 5 %; a face's border has ~700 edges: 1e-5), while a
// tooth one or two edges wide loses a quarter or more of its height each iteration. The border's displacement is
// carried into the strip inside it, falling off linearly over `carryRings` rings of vertices, so the triangles along
// the border move with it instead of being squeezed into slivers; where a triangle would still turn by more than 60°
// or lose half its area (a notch in the border, its two sides pulled together) its vertices' displacements are halved
// (up to 8 times, then dropped). A vertex the loop passes twice stays.
// Topology and the other attribute rows stay as they are; N is recomputed when present.
// \throw InvalidInputError for lambda outside (0, 1), mu outside (-1, -lambda), negative iterations or carryRings.
void smoothOuterBorder(Mesh& mesh, int iterations, double lambda = 0.5, double mu = -0.53, int carryRings = 3);

}  // namespace facebooth::fusion
