// Midpoint subdivision, to bring a real face to a benchmark's vertex count (the issue's ~100k-vertex face).
#pragma once

#include "facebooth/core/mesh.hpp"

namespace facebooth::test_support {

// Every triangle into four, the edge midpoints shared between neighbours. The original vertices keep their indices
// (rows 0..n-1) and positions, so landmarks (positions) stay valid; geometry only (UVs, colours, normals dropped).
Mesh subdivideMidpoint(const Mesh& mesh);

}  // namespace facebooth::test_support
