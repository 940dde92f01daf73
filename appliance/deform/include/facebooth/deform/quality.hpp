// Quality checks of a deformed mesh against its original: folded faces, seam smoothness (dihedral-angle change),
// and the border rings of a vertex set. Used by the edit layer's checks, the tests and the benchmark.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <array>
#include <vector>

namespace facebooth::deform {

// Faces (rows of original.F, ascending) whose normal flips (n_before · n_after <= 0) or whose area falls below
// minAreaRatio of the original. Faces already of zero area in the original are not reported (nothing can fold them).
// \throw InvalidInputError when deformedV's row count differs from original.V's or minAreaRatio is not in [0, 1).
std::vector<int> foldedFaces(const Mesh& original, const MatX3d& deformedV, double minAreaRatio = 0.05);

// The largest change (degrees, >= 0) of the signed dihedral angle across any interior edge (an edge of exactly two
// faces with non-zero area before and after) with at least one endpoint in `vertices` (e.g. a region's border
// rings). The dihedral angle is signed (convex vs concave), so a crease that flips through flat counts in full.
// Seam smoothness metric; 0 when no such edge exists.
// Edges next to a face of the ORIGINAL that is a sliver (2·area below minQuality of its longest edge squared) or
// tiny (area below minAreaFraction of the median area of the faces touching `vertices`) are not counted: the normal
// of such a face (a marching-cubes needle or corner chip of a reconstructed scan, 0.005-0.05 mm across) turns by tens
// of degrees under a micrometre of relative motion, so its angles say nothing about the surface's smoothness (the
// editor's fold check judges the same faces with their neighbours). Both 0 counts every edge. A clean mesh (the
// subdivided ICT head) has no such face: the thresholds change nothing there.
// worstEdge (optional): the two vertices of the edge with that change ({-1, -1} when none).
// \throw InvalidInputError when deformedV's row count differs or a vertex index is out of range.
double maxDihedralChangeDeg(const Mesh& original, const MatX3d& deformedV, const std::vector<int>& vertices,
                            double minQuality = 0.05, double minAreaFraction = 0.02,
                            std::array<int, 2>* worstEdge = nullptr);

// The vertices of `set` that have a neighbour (mesh edge) outside it: its border ring (sorted).
// \throw InvalidInputError for an index out of range.
std::vector<int> innerBorder(const Mesh& mesh, const std::vector<int>& set);
// The vertices outside `set` that have a neighbour in it: the ring just outside it (sorted).
// \throw InvalidInputError for an index out of range.
std::vector<int> outerBorder(const Mesh& mesh, const std::vector<int>& set);

}  // namespace facebooth::deform
