// The landmark stage of a scan: the 68 detected points lifted onto the mesh, the face frame and the paper's extra
// points 68-73 — run by the Reconstructor when it has a detector, and by `facebooth landmarks SCAN_DIR`.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/detector.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/landmark_set.hpp"

#include <string>
#include <vector>

namespace facebooth::reconstruct {

struct ScanView;  // reconstruct.hpp

struct LandmarkStageParams {
  landmarks::FindParams find;
  landmarks::ExtraPointParams extra;
};

// All kPointCount points of a scan with its face frame: landmarks::findLandmarks on the views' white-light images
// (2D detection, lifting, multi-view combination, frame), then landmarks::estimateExtraPoints (68-73).
// mesh: the scan (rig frame, mm, textured); views: camera name + white-light image, names of rig.cameras.
// \throw InvalidInputError as findLandmarks ("no face found ...", "face too small ...") and estimateExtraPoints.
landmarks::LandmarkSet locateLandmarks(const Mesh& mesh, const calib::Rig& rig, const std::vector<ScanView>& views,
                                       const landmarks::FaceDetector2D& detector,
                                       const LandmarkStageParams& params = {});

// Carries an operator's corrections over to a recomputed set: every point of `previous` whose source is Manual is
// set again in `set` (landmarks::setManualPoint, which refits the frame when it depends on the point). Returns the
// names of the points carried over.
std::vector<std::string> keepManualPoints(const landmarks::LandmarkSet& previous, landmarks::LandmarkSet& set);

}  // namespace facebooth::reconstruct
