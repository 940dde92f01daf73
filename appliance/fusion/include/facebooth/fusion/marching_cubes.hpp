// Marching cubes on a dense scalar grid (small volumes, tests); fuseSurface runs the same case table on its sparse
// volume.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <Eigen/Core>

#include <vector>

namespace facebooth::fusion {

// Node (i, j, k) sits at origin + spacing·(i, j, k) (mm); values[i + nx·(j + ny·k)]; NaN = no data (cells touching
// such a node produce nothing). Negative = inside (behind the surface), positive (or zero) = outside.
struct DenseGrid {
  int nx = 0, ny = 0, nz = 0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double spacing = 1.0;
  std::vector<float> values;
};

// The zero level of the grid: one vertex per sign-changing edge (linear interpolation), shared by the cells around
// the edge; triangles counter-clockwise seen from the positive side. Face ambiguities are resolved by one fixed rule
// (negative corners are separated), so neighbouring cells agree and the surface is a closed 2-manifold wherever it
// does not reach missing data or the grid's border. \throw InvalidInputError when values.size() != nx·ny·nz or the
// spacing is not positive.
Mesh marchingCubes(const DenseGrid& grid);

}  // namespace facebooth::fusion
