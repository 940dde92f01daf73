// Manual landmark overrides (a 3D position or a screen ray), refitting the face frame when it depends on the point.
#include "facebooth/landmarks/manual.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/landmarks/lifting.hpp"

#include <string>

namespace facebooth::landmarks {

void setManualPoint(LandmarkSet& set, int index, const Eigen::Vector3d& rigMm) {
  const PointInfo& info = pointInfo(index);
  if (!rigMm.allFinite()) {
    throw InvalidInputError("manual landmark " + std::string(info.name) + ": the position is not finite");
  }
  Landmark& lm = set[index];
  lm.rigMm = rigMm;
  lm.source = Source::Manual;
  lm.confidence = 1.0;
  lm.views.clear();
  lm.flags = {"manual"};
  if (set.hasFrame && faceFrameDependsOn(index)) refitFaceFrame(set);
}

Eigen::Vector3d setManualPointFromRay(LandmarkSet& set, int index, const measure::ClosestPointQuery& tree,
                                      const calib::Ray& rayRig) {
  const PointInfo& info = pointInfo(index);
  if (!rayRig.origin.allFinite() || !rayRig.direction.allFinite() || rayRig.direction.norm() < 1e-12) {
    throw InvalidInputError("manual landmark " + std::string(info.name) + ": the ray is not finite");
  }
  // A screen ray may come from any viewpoint: accept any surface it meets first, up to a grazing 85°.
  LiftParams params;
  params.maxViewAngleDeg = 85.0;
  const Landmark hit = castOntoMesh(tree, rayRig, std::numeric_limits<double>::quiet_NaN(), params);
  if (hit.source == Source::Missing) {
    throw InvalidInputError("manual landmark " + std::string(info.name) + ": the ray does not reach the surface");
  }
  setManualPoint(set, index, hit.rigMm);
  if (hit.source == Source::Estimated) set[index].flags.push_back("hole-fallback");
  return hit.rigMm;
}

}  // namespace facebooth::landmarks
