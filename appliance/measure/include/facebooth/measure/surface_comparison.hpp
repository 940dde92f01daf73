// Scan-to-reference surface distances (RMS, mean, p95, max) and completeness over the frontal face region.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <string_view>
#include <vector>

namespace facebooth::measure {

// FRAME: every function below takes meshes in the RIG frame (calibration/rig.hpp): origin = the centre camera's
// optical centre, z = its optical axis toward the seat, y down, mm. The face looks toward -z (nose tip at about
// z = 500 mm in the simulated booth).

enum class CompareRegion {
  Face,  // the frontal face region of the reference (frontalFaceRegion below)
  All,   // every reference triangle
};

// "face" / "all" -> CompareRegion. \throw InvalidInputError naming the bad value.
CompareRegion parseCompareRegion(std::string_view name);

struct ComparisonParams {
  CompareRegion region = CompareRegion::Face;
  // Completeness: a reference sample counts as covered when the scan's surface is within this distance (mm).
  double completenessToleranceMm = 1.0;
  // Completeness sampling: each reference triangle is split into k×k congruent sub-triangles, k = ⌈√(area·density)⌉,
  // and sampled at their centroids (so ≥ this many samples per mm², each weighted by its exact sub-area).
  double samplesPerMm2 = 4.0;

  // --- the frontal face region (see frontalFaceRegion) ---
  // Nose tip = the reference vertex nearest the centre camera among those within this half-angle (degrees) of
  // the camera's optical axis (+z).
  double noseConeDeg = 20.0;
  // Region = triangles whose centroid lies within this distance (mm) of the camera ray through the nose tip ...
  double regionRadiusMm = 70.0;
  // ... that face the centre camera: angle between the triangle's outward normal and the direction from the
  // triangle to the camera at most this (degrees) ...
  double maxFacingAngleDeg = 70.0;
  // ... no farther than this (mm) behind the nose tip along that ray (the face's sides lie ≤ 60 mm behind the tip,
  // the ears ≥ 90 mm) ...
  double maxDepthBehindNoseTipMm = 80.0;
  // ... and whose centroid the centre camera sees (the ray from the camera reaches it before any other triangle;
  // hits within visibilityToleranceMm of the centroid's own depth do not occlude).
  double visibilityToleranceMm = 0.01;
};

struct SurfaceComparison {
  // Scan -> reference: the distance from each scan vertex to the reference SURFACE (exact point-to-triangle), over
  // the scan vertices whose closest reference point lies on a region triangle (mm).
  double rmsMm = 0, meanMm = 0;
  double p95Mm = 0;  // nearest-rank 95th percentile
  double maxMm = 0;
  // Fraction (0..1) of the region's area seen by the centre camera that has the scan's surface within
  // completenessToleranceMm (area-weighted samples, see ComparisonParams::samplesPerMm2).
  double completeness = 0;
  std::size_t scanPoints = 0;        // scan vertices measured (in the region)
  std::size_t referenceSamples = 0;  // visible reference samples behind `completeness`
  double regionAreaMm2 = 0;          // reference region area visible from the centre camera (mm²)
  Eigen::Vector3d noseTipMm = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // rig frame
};

// Compares `scan` with `reference` (both in the rig frame, mm) over params.region.
// Which points: the scan's VERTICES that belong to at least one triangle, unweighted — they are what the scanner
// measured (a reconstructed mesh has about uniform vertex density; triangle interiors would only add the
// interpolation between them). Completeness: see SurfaceComparison.
// Cost: O(V_scan log F_ref + S (log F_ref + log F_scan)) with S ≈ region area × samplesPerMm2; parallel.
// \throw InvalidInputError when a mesh is empty or invalid, when the face region cannot be found (no reference
// surface within noseConeDeg of the optical axis), when the region has no area seen by the centre camera, or when
// no scan vertex lies over the region (nothing to measure).
SurfaceComparison compareSurfaces(const Mesh& reference, const Mesh& scan, const ComparisonParams& params = {});

// Per reference face: inside the frontal face region. The rule (works for any face the simulator seats, no
// position is hard-coded):
//  1. nose tip = the reference vertex nearest the centre camera within params.noseConeDeg of its optical axis;
//  2. a triangle is in the region when its centroid lies within params.regionRadiusMm of the camera ray through
//     the nose tip (a cylinder about that ray: forehead to chin, cheek to cheek of an adult face), it faces the
//     camera within params.maxFacingAngleDeg (drops the sides of the nose's wings, the ears, the underside of the
//     chin), lies at most params.maxDepthBehindNoseTipMm behind the nose tip and the camera sees its centroid
//     (drops what the nose or chin hides);
//  3. of the triangles that pass, the largest connected piece (by area; triangles sharing a vertex) is the region:
//     the front of an ear or a lock of hair that passes 2 but is not attached to the face is dropped.
// params.region is ignored here. \throw InvalidInputError as compareSurfaces (empty mesh, no nose tip).
std::vector<bool> frontalFaceRegion(const Mesh& reference, const ComparisonParams& params = {});

// The same with a tree already built over `reference` (the tree and the mesh must match); *noseTipMm (if not
// null) receives the nose tip (rig frame, mm).
std::vector<bool> frontalFaceRegion(const Mesh& reference, const ClosestPointQuery& referenceTree,
                                    const ComparisonParams& params, Eigen::Vector3d* noseTipMm = nullptr);

// The nose tip of rule 1 above (rig frame, mm). \throw InvalidInputError when no vertex lies within the cone.
Eigen::Vector3d noseTip(const Mesh& reference, double noseConeDeg = 20.0);

// True when the centre camera (at the rig origin) sees `point`, a point on the tree's surface (mm): the first hit
// of the ray from the origin toward the point is not nearer than |point| - toleranceMm.
bool visibleFromCentreCamera(const ClosestPointQuery& tree, const Eigen::Vector3d& point, double toleranceMm = 0.01);

}  // namespace facebooth::measure
