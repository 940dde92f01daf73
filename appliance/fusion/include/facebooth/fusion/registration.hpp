// Rigid registration of point clouds (point-to-plane ICP) and local-plane normals for organised clouds.
#pragma once

#include "facebooth/structured_light/triangulate.hpp"

#include <Eigen/Geometry>

#include <cstddef>

namespace facebooth::fusion {

struct IcpParams {
  int maxIterations = 30;
  double maxCorrespondenceMm = 3.0;  // pairs farther apart than this (mm) are not used
  double maxNormalAngleDeg = 45.0;   // pairs whose normals differ by more than this (degrees) are not used
  std::size_t maxSamples = 20000;    // source points used per iteration (an even stride over the source)
  // Convergence: the update of one iteration moves no point of the source (within radiusMm of its centroid) by
  // more than this (mm), i.e. |Δt| + |Δω|·radius < convergenceMm.
  double convergenceMm = 1e-4;
  // Robust weights (Huber): residuals beyond this (mm) get the weight huberMm / |r| (about 3x the depth noise).
  double huberMm = 0.3;
  // The k-d tree is built on at most this many target points (an even stride over the target): point-to-plane
  // needs the target's plane, not its full density, and the tree build is the costliest step.
  std::size_t maxTargetPoints = 60000;
  // Fewer pairs than this: no reliable overlap; the result is the identity with converged = false.
  std::size_t minPairs = 50;
};

struct IcpResult {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();  // source -> target (rig frame, mm): apply to source
  double translationMm = 0, rotationDeg = 0;                    // size of the correction
  double rmsBeforeMm = 0, rmsAfterMm = 0;                       // point-to-plane residual of the pairs (mm)
  std::size_t pairs = 0;                                        // pairs used at the final transform
  int iterations = 0;
  bool converged = false;
};

// Point-to-plane ICP (linearised Gauss-Newton step of Low 2004, Huber-weighted, on the overlap only): finds the
// rigid motion T minimising Σ w·(n_q · (T·p - q))² over pairs (p source sample, q its nearest target point within
// maxCorrespondenceMm with normals within maxNormalAngleDeg). Both clouds in one frame (rig, mm) with unit normals.
// No overlap (fewer than minPairs pairs at the start or at any iteration): the identity, converged = false and
// pairs = the number found (0 when the clouds are apart) — never a transform from too little data.
// Complexity: tree build O(m log m) on ≤ maxTargetPoints, then O(maxSamples · log m) per iteration (parallel).
// Non-finite points are ignored. \throw InvalidInputError when a cloud is empty (or has no finite point), its
// normals are missing (size differs from its points) or a
// parameter is out of range.
IcpResult alignPointToPlane(const sl::PointCloud& source, const sl::PointCloud& target, const IcpParams& params = {});

// Applies t to the points and rotates the normals (in place).
void transformCloud(sl::PointCloud& cloud, const Eigen::Isometry3d& t);

struct NormalParams {
  int radiusPx = 2;                   // plane fit over the (2r+1)² grid neighbours (camera pixels)
  double maxNeighbourDistanceMm = 2;  // neighbours farther than this from the point (mm) are across a depth edge
};

// Replaces every normal of an organised cloud (sl::PointCloud::pixel set, as the triangulation makes it) with the
// normal of the least-squares plane through its grid neighbours (PCA), which averages far more depth noise than
// the triangulation's central differences. The orientation of each input normal (toward its camera) is kept; a
// point with fewer than 3 usable neighbours keeps its normal. Parallel over points.
// \throw InvalidInputError when normals/pixel do not match the points in size.
void estimateNormals(sl::PointCloud& cloud, const NormalParams& params = {});

}  // namespace facebooth::fusion
