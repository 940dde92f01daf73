// Fusion of registered per-camera point clouds into one clean manifold triangle mesh.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/structured_light/triangulate.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <span>

namespace facebooth::fusion {

struct SurfaceParams {
  double voxelMm = 0;  // grid spacing (mm), ≥ 0.2; 0 = chosen from targetVertices (clamped to 0.2..20 mm)
  std::size_t targetVertices = 100000;  // for the whole kept surface (face, neck, ears); used when voxelMm = 0
  double truncationMm = 0;              // signed distances are evaluated this far (mm) from the data; 0 = 2 voxels
  double maxHoleDiameterMm = 12.0;      // holes up to this size (largest extent of the loop, mm) are filled
  // Kernel of the implicit surface: Gaussian of this many voxels (σ) over the point-to-plane distances.
  double kernelSigmaVoxels = 0.6;
  // A grid node needs at least this summed weight (confidence · view term, ≈ points) of the points within one voxel
  // of it (the points of its 27 nearest nodes) to carry a distance; fewer = no data there (the surface ends instead
  // of being extrapolated). Also drops lone outliers.
  double minNodeWeight = 3.0;
  // Points seen at grazing angles are down-weighted by |cos(normal, view ray)|^viewAnglePower (0 = off).
  double viewAnglePower = 1.0;
  // Points whose confidence is below this are ignored.
  double minConfidence = 0.05;
  // Connected components with fewer faces than this fraction of the largest one are dropped (floating bits,
  // background); 1 keeps only the largest.
  double minComponentFraction = 1.0;
  int fairingIterations = 30;  // umbrella smoothing steps of the vertices inside filled patches
  // Marching-cubes vertices closer than this fraction of a voxel to a grid node are merged into one vertex per node
  // (their mean), and the triangles that collapse are dropped (vertex snapping, as in SnapMC, Raman & Wenger 2008):
  // where the surface passes near a node, plain marching cubes makes needles 0.03-0.09 mm wide whose normals turn
  // by tens of degrees under a micrometre of relative motion (the editor's folds). Moves a vertex by at most this
  // fraction of a voxel; 0 = off.
  double snapFraction = 0.2;
  // Tangential relaxation steps after cleanup (mesh_cleanup.hpp, relaxTangentially; λ = ½): rounder triangles for
  // the editor's fold and seam checks, the surface unchanged to ~0.002 mm; 0 = off.
  int relaxIterations = 3;
};

struct SurfaceReport {
  double voxelMm = 0;
  std::size_t blocks = 0, voxels = 0;  // allocated 8³ blocks, nodes that got a signed distance
  std::size_t points = 0;              // points integrated (after the confidence test)
  std::size_t removedComponents = 0;   // connected components dropped
  std::size_t snappedVertices = 0;     // marching-cubes vertices merged into another one near its grid node
  std::size_t splitVertices = 0;       // non-manifold vertices split into one copy per fan
  std::size_t filledHoles = 0;
  std::size_t openBoundaries = 0;  // boundary loops left (the scan's outer border and holes too large to fill)
  double integrateMs = 0, extractMs = 0, cleanupMs = 0;
};

// clouds: per camera, rig frame (after registration), unit normals toward the camera; cameraCentres: each camera's
// optical centre (rig frame, mm), same count. Each point adds its plane n·(x - p) to the grid nodes around it,
// weighted by confidence, view angle and a Gaussian of the distance (an implicit moving-least-squares surface,
// Kolluri 2008, accumulated in hashed 8³ blocks); marching cubes extracts the zero level with one vertex per
// crossing edge; then the largest component is kept, non-manifold vertices are split, holes up to
// maxHoleDiameterMm are filled and faired. Returns a manifold triangle mesh (mm, rig frame, CCW seen from outside =
// from the cameras) with N filled (area-weighted vertex normals).
// \throw InvalidInputError for no clouds, mismatched sizes (clouds vs centres, a cloud's arrays), no usable point,
// bad parameters, or no surface found.
Mesh fuseSurface(std::span<const sl::PointCloud> clouds, std::span<const Eigen::Vector3d> cameraCentres,
                 const SurfaceParams& params = {}, SurfaceReport* report = nullptr);

}  // namespace facebooth::fusion
