// The landmark stage of a scan: the 68 detected points lifted onto the mesh, the face frame and the paper's extra
// points 68-73 — run by the Reconstructor when it has a detector, and by `facebooth landmarks SCAN_DIR`.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/detector.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <string>
#include <vector>

namespace facebooth::reconstruct {

struct ScanView;  // reconstruct.hpp

struct LandmarkStageParams {
  landmarks::FindParams find;
  landmarks::ExtraPointParams extra;
  // Taubin steps smoothing the scan's open outer border on the copy the landmarks are lifted onto (landmarkSurface);
  // 0 = lift onto the scan as it is.
  int borderSmoothIterations = 20;
};

// The surface the landmarks are lifted onto and placed on: a copy of the scan whose open outer border is smoothed
// as a curve (fusion::smoothOuterBorder, `borderSmoothIterations` λ|μ steps, carried three rings inside). The border
// is where the fusion's data ends, in voxel-sized teeth laid out anew by each capture's noise, and the jaw contour's
// rays graze the scan there: on the teeth a point's hit moved by up to 1 mm from capture to capture. The scan itself
// (what is edited, measured and exported) keeps its border as measured: smoothing it moved the double chin's edit
// volume (appliance/landmarks README, "Session 24"). Same vertices, faces and attributes; only positions within three
// rings of the outer border move (the suite's Lee scan: its border by 0.11 mm at the median, any vertex by 0.71 mm at
// most).
Mesh landmarkSurface(const Mesh& scan, const LandmarkStageParams& params = {});

// landmarkSurface(scan) with its ray-cast tree, built once per scan: what locateLandmarks lifts onto, and what a
// caller that places the extra points again (after manual corrections) places them on.
class LandmarkSurface {
 public:
  explicit LandmarkSurface(const Mesh& scan, const LandmarkStageParams& params = {})
      : mesh_(landmarkSurface(scan, params)), tree_(mesh_) {}
  const Mesh& mesh() const { return mesh_; }
  const measure::ClosestPointQuery& tree() const { return tree_; }

 private:
  Mesh mesh_;
  measure::ClosestPointQuery tree_;
};

// All kPointCount points of a scan with its face frame: landmarks::findLandmarks on the views' white-light images
// (2D detection, lifting, multi-view combination, frame), then landmarks::estimateExtraPoints (68-73), both on
// LandmarkSurface(mesh, params).
// mesh: the scan (rig frame, mm, textured); views: camera name + white-light image, names of rig.cameras.
// \throw InvalidInputError as findLandmarks ("no face found ...", "face too small ...") and estimateExtraPoints.
landmarks::LandmarkSet locateLandmarks(const Mesh& mesh, const calib::Rig& rig, const std::vector<ScanView>& views,
                                       const landmarks::FaceDetector2D& detector,
                                       const LandmarkStageParams& params = {});
// The same on a surface already built (its params.borderSmoothIterations are those it was built with).
landmarks::LandmarkSet locateLandmarks(const LandmarkSurface& surface, const calib::Rig& rig,
                                       const std::vector<ScanView>& views, const landmarks::FaceDetector2D& detector,
                                       const LandmarkStageParams& params = {});

// Carries an operator's corrections over to a recomputed set: every point of `previous` whose source is Manual is
// set again in `set` (landmarks::setManualPoint, which refits the frame when it depends on the point). Returns the
// names of the points carried over.
std::vector<std::string> keepManualPoints(const landmarks::LandmarkSet& previous, landmarks::LandmarkSet& set);

}  // namespace facebooth::reconstruct
