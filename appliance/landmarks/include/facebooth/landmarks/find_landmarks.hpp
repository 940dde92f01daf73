// The landmark pipeline's entry point: 2D detection in the booth's white-light images, lifting onto the
// reconstructed mesh, multi-view combination and the face frame (the 68 iBUG points; the extra points 68-73 are
// added by facebooth::landmarks_extra).
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/detector.hpp"
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/landmarks/lifting.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace facebooth::landmarks {

// One camera's white-light image (capture::CameraFrames::texture): CV_8UC3 RGB or CV_8UC1, full resolution.
struct CameraImage {
  std::string camera;  // a name of rig.cameras ("left", "centre", "right")
  cv::Mat image;
};

struct FindParams {
  double minFaceWidthPx = 80.0;    // px (full resolution): a smaller face box is "face too small" (an error)
  bool useSideViews = true;        // predict the points in the other views too (box projected through the rig)
  bool detectInSideViews = false;  // run the face detector in the other views as well and take its face whose box
                                   // overlaps the projected box best (IoU ≥ sideViewMinIou); the projected box is
                                   // the fallback (a view too oblique for the frontal detector)
  double sideViewMinIou = 0.3;     // intersection over union of a side view's detected and projected boxes
  double eyesClosedRatio = 0.18;   // eye aspect ratio (lid gap / eye width, both eyes' mean) below which the eyes
                                   // count as closed (warning "eyes-closed", flag on the eyelid points 37-41 43-47);
                                   // Soukupova & Cech (2016) take 0.2 for a blink, open eyes read 0.25-0.35. 0.12
                                   // missed Lee's closed eyes once the 9-box mean steadied the lid points.
  LiftParams lift;
  FaceFrameParams frame;
};

// The 68 points and the face frame of a scan.
//  1. detection: the centre camera's image first (the face looks at it), the other cameras' only when the centre
//     finds no face; of several faces the largest box is taken (warning "two-faces");
//  2. the other views: the primary view's inner points (17-67) lifted, projected into each other camera, and a box
//     placed around them as the detector would (same relation of box to points as in the primary view); the
//     detector's face in that view overlapping this box is used (detectInSideViews), else the shape is predicted in
//     the projected box (FaceDetector2D::predictInBox);
//  3. liftDetections (lifting.hpp), then fitFaceFrame (face_frame.hpp), stored in the set (hasFrame).
// Warnings: "two-faces", "eyes-closed", and those of liftDetections. Points 68..75 stay Missing.
// \throw InvalidInputError "no face found in any camera image (centre, left, right)"; "face too small: 61 px wide
// in the centre image (minimum 80 px)"; an image naming an unknown camera / empty / of the wrong type; no image
// of any rig camera; and when the frame cannot be fitted (too few points on the mesh).
LandmarkSet findLandmarks(const measure::ClosestPointQuery& tree, const calib::Rig& rig,
                          const std::vector<CameraImage>& views, const FaceDetector2D& detector,
                          const FindParams& params = {});
// The same, building the ray-cast tree of the mesh first (rig frame, mm; ~0.1 s for 160k triangles).
LandmarkSet findLandmarks(const Mesh& meshRig, const calib::Rig& rig, const std::vector<CameraImage>& views,
                          const FaceDetector2D& detector, const FindParams& params = {});

}  // namespace facebooth::landmarks
