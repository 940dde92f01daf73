// Mesh files: read PLY, OBJ(+MTL), STL, VTK legacy, glTF/GLB into a facebooth::Mesh; write PLY,
// OBJ(+MTL+PNG), STL and GLB. The format is chosen by the file extension (case-insensitive).
//
// Which code reads what, and why (VTK is used where it is right):
//  - .stl: VTK's vtkSTLReader / vtkSTLWriter; error events are observed and turned into
//    FileError. Binary STL sizes are checked first, because vtkSTLReader (VTK 9.1) returns a
//    one-point mesh without any error for a truncated file.
//  - .vtk (legacy polydata): own parser. vtkPolyDataReader (VTK 9.1) crashes (SIGSEGV in
//    vtkDataReader::ReadString) on a file cut after its POINTS, and returns uninitialised points
//    for a short POINTS block.
//  - .ply: own parser. vtkPLYReader (VTK 9.1) ignores per-vertex s,t texture coordinates and
//    crashes (SIGSEGV) on a truncated binary file; vtkPLYWriter cannot name UVs s,t.
//  - .obj: own parser. vtkOBJReader duplicates a vertex per distinct (v, vt) corner
//    (ict_facekit_neutral: 104,988 points instead of 26,719), which splits the surface at seams.
//  - .gltf/.glb: TinyGLTF, with images decoded by OpenCV.
//
// After parsing, every reader's output goes through the same checks (README "Error rules"):
//  - no vertices, zero faces, NaN/inf coordinates or UVs, face indices out of range → FileError;
//  - faces that repeat a vertex (degenerate) and duplicates of an earlier face (same vertex set,
//    any order) are removed, with a warning in ReadReport;
//  - "non-manifold garbage" → FileError: with at least 8 faces left, more than half of the
//    distinct edges are shared by more than two faces, or more than 90 % of them belong to one
//    face only (a triangle soup: nothing is connected). A clean open scan has a few % boundary
//    edges; a triangle strip, the worst legitimate case, has ~50 %.
//  - the texture a file names (MTL map_Kd, PLY "comment TextureFile", glTF baseColor image) must
//    load, else FileError; texture images become CV_8UC3 RGB.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/io/units.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace facebooth::io {

struct ReadOptions {
  Units units = Units::FormatDefault;  // the unit of the file's coordinates
  double mmPerUnit = 0;                // > 0: explicit scale (mm per file unit), overrides `units`
  bool loadTexture = true;             // false: skip texture images (Mesh::textureName still set)
  // Texture image to use instead of (or, for formats that name none such as .vtk, in addition to)
  // the one the file names; relative paths are taken from the mesh file's folder. Without it a
  // .vtk file gets the image of the same stem beside it (fran_cut.vtk → fran_cut.png), if any.
  std::filesystem::path texture;
  // A rotation applied to the file's coordinates (and normals) before anything else, so that the unit guess
  // (Units::Auto, which measures the top of a y-up head) sees the head upright: sim::rotationToYUp turns a z-up
  // scan y-up. Must be a rotation (orthonormal, determinant +1).
  Eigen::Matrix3d toYUp = Eigen::Matrix3d::Identity();
};

struct ReadReport {
  std::string format;                 // e.g. "PLY binary_little_endian", "OBJ", "STL binary"
  double mmPerUnit = 1;               // scale applied to the file's coordinates
  std::string unitsSentence;          // how the unit was chosen, e.g. "auto units: treated as ..."
  std::filesystem::path textureFile;  // file of the texture loaded ("" = none, or embedded in a GLB)
  std::size_t removedDegenerateFaces = 0;
  std::size_t removedDuplicateFaces = 0;
  std::vector<std::string> warnings;  // everything repaired or ignored, one sentence each
};

// Reads a mesh file; coordinates are returned in millimetres (scaled per `options`). Polygons are
// fan-triangulated. UVs that are per face corner in the file (OBJ, PLY texcoord lists) stay per
// corner (TC/FTC), so seams do not split vertices; per-vertex UVs give TC = one row per vertex
// and FTC = F. Per-vertex colours go to C, normals to N (OBJ normals averaged per vertex).
// \throw FileError naming the file and the problem (see the rules above); never aborts.
Mesh readMesh(const std::filesystem::path& path, const ReadOptions& options = {}, ReadReport* report = nullptr);

// Writes `mesh` (millimetres) by extension, atomically (a failed write leaves an existing file
// untouched):
//  - .ply: binary little-endian; x,y,z float; nx,ny,nz if normals; red,green,blue uchar if
//    colours; s,t float if UVs, vertices split at UV seams in the written copy only; the texture
//    is written beside as <stem>.png (or as mesh.textureName when that is a bare *.png file name) and
//    named by "comment TextureFile <name>".
//  - .obj: v (with r g b in 0..1 after x y z when colours), vt, vn, f v/vt/vn; <stem>.mtl with
//    map_Kd and the texture beside (named as for .ply).
//  - .stl: binary (VTK's vtkSTLWriter); geometry only.
//  - .glb: glTF 2.0 binary, in metres (the glTF unit); POSITION, NORMAL, TEXCOORD_0 (v flipped to
//    glTF's top-left origin), COLOR_0 (unsigned byte), vertices split at UV seams; the texture
//    embedded as PNG as the baseColor texture.
// \throw FileError on an unknown extension, an invalid mesh (facebooth::validate) or a failed write.
void writeMesh(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace facebooth::io
