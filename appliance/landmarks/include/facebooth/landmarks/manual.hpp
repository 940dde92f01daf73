// Manual overrides of single landmarks (the operator's touchscreen): a point set by its index from a 3D position
// or from a screen ray cast onto the mesh.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <Eigen/Core>

namespace facebooth::landmarks {

// Sets point `index` (0..kPointCount-1, points.hpp) to rigMm (rig frame, mm): source Manual, confidence 1,
// views empty, flags {"manual"}. If the set has a frame and the frame depends on the point (faceFrameDependsOn),
// the frame is refitted. \throw InvalidInputError for a bad index or a non-finite position.
void setManualPoint(LandmarkSet& set, int index, const Eigen::Vector3d& rigMm);

// The same from a screen ray in the RIG frame (e.g. the touch point unprojected by the viewer): the ray's first hit
// on the mesh (the hole fallback of castOntoMesh applies; flag "hole-fallback" is kept). Returns the point set.
// \throw InvalidInputError for a bad index, a non-finite ray, or a ray that does not reach the surface.
Eigen::Vector3d setManualPointFromRay(LandmarkSet& set, int index, const measure::ClosestPointQuery& tree,
                                      const calib::Ray& rayRig);

}  // namespace facebooth::landmarks
