// Camera + projector calibration from chessboard views under structured light: camera
// intrinsics, projector intrinsics (inverse camera, local homographies) and the stereo pose.
#pragma once

#include "facebooth/calibration/chessboard.hpp"
#include "facebooth/calibration/device_calibration.hpp"
#include "facebooth/calibration/projector_corners.hpp"
#include "facebooth/calibration/rig.hpp"

#include <opencv2/core.hpp>

#include <span>
#include <string>
#include <vector>

namespace facebooth::calib {

// One board pose seen by the camera under the projector's patterns.
struct ProcamView {
  std::vector<cv::Point2f> cameraCorners;  // every inner corner (pixels), boardCorners order
  cv::Mat projectorCol;                    // CV_32FC1, camera size: decoded projector column, NaN invalid
  cv::Mat projectorRow;                    // CV_32FC1, camera size: decoded projector row, NaN invalid
};

struct ProcamParams {
  DeviceCalibrationParams camera;
  DeviceCalibrationParams projector;
  LocalHomographyParams homography;
  int minProjectorCornersPerView = 12;  // a view with fewer projector corners is left out of the
                                        // projector and stereo steps
  bool jointRefinement = true;          // final cv::stereoCalibrate refines both intrinsics too
                                        // (false: intrinsics fixed, only the pose is solved)
};

struct ProcamCalibration {
  DeviceModel camera;                 // R = I, t = 0: the camera frame is the reference
  DeviceModel projector;              // R, t: camera -> projector, x_proj = R·x_cam + t (mm)
  CalibrationReport cameraReport;     // of the final models, on the views of the stereo step
  CalibrationReport projectorReport;  // idem, projector pixels
  double stereoRms = 0.0;             // RMS over both devices' corners (px)
  std::vector<int> stereoViews;       // indices of the input views used by the projector/stereo steps
  // The correspondences of the stereo step, per used view: board points (mm), their camera pixels
  // and their projector pixels (from the local homographies).
  std::vector<std::vector<cv::Point3f>> boardPoints;
  std::vector<std::vector<cv::Point2f>> cameraPoints;
  std::vector<std::vector<cv::Point2f>> projectorPoints;
  DeviceCalibration cameraOnly;     // first stage: camera from every corner of every view
  DeviceCalibration projectorOnly;  // first stage: projector from its corners
};

// Full pipeline: camera calibration (all corners of all views), projector corners by local
// homographies, projector calibration, then cv::stereoCalibrate (x_proj = R·x_cam + t).
// \throw InvalidInputError for inconsistent views (corner counts, map sizes) or fewer than 3
// usable views; SolverError if a solve fails.
ProcamCalibration calibrateProcam(std::span<const ProcamView> views, const BoardSpec& board, cv::Size cameraSize,
                                  cv::Size projectorSize, const std::string& cameraName,
                                  const ProcamParams& params = {});

// The booth's rig from one camera+projector calibration per camera (ordered left, centre, right;
// same projector in all): the rig frame is the centre camera's (see kRigFrameName). Camera i's
// pose follows from its projector pose and the centre's: x_i = R_iᵀ·(R_c·x_rig + t_c - t_i). The
// projector's intrinsics are the centre calibration's. \throw InvalidInputError unless there are
// exactly three calibrations with projectors of one size.
Rig assembleRig(std::span<const ProcamCalibration> perCamera);

}  // namespace facebooth::calib
