// Joint refinement of the whole rig: one Levenberg–Marquardt bundle adjustment of every camera and
// the projector (as an inverse camera) over every board pose, minimising all reprojection residuals at once.
#pragma once

#include "facebooth/calibration/rig.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <span>
#include <string>
#include <vector>

namespace facebooth::calib {

// BoardObservation::device of the projector's observations.
inline constexpr int kProjectorDevice = -1;

// The board seen by one device in one board pose: board points and their pixels in that device.
struct BoardObservation {
  int pose = 0;     // board pose index, 0-based; the poses are shared by every device (one physical board pose)
  int device = 0;   // kProjectorDevice or an index into Rig::cameras
  int source = -1;  // projector observations: the camera whose decoded coordinates gave them (several cameras give
                    // independent estimates of the same projector corners; each is a residual); -1 otherwise
  std::vector<cv::Point3f> boardPoints;  // board frame (mm, z = 0)
  std::vector<cv::Point2f> pixels;       // the device's pixels (OpenCV convention), same order
};

struct RigRefinementParams {
  bool refineIntrinsics = true;  // false: only the device poses and the board poses move
  bool fixK3 = true;             // keep every device's k3 at its initial value (see device_calibration.hpp)
  int maxIterations = 100;       // Levenberg–Marquardt iterations
  double relativeTolerance = 1e-12;  // converged when an accepted step lowers the cost by less than this fraction
};

// One device's reprojection residuals before and after the refinement.
struct DeviceResidual {
  std::string device;      // "projector", then the camera names
  int points = 0;          // observed points (a projector corner seen through two cameras counts twice)
  double rmsBefore = 0.0;  // px (RMS of the point distances, as OpenCV): the initial rig, board poses fitted to it
  double rmsAfter = 0.0;   // px: the refined rig and board poses
};

struct RigRefinement {
  Rig rig;                                   // the refined rig; the reference camera keeps R = I, t = 0
  std::vector<Eigen::Isometry3d> boardToRig;  // per board pose: x_rig = T·x_board (mm)
  std::vector<DeviceResidual> devices;        // the projector first, then the cameras in rig order
  double rmsBefore = 0.0;                     // px, over every residual (as DeviceResidual)
  double rmsAfter = 0.0;
  int iterations = 0;  // of the joint stage
  int parameters = 0;  // free parameters of the joint stage
  int residuals = 0;   // scalar residuals (2 per observed point)
};

// Bundle adjustment of the rig: per device the intrinsics (fx, fy, cx, cy; no skew), the lens (k1 k2 p1 p2, k3
// unless params.fixK3) and the pose in the rig frame, and per board pose its 6-dof pose, all refined together by
// Levenberg–Marquardt over every observed corner of every device (pixels of each camera, the decoded projector pixels).
// The rig frame stays the reference camera's (cameras[kCentreCamera] of a 3-camera rig, cameras[0] of a 1-camera
// rig: its pose is held at the identity); the scale is the board's. The board poses start from solvePnP of a camera
// that saw them (the reference camera first) through `initial`, then are fitted to the initial rig alone (the
// "before" residuals), then everything moves.
// Cost: residuals 2·Σ points; parameters 9 per device + 6 per non-reference device + 6 per pose (about 100 for the
// booth); the Jacobian is assembled per observation (each depends on one device and one pose only) and the dense
// normal matrix is solved by LDLT: at this size the dense solve costs microseconds, far less than the residuals.
// \throw InvalidInputError for an invalid rig, observations naming an unknown device, mismatched or non-finite
// points, poses not numbered 0..n-1 or a pose no camera saw; SolverError if the solve yields a non-finite model.
RigRefinement refineRig(const Rig& initial, std::span<const BoardObservation> observations,
                        const RigRefinementParams& params = {});

}  // namespace facebooth::calib
