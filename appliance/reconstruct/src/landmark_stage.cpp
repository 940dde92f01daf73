// The landmark stage: detection + lifting + frame (facebooth::landmarks), then the extra points
// (facebooth::landmarks_extra), on one ray-cast tree of the scan with its outer border smoothed.
#include "facebooth/reconstruct/landmark_stage.hpp"

#include "facebooth/fusion/mesh_cleanup.hpp"
#include "facebooth/landmarks/manual.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"

namespace facebooth::reconstruct {

Mesh landmarkSurface(const Mesh& scan, const LandmarkStageParams& params) {
  Mesh surface = scan;
  fusion::smoothOuterBorder(surface, params.borderSmoothIterations);
  return surface;
}

landmarks::LandmarkSet locateLandmarks(const Mesh& scan, const calib::Rig& rig, const std::vector<ScanView>& views,
                                       const landmarks::FaceDetector2D& detector, const LandmarkStageParams& params) {
  return locateLandmarks(LandmarkSurface(scan, params), rig, views, detector, params);
}

landmarks::LandmarkSet locateLandmarks(const LandmarkSurface& surface, const calib::Rig& rig,
                                       const std::vector<ScanView>& views, const landmarks::FaceDetector2D& detector,
                                       const LandmarkStageParams& params) {
  std::vector<landmarks::CameraImage> images;
  images.reserve(views.size());
  for (const ScanView& v : views) images.push_back({v.name, v.image});
  landmarks::LandmarkSet set = landmarks::findLandmarks(surface.tree(), rig, images, detector, params.find);
  landmarks::estimateExtraPoints(surface.mesh(), surface.tree(), set, params.extra, &rig);
  return set;
}

std::vector<std::string> keepManualPoints(const landmarks::LandmarkSet& previous, landmarks::LandmarkSet& set) {
  std::vector<std::string> kept;
  for (int i = 0; i < landmarks::kPointCount; ++i) {
    if (previous[i].source != landmarks::Source::Manual) continue;
    landmarks::setManualPoint(set, i, previous[i].rigMm);
    kept.emplace_back(landmarks::pointInfo(i).name);
  }
  return kept;
}

}  // namespace facebooth::reconstruct
