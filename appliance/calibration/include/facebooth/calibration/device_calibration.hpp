// Calibration of one pinhole device (a camera, or the projector as an inverse camera) from
// views of a chessboard: intrinsics, OpenCV distortion, board poses, reprojection errors.
#pragma once

#include "facebooth/calibration/chessboard.hpp"
#include "facebooth/calibration/rig.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace facebooth::calib {

// How well a device model explains its observations.
struct CalibrationReport {
  double rms = 0.0;                 // RMS reprojection error over every corner of every view (px)
  std::vector<double> perViewRms;   // RMS per view (px), same order as the input views
  std::vector<int> cornersPerView;  // corners used per view
  cv::Size boardSize;               // inner corners (OpenCV patternSize)
  double squareMm = 0.0;            // square side (mm)
};

// A board pose in the device frame: x_device = R·x_board + t (mm).
struct BoardPose {
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t;
};

struct DeviceCalibration {
  DeviceModel device;  // K, dist; R = I, t = 0 (the device is its own frame)
  CalibrationReport report;
  std::vector<BoardPose> boardPoses;  // one per view
};

struct DeviceCalibrationParams {
  bool fixK3 = true;            // keep k3 = 0: a board that cannot fill the image does not determine it (on the
                                // real captures it wanders to -41 with no gain in RMS); false for wide lenses
                                // calibrated from many views reaching the image corners
  bool zeroTangential = false;  // keep p1 = p2 = 0
  bool fixAspectRatio = false;  // fx/fy fixed to 1 (guess)
  int maxIterations = 100;      // Levenberg-Marquardt iterations
};

// Calibrates a device of size imageSize (pixels) from views of one board: imagePoints[v][i] is
// the pixel of boardObjectPoints[v][i] (mm, board frame, z = 0) in view v. Views may have
// different subsets of corners (the projector sees some corners only). Needs ≥ 3 views of ≥ 6
// points each. cv::calibrateCamera (Zhang's method + LM on all views).
// \throw InvalidInputError for too few views/points or mismatched sizes, SolverError if the
// solve fails or returns a non-finite model.
DeviceCalibration calibrateDevice(const std::string& name, cv::Size imageSize,
                                  const std::vector<std::vector<cv::Point3f>>& boardObjectPoints,
                                  const std::vector<std::vector<cv::Point2f>>& imagePoints, const BoardSpec& board,
                                  const DeviceCalibrationParams& params = {});

// Pixel reprojection of board points through a calibrated device at a board pose (pixels).
std::vector<cv::Point2f> projectBoard(const DeviceModel& device, const BoardPose& pose,
                                      const std::vector<cv::Point3f>& boardPoints);

}  // namespace facebooth::calib
