// Mesh: the triangle mesh every geometry stage hands on (scan, ground truth, edited face).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace facebooth {

using MatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX2d = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3u8 = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

// An indexed triangle mesh in the style of libigl (V, F, TC, FTC), so that texture seams do not
// split vertices: geometry stays one connected surface while UVs may differ per face corner.
//
// Units: millimetres unless a function says otherwise. Frame: whatever the producer documents
// (a file's own frame after reading; the rig frame after simulation/reconstruction).
struct Mesh {
  MatX3d V;      // vertex positions, one row per vertex (mm)
  MatX3i F;      // triangles, counter-clockwise seen from outside (indices into V)
  MatX2d TC;     // texture coordinates (u right, v up, origin bottom-left of the image); may be empty
  MatX3i FTC;    // per face corner indices into TC; empty when TC is empty, else same rows as F
  MatX3u8 C;     // per-vertex RGB colour; empty or same rows as V
  MatX3d N;      // per-vertex unit normals; empty or same rows as V
  cv::Mat texture;  // RGB 8-bit image (CV_8UC3, R first); empty when the mesh has no texture
  std::string textureName;  // file name the texture came from / is written to ("" = none)

  Eigen::Index vertexCount() const { return V.rows(); }
  Eigen::Index faceCount() const { return F.rows(); }
  bool hasUV() const { return TC.rows() > 0 && FTC.rows() == F.rows(); }
  bool hasColors() const { return C.rows() > 0 && C.rows() == V.rows(); }
  bool hasNormals() const { return N.rows() > 0 && N.rows() == V.rows(); }
  bool hasTexture() const { return !texture.empty(); }
};

struct Aabb {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
  Eigen::Vector3d extent() const { return max - min; }
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
};

// Axis-aligned bounds of the vertices. \throw InvalidInputError on an empty mesh.
Aabb bounds(const Mesh& mesh);

// Area-weighted vertex normals (unit length; zero for isolated vertices).
MatX3d vertexNormals(const Mesh& mesh);

// For each vertex on an open edge (an edge of one triangle only: the scan's border, a hole's rim), the length of its
// loop of open edges (the open edges connected through shared vertices; mesh units); 0 for the others.
std::vector<double> openEdgeLoopLengths(const Mesh& mesh);

// Sum of triangle areas (units²).
double surfaceArea(const Mesh& mesh);

// Checks the invariants above (index ranges, matching row counts, finite coordinates).
// \throw InvalidInputError naming the first problem found.
void validate(const Mesh& mesh);

// In-place rigid/similarity transform: p' = s·R·p + t. Normals are rotated.
void transform(Mesh& mesh, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double s = 1.0);

}  // namespace facebooth
